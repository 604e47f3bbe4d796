#pragma once
// The assignable-cause table (migration 12 in both databases), queried alike by both repositories
// as storage/rows/device_check_queries.h does: one column list, one Bind (which also feeds
// RowDigest for `rivetctl migrate`) and one Read, the SQL written once.
#include <cstdint>
#include <string>
#include <vector>

#include "storage/repository.h"
#include "storage/repository_rules.h"
#include "storage/rows/session_queries.h"

namespace rivet::storage {

// The columns written by an insert, in parameter order ?1.. (the id is assigned by the database).
inline constexpr const char* kAssignableCauseColumns =
    "result_id, device_id, flagged, reason, flagged_by, flagged_at_us";

inline std::string InsertAssignableCauseSql() {
  return std::string("INSERT INTO assignable_causes (") + kAssignableCauseColumns +
         ") VALUES (?1, ?2, ?3, ?4, ?5, ?6) RETURNING flag_id";
}
// "SELECT id, <columns> FROM assignable_causes" without WHERE.
inline std::string SelectAssignableCausesSql() {
  return std::string("SELECT flag_id, ") + kAssignableCauseColumns + " FROM assignable_causes";
}

template <typename S>
void BindAssignableCause(S& statement, const AssignableCauseRecord& record) {
  statement.Bind(1, std::string_view(record.result_id));
  statement.Bind(2, std::string_view(record.device_id));
  statement.Bind(3, static_cast<std::int64_t>(record.flagged ? 1 : 0));  // as device_checks.passed
  statement.Bind(4, std::string_view(record.reason));
  statement.Bind(5, std::string_view(record.flagged_by));
  statement.Bind(6, record.flagged_at_us);
}

template <typename S>
AssignableCauseRecord ReadAssignableCause(const S& s) {
  AssignableCauseRecord record;
  record.flag_id = s.ColumnInt64(0);
  record.result_id = s.ColumnText(1);
  record.device_id = s.ColumnText(2);
  record.flagged = s.ColumnInt64(3) != 0;
  record.reason = s.ColumnText(4);
  record.flagged_by = s.ColumnText(5);
  record.flagged_at_us = s.ColumnInt64(6);
  return record;
}

// The checks both repositories make before storing, and the stored copy with its time.
inline AssignableCauseRecord AssignableCauseToStore(const AssignableCauseRecord& record) {
  if (record.flagged_by.empty())
    throw std::invalid_argument("an assignable cause needs the identity of who states it");
  if (record.reason.empty()) throw std::invalid_argument("an assignable cause needs its reason");
  AssignableCauseRecord stored = record;
  stored.flagged_at_us = NowUs();
  return stored;
}

// The device of a stored measurement; NotFoundError when there is none.
template <typename Session>
std::string MeasurementDevice(Session& session, const std::string& result_id) {
  auto& statement = session.Prepared("SELECT device_id FROM measurements WHERE result_id = ?1");
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(result_id));
  if (!statement.Step()) throw NotFoundError("no measurement has result id '" + result_id + "'");
  return statement.ColumnText(0);
}

// Inside the caller's transaction, under the device's lock.
template <typename Session>
AssignableCauseRecord InsertAssignableCause(Session& session, AssignableCauseRecord stored) {
  auto& statement = session.Prepared(InsertAssignableCauseSql());
  const ResetGuard<decltype(statement)> reset(statement);
  BindAssignableCause(statement, stored);
  statement.Step();
  stored.flag_id = statement.ColumnInt64(0);
  return stored;
}

// Every record of `result_id`, newest first; with `limit` 1 the one in force.
template <typename Session>
std::vector<AssignableCauseRecord> ReadAssignableCauses(Session& session, const std::string& result_id,
                                                        std::int64_t limit) {
  auto& statement =
      session.Prepared(SelectAssignableCausesSql() + " WHERE result_id = ?1 ORDER BY flag_id DESC LIMIT ?2");
  const ResetGuard<decltype(statement)> reset(statement);
  statement.Bind(1, std::string_view(result_id));
  statement.Bind(2, limit);
  std::vector<AssignableCauseRecord> records;
  while (statement.Step()) records.push_back(ReadAssignableCause(statement));
  return records;
}

}  // namespace rivet::storage
