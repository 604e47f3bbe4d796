// Interim checks of devices: the append-only check settings and the immutable check records
// (migration 8). One statement text per query, each written once here.
#include <sqlite3.h>

#include "storage/sqlite_repository.h"

namespace rivet::storage {
namespace {

constexpr const char* kSettingColumns =
    "setting_id, device_id, interval_s, mpe_um, max_repeatability_um, artefact_id, certified_height_um, "
    "certified_uncertainty_um, set_by, set_at_us";
constexpr const char* kCheckColumns =
    "check_id, device_id, calibration_version, artefact_id, certified_height_um, certified_uncertainty_um, "
    "frame_count, measured_height_um, bias_um, repeatability_um, max_abs_error_um, mpe_um, passed, reason, "
    "checked_by, checked_at_us";

DeviceCheckSetting ReadSetting(const Statement& s) {
  DeviceCheckSetting setting;
  setting.setting_id = s.ColumnInt64(0);
  setting.device_id = s.ColumnText(1);
  setting.interval_s = s.ColumnInt64(2);
  setting.mpe_um = s.ColumnDouble(3);
  setting.max_repeatability_um = s.ColumnDouble(4);
  setting.artefact_id = s.ColumnText(5);
  setting.certified_height_um = s.ColumnDouble(6);
  setting.certified_uncertainty_um = s.ColumnDouble(7);
  setting.set_by = s.ColumnText(8);
  setting.set_at_us = s.ColumnInt64(9);
  return setting;
}

DeviceCheckRecord ReadCheck(const Statement& s) {
  DeviceCheckRecord check;
  check.check_id = s.ColumnInt64(0);
  check.device_id = s.ColumnText(1);
  check.calibration_version = static_cast<int>(s.ColumnInt64(2));
  check.artefact_id = s.ColumnText(3);
  check.certified_height_um = s.ColumnDouble(4);
  check.certified_uncertainty_um = s.ColumnDouble(5);
  check.frame_count = static_cast<int>(s.ColumnInt64(6));
  check.measured_height_um = s.ColumnDouble(7);
  check.bias_um = s.ColumnDouble(8);
  check.repeatability_um = s.ColumnDouble(9);
  check.max_abs_error_um = s.ColumnDouble(10);
  check.mpe_um = s.ColumnDouble(11);
  check.passed = s.ColumnInt64(12) != 0;
  check.reason = s.ColumnText(13);
  check.checked_by = s.ColumnText(14);
  check.checked_at_us = s.ColumnInt64(15);
  return check;
}

bool HasCalibration(Session& session, const std::string& device_id, std::optional<int> version) {
  Statement& statement = session.Prepared(
      "SELECT 1 FROM calibrations WHERE device_id = ?1 AND (?2 IS NULL OR version = ?2) LIMIT 1");
  const StatementReset reset(statement);
  statement.Bind(1, std::string_view(device_id));
  if (version) {
    statement.Bind(2, static_cast<std::int64_t>(*version));
  } else {
    statement.BindNull(2);
  }
  return statement.Step();
}

}  // namespace

DeviceCheckSetting SqliteRepository::AddDeviceCheckSetting(const DeviceCheckSetting& setting) {
  if (setting.set_by.empty())
    throw std::invalid_argument("a check setting needs the identity of who sets it");
  DeviceCheckSetting stored = setting;
  stored.set_at_us = NowUs();
  const std::lock_guard write_lock(write_mutex_);
  SessionPool::Lease session = pool_.Acquire();
  Transaction transaction(session->connection);
  if (!HasCalibration(*session, setting.device_id, std::nullopt))
    throw NotFoundError("device '" + setting.device_id +
                        "' has no calibration: calibrate it before setting its checks");
  {
    Statement& statement = session->Prepared(
        "INSERT INTO device_check_settings (device_id, interval_s, mpe_um, max_repeatability_um, "
        "artefact_id, "
        "certified_height_um, certified_uncertainty_um, set_by, set_at_us) VALUES (?1, ?2, ?3, ?4, ?5, ?6, "
        "?7, ?8, ?9)");
    const StatementReset reset(statement);
    statement.Bind(1, std::string_view(stored.device_id));
    statement.Bind(2, stored.interval_s);
    statement.Bind(3, stored.mpe_um);
    statement.Bind(4, stored.max_repeatability_um);
    statement.Bind(5, std::string_view(stored.artefact_id));
    statement.Bind(6, stored.certified_height_um);
    statement.Bind(7, stored.certified_uncertainty_um);
    statement.Bind(8, std::string_view(stored.set_by));
    statement.Bind(9, stored.set_at_us);
    statement.Step();
  }
  stored.setting_id = sqlite3_last_insert_rowid(session->connection.handle());
  transaction.Commit();
  return stored;
}

std::optional<DeviceCheckSetting> SqliteRepository::GetDeviceCheckSetting(const std::string& device_id) {
  SessionPool::Lease session = pool_.Acquire();
  Statement& statement = session->Prepared(std::string("SELECT ") + kSettingColumns +
                                           " FROM device_check_settings WHERE device_id = ?1"
                                           " ORDER BY setting_id DESC LIMIT 1");
  const StatementReset reset(statement);
  statement.Bind(1, std::string_view(device_id));
  if (!statement.Step()) return std::nullopt;
  return ReadSetting(statement);
}

DeviceCheckRecord SqliteRepository::AddDeviceCheck(const DeviceCheckRecord& check) {
  if (check.checked_by.empty())
    throw std::invalid_argument("a device check needs the identity of who ran it");
  DeviceCheckRecord stored = check;
  stored.checked_at_us = NowUs();
  const std::lock_guard write_lock(write_mutex_);
  SessionPool::Lease session = pool_.Acquire();
  Transaction transaction(session->connection);
  if (!HasCalibration(*session, check.device_id, check.calibration_version))
    throw NotFoundError("device '" + check.device_id + "' has no calibration version " +
                        std::to_string(check.calibration_version));
  {
    Statement& statement = session->Prepared(
        "INSERT INTO device_checks (device_id, calibration_version, artefact_id, certified_height_um, "
        "certified_uncertainty_um, frame_count, measured_height_um, bias_um, repeatability_um, "
        "max_abs_error_um, "
        "mpe_um, passed, reason, checked_by, checked_at_us) "
        "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15)");
    const StatementReset reset(statement);
    statement.Bind(1, std::string_view(stored.device_id));
    statement.Bind(2, static_cast<std::int64_t>(stored.calibration_version));
    statement.Bind(3, std::string_view(stored.artefact_id));
    statement.Bind(4, stored.certified_height_um);
    statement.Bind(5, stored.certified_uncertainty_um);
    statement.Bind(6, static_cast<std::int64_t>(stored.frame_count));
    statement.Bind(7, stored.measured_height_um);
    statement.Bind(8, stored.bias_um);
    statement.Bind(9, stored.repeatability_um);
    statement.Bind(10, stored.max_abs_error_um);
    statement.Bind(11, stored.mpe_um);
    statement.Bind(12, static_cast<std::int64_t>(stored.passed ? 1 : 0));
    statement.Bind(13, std::string_view(stored.reason));
    statement.Bind(14, std::string_view(stored.checked_by));
    statement.Bind(15, stored.checked_at_us);
    statement.Step();
  }
  stored.check_id = sqlite3_last_insert_rowid(session->connection.handle());
  transaction.Commit();
  return stored;
}

std::optional<DeviceCheckRecord> SqliteRepository::GetLatestDeviceCheck(const std::string& device_id) {
  std::vector<DeviceCheckRecord> latest = ListDeviceChecks(device_id, 1);
  if (latest.empty()) return std::nullopt;
  return std::move(latest.front());
}

std::vector<DeviceCheckRecord> SqliteRepository::ListDeviceChecks(const std::string& device_id, int limit) {
  if (limit < 1 || limit > 1000) throw std::invalid_argument("limit must be 1..1000");
  SessionPool::Lease session = pool_.Acquire();
  Statement& statement =
      session->Prepared(std::string("SELECT ") + kCheckColumns +
                        " FROM device_checks WHERE device_id = ?1 ORDER BY check_id DESC LIMIT ?2");
  const StatementReset reset(statement);
  statement.Bind(1, std::string_view(device_id));
  statement.Bind(2, static_cast<std::int64_t>(limit));
  std::vector<DeviceCheckRecord> checks;
  while (statement.Step()) checks.push_back(ReadCheck(statement));
  return checks;
}

}  // namespace rivet::storage
