#include "storage/sqlite/session.h"

#include "storage/repository_rules.h"
#include "storage/rows/measurement_columns.h"

namespace rivet::storage {

Session::Session(const std::string& path, const ConnectionOptions& options)
    : connection(path, options),
      insert_device(connection.handle(),
                    "INSERT INTO devices (device_id, created_at_us) VALUES (?1, ?2) ON CONFLICT (device_id) "
                    "DO NOTHING"),
      next_calibration_version(connection.handle(),
                               "SELECT COALESCE(MAX(version), 0) + 1 FROM calibrations WHERE device_id = ?1"),
      insert_calibration(
          connection.handle(),
          "INSERT INTO calibrations (device_id, version, created_at_us, calibrated_at, software_version,"
          " pillars_sha256, flat_sha256, calibration_json, created_by) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, "
          "?8, ?9)"),
      select_calibration(connection.handle(),
                         std::string(kSelectCalibrationSql) + " WHERE c.device_id = ?1 AND c.version = ?2"),
      list_calibrations(connection.handle(),
                        std::string(kSelectCalibrationSql) +
                            " WHERE ?1 IS NULL OR c.device_id = ?1 ORDER BY c.device_id, c.version"),
      active_calibration_version(connection.handle(),
                                 "SELECT version FROM calibration_activations WHERE device_id = ?1"
                                 " ORDER BY activation_id DESC LIMIT 1"),
      insert_activation(
          connection.handle(),
          "INSERT INTO calibration_activations (device_id, version, activated_at_us, activated_by)"
          " VALUES (?1, ?2, ?3, ?4)"),
      device_exists(connection.handle(), "SELECT 1 FROM devices WHERE device_id = ?1"),
      calibration_exists(connection.handle(),
                         "SELECT 1 FROM calibrations WHERE device_id = ?1 AND version = ?2"),
      result_id_exists(connection.handle(), "SELECT 1 FROM measurements WHERE result_id = ?1"),
      measurement_by_request_id(connection.handle(), SelectMeasurementSql() + " WHERE m.request_id = ?1"),
      measurement_by_result_id(connection.handle(), SelectMeasurementSql() + " WHERE m.result_id = ?1"),
      insert_image(
          connection.handle(),
          "INSERT INTO archived_images (sha256, size_bytes, stored_at_us, data) VALUES (?1, ?2, ?3, ?4)"
          " ON CONFLICT (sha256) DO NOTHING"),
      insert_measurement(connection.handle(), InsertMeasurementSql()),
      insert_projector(connection.handle(), InsertProjectorSql()),
      insert_points(connection.handle(),
                    "INSERT INTO measurement_points (measurement_id, encoding, point_count, points)"
                    " VALUES (?1, ?2, ?3, ?4)"),
      select_points(connection.handle(),
                    "SELECT encoding, points FROM measurement_points WHERE measurement_id = ?1"),
      insert_acquisition(connection.handle(), InsertAcquisitionSql()),
      select_image(connection.handle(), "SELECT data FROM archived_images WHERE sha256 = ?1"),
      list_parts(connection.handle(), kListPartsSql) {
  // 16 MiB of page cache, not SQLite's 2 MiB: a part's rows are scattered over the measurements
  // table (interleaved with every other part's), and the default cache re-reads them from the
  // OS on each query. 10,000 stored results: PartMeasurements of 1,000 rows 3.3 -> 0.8 ms CPU.
  connection.Execute("PRAGMA cache_size=-16384");
}

Statement& Session::ListStatement(unsigned shape) {
  std::unique_ptr<Statement>& statement = list_statements_[shape];
  if (!statement) statement = std::make_unique<Statement>(connection.handle(), ListMeasurementsSql(shape));
  return *statement;
}

Statement& Session::PartStatement(unsigned shape) {
  std::unique_ptr<Statement>& statement = part_statements_[shape];
  if (!statement) statement = std::make_unique<Statement>(connection.handle(), PartMeasurementsSql(shape));
  return *statement;
}

Statement& Session::Prepared(const std::string& sql) {
  std::unique_ptr<Statement>& statement = prepared_[sql];
  if (!statement) statement = std::make_unique<Statement>(connection.handle(), sql);
  return *statement;
}

SessionPool::SessionPool(std::string path, ConnectionOptions options, int max_sessions,
                         std::function<void(Session&)> on_open)
    : LeasePool<Session>(
          max_sessions,
          [path = std::move(path), options, on_open = std::move(on_open)] {
            auto session = std::make_unique<Session>(path, options);
            if (on_open) on_open(*session);
            return session;
          },
          [](Session& session) { return sqlite3_get_autocommit(session.connection.handle()) != 0; }) {}

}  // namespace rivet::storage
