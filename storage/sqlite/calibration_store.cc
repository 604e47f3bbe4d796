// Calibrations: immutable versions per device, and the append-only activations that say which
// version is active (the latest activation).
#include "storage/rows/session_queries.h"
#include "storage/sqlite/sqlite_repository.h"

namespace rivet::storage {

CalibrationRecord SqliteRepository::AddCalibration(const core::Calibration& calibration, bool activate,
                                                   const std::string& actor) {
  CalibrationToStore prepared = PrepareCalibration(calibration, actor);
  CalibrationRecord& record = prepared.record;

  const std::lock_guard write_lock(write_mutex_);  // first: waiting writers hold no session
  SessionPool::Lease session = pool_.Acquire();
  Transaction transaction(session->connection);
  InsertDevice(*session, record);
  // MAX + 1 inside BEGIN IMMEDIATE: no other writer, in any process, can take the same number.
  record.version = NextCalibrationVersion(*session, record.device_id);
  InsertCalibration(*session, calibration, prepared);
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
  return ReadCalibrations(*session, device_id);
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
