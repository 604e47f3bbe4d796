#pragma once
// A thin, strict layer over the SQLite C API:
//   - every call that can fail goes through RIVET_SQLITE_CHECK, which turns any error into a
//     SqliteError naming the file, line and SQLite's own message;
//   - a Statement is prepared once and finalized by its destructor; StatementReset is the scope
//     guard that resets and clears it after each use, whatever path the use takes;
//   - a Connection opens a file with the settings every rivetd process uses: WAL journal,
//     synchronous=NORMAL (durable at each checkpoint; no corruption on power loss in WAL mode),
//     foreign keys on, and a busy timeout so several processes can share one file.
#include <sqlite3.h>

#include <cstdint>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "storage/rows/migration.h"

namespace rivet::storage {

class SqliteError : public std::runtime_error {
 public:
  SqliteError(const std::string& message, int code) : std::runtime_error(message), code_(code) {}
  int code() const { return code_; }

 private:
  int code_;
};

// Throws SqliteError when `result` is not SQLITE_OK / SQLITE_ROW / SQLITE_DONE.
void CheckSqlite(sqlite3* db, int result, const char* expression, const char* file, int line);

#define RIVET_SQLITE_CHECK(db, expr) ::rivet::storage::CheckSqlite((db), (expr), #expr, __FILE__, __LINE__)

struct ConnectionOptions {
  // How long a writer waits for another process's lock before SQLITE_BUSY, in milliseconds.
  int busy_timeout_ms = 5000;
  bool read_only = false;
  std::string Check() const;
};

class Connection {
 public:
  // Opens (creating when missing, unless read-only) the database file at `path`.
  Connection(const std::string& path, const ConnectionOptions& options = {});
  ~Connection();
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  sqlite3* handle() const { return db_; }
  const std::string& path() const { return path_; }
  // Runs one or more statements that return no rows.
  void Execute(std::string_view sql);

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

class StatementReset;

class Statement {
 public:
  using ResetScope = StatementReset;  // its scope guard (storage/rows/session_queries.h's ResetGuard)
  Statement(sqlite3* db, std::string_view sql);
  ~Statement();
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  // Parameters are 1-based, as in SQLite.
  void Bind(int index, std::int64_t value);
  void Bind(int index, double value);
  void Bind(int index, std::string_view value);
  void BindBlob(int index, std::span<const std::uint8_t> value);
  void BindNull(int index);
  void Bind(int index, const std::optional<std::string>& value);

  // Steps once: true when a row is available, false when done.
  bool Step();
  std::int64_t ColumnInt64(int column) const;
  double ColumnDouble(int column) const;
  std::string ColumnText(int column) const;
  std::vector<std::uint8_t> ColumnBlob(int column) const;
  bool ColumnIsNull(int column) const;

  sqlite3_stmt* handle() const { return stmt_; }

 private:
  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

// Resets a statement and clears its bindings when the scope ends.
class StatementReset {
 public:
  explicit StatementReset(Statement& statement) : statement_(statement) {}
  ~StatementReset();
  StatementReset(const StatementReset&) = delete;
  StatementReset& operator=(const StatementReset&) = delete;

 private:
  Statement& statement_;
};

// BEGIN IMMEDIATE ... COMMIT, rolled back when the scope ends without Commit(). IMMEDIATE takes
// the write lock up front, so two processes never deadlock upgrading a read lock.
class Transaction {
 public:
  explicit Transaction(Connection& connection);
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void Commit();

 private:
  Connection& connection_;
  bool done_ = false;
};

// BEGIN (deferred) ... ROLLBACK: several reads from one snapshot, and one lock taken for all of
// them rather than one per statement. Only for reads; writes go through Transaction.
class ReadTransaction {
 public:
  explicit ReadTransaction(Connection& connection);
  ~ReadTransaction();
  ReadTransaction(const ReadTransaction&) = delete;
  ReadTransaction& operator=(const ReadTransaction&) = delete;

 private:
  Connection& connection_;
};

// Applies the migrations whose version exceeds the database's user_version; returns the version
// the database is at afterwards. Refuses a database newer than the newest known migration.
int ApplyMigrations(Connection& connection, std::span<const Migration> migrations);

int SchemaVersion(Connection& connection);

}  // namespace rivet::storage
