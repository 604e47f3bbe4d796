#pragma once
// The SQLite implementation of Repository (private to the storage module; OpenSqliteRepository
// is the way in). Calibrations are in calibration_store.cc, measurements in
// measurement_store.cc, statistics rows in sqlite_repository.cc and study_store.cc.
#include <mutex>

#include "storage/repository.h"
#include "storage/repository_rules.h"
#include "storage/rows/page_token.h"
#include "storage/sqlite/checkpointer.h"
#include "storage/sqlite/session.h"

namespace rivet::storage {

class SqliteRepository final : public Repository {
 public:
  SqliteRepository(const std::string& path, const RepositoryOptions& options);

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
  RecordPage ReadPage(const MeasurementFilter& filter, int page_size, const std::optional<PageKey>& after,
                      bool with_points);

  Checkpointer checkpointer_;  // before the pool: outlives the sessions whose commits it watches
  SessionPool pool_;
  // Serialises this process's writers before SQLite's lock does: a writer waiting here is woken
  // at once, one waiting on SQLite's busy handler polls with sleeps. Other processes still
  // meet at SQLite's lock (BEGIN IMMEDIATE). Taken before a session is leased, so that writers
  // queueing here leave the pool's sessions to readers.
  std::mutex write_mutex_;
};

}  // namespace rivet::storage
