// Storing a measurement on SQLite: one write transaction per measurement (its row, its two
// projector rows, its points blob and, when given, its frame), idempotent by request id. (Its
// reads are storage/sql_repository.h's.)
#include "core/util/error.h"
#include "storage/repository_rules.h"
#include "storage/rows/measurement_columns.h"
#include "storage/rows/point_codec.h"
#include "storage/rows/session_queries.h"
#include "storage/sqlite/sqlite_repository.h"

namespace rivet::storage {
namespace {

std::int64_t InsertMeasurementRows(Session& session, const MeasurementRecord& record,
                                   const std::vector<std::uint8_t>& points_blob) {
  {
    const StatementReset reset(session.insert_measurement);
    BindMeasurement(session.insert_measurement, record);
    session.insert_measurement.Step();
  }
  const std::int64_t measurement_id = sqlite3_last_insert_rowid(session.connection.handle());
  for (const int projector : {0, 1}) {
    const StatementReset reset(session.insert_projector);
    BindProjector(session.insert_projector, measurement_id, projector,
                  projector == 0 ? record.result.red : record.result.blue);
    session.insert_projector.Step();
  }
  {
    Statement& statement = session.insert_points;
    const StatementReset reset(statement);
    statement.Bind(1, measurement_id);
    statement.Bind(2, static_cast<std::int64_t>(kPointEncoding));
    statement.Bind(3, static_cast<std::int64_t>(record.result.points.size()));
    statement.BindBlob(4, points_blob);
    statement.Step();
  }
  if (record.acquisition) {
    Statement& statement = session.insert_acquisition;
    const StatementReset reset(statement);
    BindAcquisition(statement, measurement_id, *record.acquisition);
    statement.Step();
  }
  return measurement_id;
}

}  // namespace

InsertOutcome SqliteRepository::AddMeasurement(const MeasurementRecord& input,
                                               const std::vector<std::uint8_t>* archived_image) {
  // Everything that needs no lock is done before taking it: encoding, hashing, checks.
  MeasurementToStore prepared = PrepareMeasurement(input, archived_image);
  InsertOutcome outcome{std::move(prepared.record), false};
  const MeasurementRecord& record = outcome.record;
  const std::vector<std::uint8_t>& points_blob = prepared.points_blob;

  const std::lock_guard write_lock(write_mutex_);  // first: waiting writers hold no session
  SessionPool::Lease session = pool_.Acquire();
  // The request-id lookup and the insert are in one BEGIN IMMEDIATE transaction: no other
  // writer, thread or process, can store the same request id in between.
  Transaction transaction(session->connection);
  if (!record.context.request_id.empty()) {
    if (std::optional<MeasurementRecord> stored =
            FindMeasurement(*session, session->measurement_by_request_id, record.context.request_id, true)) {
      return AnswerRetry(std::move(*stored), record);  // the transaction rolls back: nothing is written
    }
  }
  if (Exists(session->result_id_exists, record.result_id)) {
    throw ResultIdTaken(record.result_id);
  }
  if (!Exists(session->calibration_exists, record.context.device_id, record.calibration_version)) {
    throw NoCalibrationVersion(record.context.device_id, record.calibration_version);
  }
  if (archived_image != nullptr) InsertImage(*session, record.image_sha256, *archived_image);
  InsertMeasurementRows(*session, record, points_blob);
  transaction.Commit();
  return outcome;
}

}  // namespace rivet::storage
