// Interim checks of devices on SQLite: the append-only check settings and the immutable check
// records (migration 8). The queries are storage/rows/device_check_queries.h's, shared with
// PostgreSQL; what is SQLite's own here is the one writer at a time.
#include "storage/rows/device_check_queries.h"
#include "storage/sqlite/sqlite_repository.h"

namespace rivet::storage {

DeviceCheckSetting SqliteRepository::AddDeviceCheckSetting(const DeviceCheckSetting& setting) {
  DeviceCheckSetting stored = SettingToStore(setting);
  const std::lock_guard write_lock(write_mutex_);
  SessionPool::Lease session = pool_.Acquire();
  Transaction transaction(session->connection);
  stored = InsertDeviceCheckSetting(*session, std::move(stored));
  transaction.Commit();
  return stored;
}

std::optional<DeviceCheckSetting> SqliteRepository::GetDeviceCheckSetting(const std::string& device_id) {
  SessionPool::Lease session = pool_.Acquire();
  return ReadDeviceCheckSettingInForce(*session, device_id);
}

DeviceCheckRecord SqliteRepository::AddDeviceCheck(const DeviceCheckRecord& check) {
  DeviceCheckRecord stored = CheckToStore(check);
  const std::lock_guard write_lock(write_mutex_);
  SessionPool::Lease session = pool_.Acquire();
  Transaction transaction(session->connection);
  stored = InsertDeviceCheck(*session, std::move(stored));
  transaction.Commit();
  return stored;
}

std::optional<DeviceCheckRecord> SqliteRepository::GetLatestDeviceCheck(const std::string& device_id) {
  std::vector<DeviceCheckRecord> latest = ListDeviceChecks(device_id, 1);
  if (latest.empty()) return std::nullopt;
  return std::move(latest.front());
}

std::vector<DeviceCheckRecord> SqliteRepository::ListDeviceChecks(const std::string& device_id, int limit) {
  SessionPool::Lease session = pool_.Acquire();
  return ReadDeviceChecks(*session, device_id, limit);
}

}  // namespace rivet::storage
