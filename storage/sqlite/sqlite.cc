#include "storage/sqlite/sqlite.h"

#include <sstream>

#include "storage/errors.h"

namespace rivet::storage {
namespace {

// One place that tells a busy database (retry) from every other SQLite failure.
[[noreturn]] void ThrowSqliteError(const std::string& message, int result) {
  const int primary = result & 0xff;
  if (primary == SQLITE_BUSY || primary == SQLITE_LOCKED) {
    throw BusyError(message);
  }
  throw SqliteError(message, result);
}

}  // namespace

void CheckSqlite(sqlite3* db, int result, const char* expression, const char* file, int line) {
  if (result == SQLITE_OK || result == SQLITE_ROW || result == SQLITE_DONE) {
    return;
  }
  std::ostringstream message;
  message << "SQLite error " << result << " (" << sqlite3_errstr(result) << ")";
  if (db != nullptr) {
    message << ": " << sqlite3_errmsg(db);
  }
  message << " in " << expression << " at " << file << ":" << line;
  ThrowSqliteError(message.str(), result);
}

std::string ConnectionOptions::Check() const {
  if (busy_timeout_ms < 0) {
    return "busy_timeout_ms must be >= 0";
  }
  return {};
}

Connection::Connection(const std::string& path, const ConnectionOptions& options) : path_(path) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw std::invalid_argument("storage connection options: " + problem);
  }
  const int flags = (options.read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE) |
                    SQLITE_OPEN_NOMUTEX;
  const int result = sqlite3_open_v2(path.c_str(), &db_, flags, nullptr);
  if (result != SQLITE_OK) {
    const std::string reason = db_ != nullptr ? sqlite3_errmsg(db_) : sqlite3_errstr(result);
    sqlite3_close(db_);
    db_ = nullptr;
    throw SqliteError("cannot open database '" + path + "': " + reason, result);
  }
  try {
    RIVET_SQLITE_CHECK(db_, sqlite3_extended_result_codes(db_, 1));
    RIVET_SQLITE_CHECK(db_, sqlite3_busy_timeout(db_, options.busy_timeout_ms));
    if (!options.read_only) {
      Execute("PRAGMA journal_mode=WAL");
    }
    Execute("PRAGMA synchronous=NORMAL");
    Execute("PRAGMA foreign_keys=ON");
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Connection::~Connection() { sqlite3_close(db_); }

void Connection::Execute(std::string_view sql) {
  // sqlite3_exec needs a terminated string; pragmas such as journal_mode return a row, which
  // sqlite3_exec simply discards.
  const std::string text(sql);
  char* error = nullptr;
  const int result = sqlite3_exec(db_, text.c_str(), nullptr, nullptr, &error);
  if (result != SQLITE_OK) {
    const std::string reason = error != nullptr ? error : sqlite3_errstr(result);
    sqlite3_free(error);
    ThrowSqliteError("SQLite error " + std::to_string(result) + ": " + reason + " in: " + text, result);
  }
}

Statement::Statement(sqlite3* db, std::string_view sql) : db_(db) {
  RIVET_SQLITE_CHECK(db_, sqlite3_prepare_v3(db_, sql.data(), static_cast<int>(sql.size()),
                                             SQLITE_PREPARE_PERSISTENT, &stmt_, nullptr));
}

Statement::~Statement() { sqlite3_finalize(stmt_); }

void Statement::Bind(int index, std::int64_t value) {
  RIVET_SQLITE_CHECK(db_, sqlite3_bind_int64(stmt_, index, value));
}
void Statement::Bind(int index, double value) {
  RIVET_SQLITE_CHECK(db_, sqlite3_bind_double(stmt_, index, value));
}
void Statement::Bind(int index, std::string_view value) {
  RIVET_SQLITE_CHECK(
      db_, sqlite3_bind_text(stmt_, index, value.data(), static_cast<int>(value.size()), SQLITE_TRANSIENT));
}
void Statement::BindBlob(int index, std::span<const std::uint8_t> value) {
  if (value.empty()) {
    // An empty span may have no data pointer, and SQLite binds a null pointer as NULL, not as
    // an empty blob.
    RIVET_SQLITE_CHECK(db_, sqlite3_bind_zeroblob(stmt_, index, 0));
    return;
  }
  RIVET_SQLITE_CHECK(db_, sqlite3_bind_blob64(stmt_, index, value.data(), value.size(), SQLITE_TRANSIENT));
}
void Statement::BindNull(int index) { RIVET_SQLITE_CHECK(db_, sqlite3_bind_null(stmt_, index)); }
void Statement::Bind(int index, const std::optional<std::string>& value) {
  if (value) {
    Bind(index, std::string_view(*value));
  } else {
    BindNull(index);
  }
}

bool Statement::Step() {
  const int result = sqlite3_step(stmt_);
  RIVET_SQLITE_CHECK(db_, result);
  return result == SQLITE_ROW;
}

std::int64_t Statement::ColumnInt64(int column) const { return sqlite3_column_int64(stmt_, column); }
double Statement::ColumnDouble(int column) const { return sqlite3_column_double(stmt_, column); }
std::string Statement::ColumnText(int column) const {
  const auto* text = sqlite3_column_text(stmt_, column);
  return text != nullptr ? std::string(reinterpret_cast<const char*>(text),
                                       static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column)))
                         : std::string();
}
std::vector<std::uint8_t> Statement::ColumnBlob(int column) const {
  const auto* data = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, column));
  const int size = sqlite3_column_bytes(stmt_, column);
  return data != nullptr ? std::vector<std::uint8_t>(data, data + size) : std::vector<std::uint8_t>();
}
bool Statement::ColumnIsNull(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }

StatementReset::~StatementReset() {
  sqlite3_reset(statement_.handle());
  sqlite3_clear_bindings(statement_.handle());
}

Transaction::Transaction(Connection& connection) : connection_(connection) {
  connection_.Execute("BEGIN IMMEDIATE");
}

Transaction::~Transaction() {
  if (!done_) {
    try {
      connection_.Execute("ROLLBACK");
    } catch (...) {  // NOLINT(bugprone-empty-catch): a failed rollback leaves SQLite to roll back
    }
  }
}

void Transaction::Commit() {
  connection_.Execute("COMMIT");
  done_ = true;
}

ReadTransaction::ReadTransaction(Connection& connection) : connection_(connection) {
  connection_.Execute("BEGIN");
}

ReadTransaction::~ReadTransaction() {
  try {
    connection_.Execute("ROLLBACK");
  } catch (...) {  // NOLINT(bugprone-empty-catch): nothing was written; SQLite ends the read anyway
  }
}

int SchemaVersion(Connection& connection) {
  Statement statement(connection.handle(), "PRAGMA user_version");
  statement.Step();
  return static_cast<int>(statement.ColumnInt64(0));
}

int ApplyMigrations(Connection& connection, std::span<const Migration> migrations) {
  const int newest = migrations.empty() ? 0 : migrations.back().version;
  for (const Migration& migration : migrations) {
    // Each step re-reads the version inside its write transaction, so two processes starting at
    // once apply each migration exactly once.
    Transaction transaction(connection);
    const int current = SchemaVersion(connection);
    if (current > newest) {
      throw SqliteError("database '" + connection.path() + "' has schema version " + std::to_string(current) +
                            ", newer than this software knows (" + std::to_string(newest) +
                            "); upgrade rivetd",
                        SQLITE_ERROR);
    }
    if (migration.version <= current) {
      continue;
    }
    if (migration.version != current + 1) {
      throw SqliteError("migration " + std::to_string(migration.version) + " cannot follow schema version " +
                            std::to_string(current),
                        SQLITE_ERROR);
    }
    connection.Execute(migration.sql);
    connection.Execute("PRAGMA user_version=" + std::to_string(migration.version));
    transaction.Commit();
  }
  return SchemaVersion(connection);
}

}  // namespace rivet::storage
