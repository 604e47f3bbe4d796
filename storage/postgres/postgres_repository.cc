#include "storage/postgres/postgres_repository.h"

#include "storage/postgres/postgres_schema.h"
#include "storage/rows/device_check_queries.h"
#include "storage/rows/measurement_columns.h"
#include "storage/rows/point_codec.h"
#include "storage/rows/session_queries.h"

namespace rivet::storage {
namespace {

const RepositoryOptions& Checked(const RepositoryOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw std::invalid_argument("repository options: " + problem);
  }
  return options;
}

// The measurement with its rows; std::nullopt (and nothing written) when its request id is taken.
std::optional<std::int64_t> InsertMeasurementRows(PostgresSession& session, const MeasurementRecord& record,
                                                  const std::vector<std::uint8_t>& points_blob) {
  PgStatement& statement = session.insert_measurement;
  const PgStatementReset reset(statement);
  BindMeasurementWithRows(statement, record, kPointEncoding, points_blob);
  if (!statement.Step()) return std::nullopt;
  return statement.ColumnInt64(0);
}

}  // namespace

PostgresSession::PostgresSession(const std::string& uri, int lock_timeout_ms)
    : connection(uri),
      insert_device(connection,
                    "INSERT INTO devices (device_id, created_at_us) VALUES (?1, ?2) ON CONFLICT (device_id) "
                    "DO NOTHING"),
      lock_device(connection, "SELECT 1 FROM devices WHERE device_id = ?1 FOR UPDATE"),
      next_calibration_version(connection,
                               "SELECT COALESCE(MAX(version), 0) + 1 FROM calibrations WHERE device_id = ?1"),
      insert_calibration(
          connection,
          "INSERT INTO calibrations (device_id, version, created_at_us, calibrated_at, software_version,"
          " pillars_sha256, flat_sha256, calibration_json, created_by) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, "
          "?8, ?9)"),
      select_calibration(connection,
                         std::string(kSelectCalibrationSql) + " WHERE c.device_id = ?1 AND c.version = ?2"),
      list_calibrations(connection,
                        std::string(kSelectCalibrationSql) +
                            " WHERE ?1::text IS NULL OR c.device_id = ?1 ORDER BY c.device_id, c.version"),
      active_calibration_version(connection,
                                 "SELECT version FROM calibration_activations WHERE device_id = ?1"
                                 " ORDER BY activation_id DESC LIMIT 1"),
      insert_activation(
          connection,
          "INSERT INTO calibration_activations (device_id, version, activated_at_us, activated_by)"
          " VALUES (?1, ?2, ?3, ?4)"),
      device_exists(connection, "SELECT 1 FROM devices WHERE device_id = ?1"),
      insert_checks(connection,
                    "SELECT EXISTS (SELECT 1 FROM measurements WHERE request_id = ?1),"
                    " EXISTS (SELECT 1 FROM measurements WHERE result_id = ?2),"
                    " EXISTS (SELECT 1 FROM calibrations WHERE device_id = ?3 AND version = ?4)"),
      measurement_by_request_id(connection, SelectMeasurementSql() + " WHERE m.request_id = ?1"),
      measurement_by_result_id(connection, SelectMeasurementSql() + " WHERE m.result_id = ?1"),
      insert_image(
          connection,
          "INSERT INTO archived_images (sha256, size_bytes, stored_at_us, data) VALUES (?1, ?2, ?3, ?4)"
          " ON CONFLICT (sha256) DO NOTHING"),
      insert_measurement(connection, InsertMeasurementWithRowsSql()),
      select_points(connection, "SELECT encoding, points FROM measurement_points WHERE measurement_id = ?1"),
      select_image(connection, "SELECT data FROM archived_images WHERE sha256 = ?1"),
      // One pass over measurements_by_part_rivet (index only, schema migration 13): a part's rivets
      // are its (serial, rivet id) groups, never a concatenation, grouped in the index's order;
      // COUNT(DISTINCT (serial, rivet id)) sorted every part's rows again (100,000 results:
      // 120 ms against 70).
      list_parts(connection,
                 "SELECT part_number, COUNT(DISTINCT aircraft_serial), COUNT(*), SUM(n)::bigint, MAX(last)"
                 " FROM (SELECT part_number, aircraft_serial, rivet_id, COUNT(*) AS n,"
                 "              MAX(created_at_us) AS last"
                 "       FROM measurements GROUP BY part_number, aircraft_serial, rivet_id) r"
                 " GROUP BY part_number ORDER BY part_number") {
  // A lock held by another writer past the busy timeout is a BusyError (55P03), as in SQLite.
  connection.Execute("SET lock_timeout = " + std::to_string(lock_timeout_ms));
}

PgStatement& PostgresSession::ListStatement(unsigned shape) {
  std::unique_ptr<PgStatement>& statement = list_statements_[shape];
  if (!statement) statement = std::make_unique<PgStatement>(connection, ListMeasurementsSql(shape));
  return *statement;
}

PgStatement& PostgresSession::PartStatement(unsigned shape) {
  std::unique_ptr<PgStatement>& statement = part_statements_[shape];
  if (!statement) statement = std::make_unique<PgStatement>(connection, PartMeasurementsSql(shape));
  return *statement;
}

PgStatement& PostgresSession::Prepared(const std::string& sql) {
  std::unique_ptr<PgStatement>& statement = prepared_[sql];
  if (!statement) statement = std::make_unique<PgStatement>(connection, sql);
  return *statement;
}

PostgresRepository::PostgresRepository(const std::string& uri, const RepositoryOptions& options)
    : pool_(
          Checked(options).max_connections,
          [uri, timeout = options.busy_timeout_ms] {
            return std::make_unique<PostgresSession>(uri, timeout);
          },
          [](PostgresSession& session) { return session.connection.Reusable(); }) {
  {
    // Migrate on a connection of its own: the sessions' statements name the newest tables.
    PgConnection connection(uri);
    MigratePostgres(connection);
  }
  // Open one session now, so that a database that cannot be used fails here and not at first use.
  const Pool::Lease session = pool_.Acquire();
}

// Numbering a device's versions and ordering its activations: one writer per device at a time,
// whichever host it is on. The row exists (AddCalibration inserts it first) or the device is
// unknown, and then nothing is locked and the caller finds nothing.
void PostgresRepository::LockDevice(PostgresSession& session, const std::string& device_id) {
  const PgStatementReset reset(session.lock_device);
  session.lock_device.Bind(1, std::string_view(device_id));
  session.lock_device.Step();
}

InsertOutcome PostgresRepository::AddMeasurement(const MeasurementRecord& input,
                                                 const std::vector<std::uint8_t>* archived_image) {
  MeasurementToStore prepared = PrepareMeasurement(input, archived_image);
  const MeasurementRecord& record = prepared.record;
  const std::string& request_id = record.context.request_id;
  Pool::Lease session = pool_.Acquire();
  bool request_stored = false, result_id_taken = false, calibrated = false;
  {
    PgStatement& checks = session->insert_checks;
    const PgStatementReset reset(checks);
    if (!request_id.empty()) checks.Bind(1, std::string_view(request_id));  // NULL matches nothing
    checks.Bind(2, std::string_view(record.result_id));
    checks.Bind(3, std::string_view(record.context.device_id));
    checks.Bind(4, static_cast<std::int64_t>(record.calibration_version));
    checks.Step();
    request_stored = checks.ColumnInt64(0) != 0;
    result_id_taken = checks.ColumnInt64(1) != 0;
    calibrated = checks.ColumnInt64(2) != 0;
  }
  // A retry of a stored request is answered without writing (the common retry, and the cheap one).
  if (request_stored) {
    if (std::optional<MeasurementRecord> stored =
            FindMeasurement(*session, session->measurement_by_request_id, request_id, true)) {
      return AnswerRetry(std::move(*stored), record);
    }
  }
  if (result_id_taken) throw ResultIdTaken(record.result_id);
  // Calibrations are never deleted: one checked here is still there at the insert.
  if (!calibrated) throw NoCalibrationVersion(record.context.device_id, record.calibration_version);
  if (archived_image == nullptr) {
    // One statement: its own transaction.
    if (InsertMeasurementRows(*session, record, prepared.points_blob))
      return {std::move(prepared.record), false};
  } else {
    PgTransaction transaction(session->connection);
    InsertImage(*session, record.image_sha256, *archived_image);
    if (InsertMeasurementRows(*session, record, prepared.points_blob)) {
      transaction.Commit();
      return {std::move(prepared.record), false};
    }
  }  // the request id was claimed meanwhile by a transaction that committed: rolled back
  std::optional<MeasurementRecord> stored =
      FindMeasurement(*session, session->measurement_by_request_id, request_id, true);
  if (!stored) throw BusyError("request id '" + request_id + "' was being stored concurrently; retry");
  return AnswerRetry(std::move(*stored), record);
}

std::string PostgresRepository::HealthProblem() {
  try {
    Pool::Lease session = pool_.Acquire();
    return SchemaVersionProblem(PostgresSchemaVersion(session->connection),
                                PostgresMigrations().back().version);
  } catch (const std::exception& error) {
    return std::string("the database cannot be read: ") + error.what();
  }
}

std::unique_ptr<Repository> OpenPostgresRepository(const std::string& uri, const RepositoryOptions& options) {
  return std::make_unique<PostgresRepository>(uri, options);
}

}  // namespace rivet::storage
