#pragma once
// The interim-check tables (migration 8 in both databases), queried alike by both repositories
// (storage/rows/session_queries.h's way): one column list per table, one Bind and one Read per record
// type, the SQL written once. The Bind functions also feed RowDigest, so that `rivetctl migrate`
// verifies a copy through the very values the INSERT writes (storage/postgres/postgres_migration.cc).
// INSERT ... RETURNING assigns the id in both dialects (SQLite >= 3.35).
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "storage/repository.h"
#include "storage/repository_rules.h"
#include "storage/rows/session_queries.h"

namespace rivet::storage {

// The columns written by an insert, in parameter order ?1.. (the id is assigned by the database).
inline constexpr const char* kDeviceCheckSettingColumns =
    "device_id, interval_s, mpe_um, max_repeatability_um, artefact_id, certified_height_um, "
    "certified_uncertainty_um, set_by, set_at_us";
inline constexpr const char* kDeviceCheckColumns =
    "device_id, calibration_version, artefact_id, certified_height_um, certified_uncertainty_um, "
    "frame_count, measured_height_um, bias_um, repeatability_um, max_abs_error_um, mpe_um, passed, reason, "
    "checked_by, checked_at_us";

inline std::string InsertDeviceCheckSettingSql() {
  return std::string("INSERT INTO device_check_settings (") + kDeviceCheckSettingColumns +
         ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9) RETURNING setting_id";
}
inline std::string InsertDeviceCheckSql() {
  return std::string("INSERT INTO device_checks (") + kDeviceCheckColumns +
         ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15) RETURNING check_id";
}
// "SELECT id, <columns> FROM table" without WHERE.
inline std::string SelectDeviceCheckSettingsSql() {
  return std::string("SELECT setting_id, ") + kDeviceCheckSettingColumns + " FROM device_check_settings";
}
inline std::string SelectDeviceChecksSql() {
  return std::string("SELECT check_id, ") + kDeviceCheckColumns + " FROM device_checks";
}

template <typename S>
void BindDeviceCheckSetting(S& statement, const DeviceCheckSetting& setting) {
  statement.Bind(1, std::string_view(setting.device_id));
  statement.Bind(2, setting.interval_s);
  statement.Bind(3, setting.mpe_um);
  statement.Bind(4, setting.max_repeatability_um);
  statement.Bind(5, std::string_view(setting.artefact_id));
  statement.Bind(6, setting.certified_height_um);
  statement.Bind(7, setting.certified_uncertainty_um);
  statement.Bind(8, std::string_view(setting.set_by));
  statement.Bind(9, setting.set_at_us);
}

template <typename S>
void BindDeviceCheck(S& statement, const DeviceCheckRecord& check) {
  statement.Bind(1, std::string_view(check.device_id));
  statement.Bind(2, static_cast<std::int64_t>(check.calibration_version));
  statement.Bind(3, std::string_view(check.artefact_id));
  statement.Bind(4, check.certified_height_um);
  statement.Bind(5, check.certified_uncertainty_um);
  statement.Bind(6, static_cast<std::int64_t>(check.frame_count));
  statement.Bind(7, check.measured_height_um);
  statement.Bind(8, check.bias_um);
  statement.Bind(9, check.repeatability_um);
  statement.Bind(10, check.max_abs_error_um);
  statement.Bind(11, check.mpe_um);
  // "1"/"0": SQLite's 0/1 INTEGER column and PostgreSQL's boolean both take it.
  statement.Bind(12, static_cast<std::int64_t>(check.passed ? 1 : 0));
  statement.Bind(13, std::string_view(check.reason));
  statement.Bind(14, std::string_view(check.checked_by));
  statement.Bind(15, check.checked_at_us);
}

// A row of SelectDeviceCheckSettingsSql() / SelectDeviceChecksSql().
template <typename S>
DeviceCheckSetting ReadDeviceCheckSetting(const S& s) {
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

template <typename S>
DeviceCheckRecord ReadDeviceCheck(const S& s) {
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

// The checks both repositories make before storing, and the stored copy with its time.
inline DeviceCheckSetting SettingToStore(const DeviceCheckSetting& setting) {
  if (setting.set_by.empty())
    throw std::invalid_argument("a check setting needs the identity of who sets it");
  DeviceCheckSetting stored = setting;
  stored.set_at_us = NowUs();
  return stored;
}
inline DeviceCheckRecord CheckToStore(const DeviceCheckRecord& check) {
  if (check.checked_by.empty())
    throw std::invalid_argument("a device check needs the identity of who ran it");
  DeviceCheckRecord stored = check;
  stored.checked_at_us = NowUs();
  return stored;
}
inline void CheckDeviceCheckLimit(int limit) {
  if (limit < 1 || limit > 1000) throw std::invalid_argument("limit must be 1..1000");
}

// Inside the caller's transaction: NotFoundError when the device has no calibration (a check
// needs a version to check), then the insert; returns the stored setting with its id.
template <typename Session>
DeviceCheckSetting InsertDeviceCheckSetting(Session& session, DeviceCheckSetting stored) {
  if (!Exists(session.Prepared("SELECT 1 FROM calibrations WHERE device_id = ?1 LIMIT 1"), stored.device_id))
    throw NotFoundError("device '" + stored.device_id +
                        "' has no calibration: calibrate it before setting its checks");
  auto& statement = session.Prepared(InsertDeviceCheckSettingSql());
  const ResetGuard<decltype(statement)> reset(statement);
  BindDeviceCheckSetting(statement, stored);
  statement.Step();
  stored.setting_id = statement.ColumnInt64(0);
  return stored;
}

// Inside the caller's transaction: NotFoundError when the calibration version is unknown.
template <typename Session>
DeviceCheckRecord InsertDeviceCheck(Session& session, DeviceCheckRecord stored) {
  if (!Exists(session.Prepared("SELECT 1 FROM calibrations WHERE device_id = ?1 AND version = ?2"),
              stored.device_id, stored.calibration_version))
    throw NotFoundError("device '" + stored.device_id + "' has no calibration version " +
                        std::to_string(stored.calibration_version));
  auto& statement = session.Prepared(InsertDeviceCheckSql());
  const ResetGuard<decltype(statement)> reset(statement);
  BindDeviceCheck(statement, stored);
  statement.Step();
  stored.check_id = statement.ColumnInt64(0);
  return stored;
}

template <typename Session>
std::optional<DeviceCheckSetting> ReadDeviceCheckSettingInForce(Session& session,
                                                                const std::string& device_id) {
  auto& statement = session.Prepared(SelectDeviceCheckSettingsSql() +
                                     " WHERE device_id = ?1 ORDER BY setting_id DESC LIMIT 1");
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(device_id));
  if (!statement.Step()) return std::nullopt;
  return ReadDeviceCheckSetting(statement);
}

// Newest first, at most `limit`.
template <typename Session>
std::vector<DeviceCheckRecord> ReadDeviceChecks(Session& session, const std::string& device_id, int limit) {
  CheckDeviceCheckLimit(limit);
  auto& statement =
      session.Prepared(SelectDeviceChecksSql() + " WHERE device_id = ?1 ORDER BY check_id DESC LIMIT ?2");
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(device_id));
  statement.Bind(2, static_cast<std::int64_t>(limit));
  std::vector<DeviceCheckRecord> checks;
  while (statement.Step()) checks.push_back(ReadDeviceCheck(statement));
  return checks;
}

}  // namespace rivet::storage
