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
#include "storage/sql_repository.h"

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

class PostgresRepository final : public SqlRepository<PostgresRepository, PostgresSession> {
 public:
  PostgresRepository(const std::string& uri, const RepositoryOptions& options);

  InsertOutcome AddMeasurement(const MeasurementRecord& record,
                               const std::vector<std::uint8_t>* archived_image) override;
  std::string HealthProblem() override;

 private:
  friend class SqlRepository<PostgresRepository, PostgresSession>;
  using Pool = LeasePool<PostgresSession>;

  // What SqlRepository asks of a backend (storage/sql_repository.h).
  template <typename F>
  auto Snapshot(F f) {
    Pool::Lease session = pool_.Acquire();
    const PgTransaction snapshot(session->connection, true);
    return f(*session);
  }
  // READ COMMITTED: writers run side by side and meet at the locks they take (LockDevice) and at
  // the constraints.
  template <typename F>
  void Write(F f) {
    Pool::Lease session = pool_.Acquire();
    PgTransaction transaction(session->connection);
    f(*session);
    transaction.Commit();
  }
  // Numbering a device's versions, activations, settings and checks: one writer per device at a
  // time, whichever host it is on (postgres_repository.cc).
  static void LockDevice(PostgresSession& session, const std::string& device_id);

  Pool pool_;
};

}  // namespace rivet::storage
