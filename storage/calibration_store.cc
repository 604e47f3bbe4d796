// Calibrations: immutable versions per device, and the append-only activations that say which
// version is active (the latest activation).
#include "storage/sqlite_repository.h"

namespace rivet::storage {
namespace {

std::optional<int> ActiveVersion(Session& session, const std::string& device_id) {
  Statement& statement = session.active_calibration_version;
  const StatementReset reset(statement);
  statement.Bind(1, std::string_view(device_id));
  if (!statement.Step()) return std::nullopt;
  return static_cast<int>(statement.ColumnInt64(0));
}

std::optional<CalibrationRecord> FindCalibration(Session& session, const std::string& device_id,
                                                 int version) {
  Statement& statement = session.select_calibration;
  const StatementReset reset(statement);
  statement.Bind(1, std::string_view(device_id));
  statement.Bind(2, static_cast<std::int64_t>(version));
  if (!statement.Step()) return std::nullopt;
  return ReadCalibrationRow(statement);
}

bool DeviceExists(Session& session, const std::string& device_id) {
  Statement& statement = session.device_exists;
  const StatementReset reset(statement);
  statement.Bind(1, std::string_view(device_id));
  return statement.Step();
}

// Fills the record's activated_by and activated_at_us with the new activation.
void InsertActivation(Session& session, CalibrationRecord& record, const std::string& actor) {
  record.activated_by = actor;
  record.activated_at_us = NowUs();
  Statement& statement = session.insert_activation;
  const StatementReset reset(statement);
  statement.Bind(1, std::string_view(record.device_id));
  statement.Bind(2, static_cast<std::int64_t>(record.version));
  statement.Bind(3, record.activated_at_us);
  statement.Bind(4, std::string_view(actor));
  statement.Step();
}

NotFoundError CalibrationNotFound(Session& session, const std::string& device_id, int version) {
  if (!DeviceExists(session, device_id)) return NoCalibration(device_id);
  return NoCalibrationVersion(device_id, version);
}

}  // namespace

CalibrationRecord SqliteRepository::AddCalibration(const core::Calibration& calibration, bool activate,
                                                   const std::string& actor) {
  CalibrationToStore prepared = PrepareCalibration(calibration, actor);
  CalibrationRecord& record = prepared.record;
  const std::string& json_text = prepared.json_text;

  const std::lock_guard write_lock(write_mutex_);  // first: waiting writers hold no session
  SessionPool::Lease session = pool_.Acquire();
  Transaction transaction(session->connection);
  {
    Statement& statement = session->insert_device;
    const StatementReset reset(statement);
    statement.Bind(1, std::string_view(record.device_id));
    statement.Bind(2, record.created_at_us);
    statement.Step();
  }
  {
    // MAX + 1 inside BEGIN IMMEDIATE: no other writer, in any process, can take the same number.
    Statement& statement = session->next_calibration_version;
    const StatementReset reset(statement);
    statement.Bind(1, std::string_view(record.device_id));
    statement.Step();
    record.version = static_cast<int>(statement.ColumnInt64(0));
  }
  {
    Statement& statement = session->insert_calibration;
    const StatementReset reset(statement);
    statement.Bind(1, std::string_view(record.device_id));
    statement.Bind(2, static_cast<std::int64_t>(record.version));
    statement.Bind(3, record.created_at_us);
    statement.Bind(4, std::string_view(calibration.created_at));
    statement.Bind(5, std::string_view(calibration.software_version));
    statement.Bind(6, std::string_view(calibration.pillars_sha256));
    statement.Bind(7, std::string_view(calibration.flat_sha256));
    statement.Bind(8, std::string_view(json_text));
    statement.Bind(9, std::string_view(actor));
    statement.Step();
  }
  record.active = activate || !ActiveVersion(*session, record.device_id).has_value();
  if (record.active) InsertActivation(*session, record, actor);
  transaction.Commit();
  return std::move(record);
}

CalibrationRecord SqliteRepository::GetCalibration(const std::string& device_id, int version) {
  SessionPool::Lease session = pool_.Acquire();
  std::optional<CalibrationRecord> record = FindCalibration(*session, device_id, version);
  if (!record) throw CalibrationNotFound(*session, device_id, version);
  return std::move(*record);
}

std::optional<CalibrationRecord> SqliteRepository::GetActiveCalibration(const std::string& device_id) {
  SessionPool::Lease session = pool_.Acquire();
  // One snapshot, so the version and its record are read as of the same moment.
  const ReadTransaction snapshot(session->connection);
  std::optional<CalibrationRecord> record;
  if (const std::optional<int> version = ActiveVersion(*session, device_id)) {
    record = FindCalibration(*session, device_id, *version);
  }
  return record;
}

std::vector<CalibrationRecord> SqliteRepository::ListCalibrations(const std::string& device_id) {
  SessionPool::Lease session = pool_.Acquire();
  Statement& statement = session->list_calibrations;
  const StatementReset reset(statement);
  if (!device_id.empty()) statement.Bind(1, std::string_view(device_id));
  std::vector<CalibrationRecord> records;
  while (statement.Step()) records.push_back(ReadCalibrationRow(statement));
  return records;
}

CalibrationRecord SqliteRepository::ActivateCalibration(const std::string& device_id, int version,
                                                        const std::string& actor) {
  RequireActor(actor, "activating a calibration");
  const std::lock_guard write_lock(write_mutex_);  // first: waiting writers hold no session
  SessionPool::Lease session = pool_.Acquire();
  Transaction transaction(session->connection);
  std::optional<CalibrationRecord> record = FindCalibration(*session, device_id, version);
  if (!record) throw CalibrationNotFound(*session, device_id, version);
  // Appended even when the version is already active: the activations are the audit trail of
  // every request.
  InsertActivation(*session, *record, actor);
  transaction.Commit();
  record->active = true;
  return std::move(*record);
}

}  // namespace rivet::storage
