#pragma once
// The PostgreSQL implementation of Repository (private to the storage module; OpenRepository
// and OpenPostgresRepository are the way in): for many rivetd hosts writing one history.
//
// Same tables, constraints and immutability triggers as SQLite (storage/postgres/postgres_schema.cc), the
// same SQL where the two dialects agree (storage/rows/measurement_columns.h: one column list, one
// filter list), prepared once per pooled connection. What differs is how writers meet:
//   - SQLite has one writer at a time (BEGIN IMMEDIATE); here writers run side by side at READ
//     COMMITTED and meet only where they must: a device's calibrations and activations are
//     numbered under a row lock on the device (SELECT ... FOR UPDATE), and a request id is
//     claimed by its UNIQUE constraint: INSERT ... ON CONFLICT (request_id) DO NOTHING waits for
//     a concurrent transaction holding the same id, and when that one commits, inserts nothing;
//     the stored record is then read (a new statement sees the commit) and answered by
//     storage::ReplayMismatch, as SQLite's path does;
//   - a measurement is stored in two round trips, not SQLite's nine statements: one query checks
//     the request id, the result id and the calibration, and one statement (measurement_columns.h,
//     InsertMeasurementWithRowsSql) inserts the measurement, its projector rows, its points and
//     its acquisition,
//     atomically as any single statement is; a round trip costs far more here than in SQLite
//     (a context switch to the server, and a wait for a core on a loaded host);
//   - a connection lost, a server restarting or a lock held past busy_timeout_ms (lock_timeout)
//     are BusyError: nothing was written and a retry may succeed.
#include <map>
#include <memory>
#include <string>

#include "storage/lease_pool.h"
#include "storage/postgres/postgres.h"
#include "storage/repository.h"
#include "storage/repository_rules.h"

namespace rivet::storage {

// One connection and its prepared statements, used by one thread at a time.
class PostgresSession {
 public:
  // The database must already be at the newest schema version.
  PostgresSession(const std::string& uri, int lock_timeout_ms);

  PgConnection connection;

  // Calibrations.
  PgStatement insert_device;
  PgStatement lock_device;
  PgStatement next_calibration_version;
  PgStatement insert_calibration;
  PgStatement select_calibration;
  PgStatement list_calibrations;  // ?1 NULL: every device
  PgStatement active_calibration_version;
  PgStatement insert_activation;
  PgStatement device_exists;

  // Measurements.
  PgStatement insert_checks;  // is the request id stored, the result id taken, the calibration there
  PgStatement measurement_by_request_id;
  PgStatement measurement_by_result_id;
  PgStatement insert_image;
  PgStatement insert_measurement;  // with its rows; RETURNING measurement_id, none when the id is taken
  PgStatement select_points;
  PgStatement select_image;
  PgStatement list_parts;

  // One statement per filter shape (measurement_columns.h), prepared on first use.
  PgStatement& ListStatement(unsigned shape);
  PgStatement& PartStatement(unsigned shape);
  // Any other query by its text, prepared on first use.
  PgStatement& Prepared(const std::string& sql);

 private:
  std::map<unsigned, std::unique_ptr<PgStatement>> list_statements_;
  std::map<unsigned, std::unique_ptr<PgStatement>> part_statements_;
  std::map<std::string, std::unique_ptr<PgStatement>> prepared_;
};

class PostgresRepository final : public Repository {
 public:
  PostgresRepository(const std::string& uri, const RepositoryOptions& options);

  CalibrationRecord AddCalibration(const core::Calibration& calibration, bool activate,
                                   const std::string& actor) override;
  CalibrationRecord GetCalibration(const std::string& device_id, int version) override;
  std::optional<CalibrationRecord> GetActiveCalibration(const std::string& device_id) override;
  std::vector<CalibrationRecord> ListCalibrations(const std::string& device_id) override;
  CalibrationRecord ActivateCalibration(const std::string& device_id, int version,
                                        const std::string& actor) override;

  InsertOutcome AddMeasurement(const MeasurementRecord& record,
                               const std::vector<std::uint8_t>* archived_image) override;
  std::optional<MeasurementRecord> FindByRequestId(const std::string& request_id) override;
  MeasurementRecord GetMeasurement(const std::string& result_id, bool with_points) override;
  MeasurementPage ListMeasurements(const MeasurementFilter& filter, int page_size,
                                   const std::string& page_token, bool with_points) override;
  void ExportMeasurements(const MeasurementFilter& filter, bool with_points,
                          const std::function<bool(const MeasurementRecord&)>& sink) override;
  std::optional<std::vector<std::uint8_t>> GetArchivedImage(const std::string& sha256) override;

  std::vector<MeasurementSummary> PartMeasurements(const MeasurementFilter& filter) override;
  std::vector<PartListing> ListParts() override;
  std::vector<MeasurementSummary> Summaries(const MeasurementFilter& filter) override;
  std::vector<MeasurementSummary> StudyMeasurements(const std::string& study_id) override;

  DeviceCheckSetting AddDeviceCheckSetting(const DeviceCheckSetting& setting) override;
  std::optional<DeviceCheckSetting> GetDeviceCheckSetting(const std::string& device_id) override;
  DeviceCheckRecord AddDeviceCheck(const DeviceCheckRecord& check) override;
  std::optional<DeviceCheckRecord> GetLatestDeviceCheck(const std::string& device_id) override;
  std::vector<DeviceCheckRecord> ListDeviceChecks(const std::string& device_id, int limit) override;

  std::string HealthProblem() override;

 private:
  using Pool = LeasePool<PostgresSession>;
  RecordPage ReadPage(const MeasurementFilter& filter, int page_size, const std::optional<PageKey>& after,
                      bool with_points);

  Pool pool_;
};

}  // namespace rivet::storage
