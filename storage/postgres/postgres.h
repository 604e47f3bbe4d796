#pragma once
// A thin, strict layer over libpq, the PostgreSQL counterpart of sqlite.h:
//   - every failed call throws: BusyError when the server cannot be had (a lost or refused
//     connection, a server shutting down, too many connections, a serialisation failure or a
//     deadlock: nothing was written and a retry may succeed), ConflictError for a unique
//     violation, PgError naming the SQLSTATE and the server's message for everything else;
//   - a PgStatement is prepared once on its connection (a server-side prepared statement) and
//     used like a SQLite statement: Bind, Step through the rows, read columns, Reset. It takes
//     SQLite's numbered parameters ("?1", "?11"), so that the SQL that storage/ builds for both
//     databases is written once; they are renumbered densely ($1, $2 in order of first use),
//     because PostgreSQL must know the type of every parameter up to the highest, and a query
//     shape that leaves ?2..?10 out would otherwise not prepare;
//   - parameters go as text (numbers as their shortest exact decimal), blobs as binary; results
//     come as text, so a double read back is the double that was written.
#include <libpq-fe.h>

#include <cstdint>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "storage/repository.h"  // IsPostgresUri, RedactedPostgresUri

namespace rivet::storage {

class PgError : public std::runtime_error {
 public:
  PgError(const std::string& message, std::string sqlstate)
      : std::runtime_error(message), sqlstate_(std::move(sqlstate)) {}
  const std::string& sqlstate() const { return sqlstate_; }

 private:
  std::string sqlstate_;
};

class PgConnection {
 public:
  // Connects to `uri`. BusyError when the server cannot be reached or refuses.
  explicit PgConnection(const std::string& uri);
  ~PgConnection();
  PgConnection(const PgConnection&) = delete;
  PgConnection& operator=(const PgConnection&) = delete;

  PGconn* handle() const { return conn_; }
  // Runs one or more statements without parameters (BEGIN, DDL, a migration's script).
  void Execute(std::string_view sql);
  // Connected and outside any transaction: safe to hand to the next caller.
  bool Reusable() const;
  // A name for the next prepared statement of this connection.
  std::string NextStatementName();

 private:
  PGconn* conn_ = nullptr;
  int statements_ = 0;
};

class PgStatementReset;

class PgStatement {
 public:
  using ResetScope = PgStatementReset;  // its scope guard (storage/rows/session_queries.h's ResetGuard)
  PgStatement(PgConnection& connection, std::string_view sql);
  ~PgStatement();  // deallocates the prepared statement
  PgStatement(const PgStatement&) = delete;
  PgStatement& operator=(const PgStatement&) = delete;

  // Parameters are SQLite's numbers (1-based, as written in the SQL). A number the SQL does
  // not use is ignored, as SQLite ignores a parameter no expression reads.
  void Bind(int index, std::int64_t value);
  void Bind(int index, double value);
  void Bind(int index, std::string_view value);
  void BindBlob(int index, std::span<const std::uint8_t> value);
  void BindNull(int index);

  // Executes on the first call; true while a row is available.
  bool Step();
  std::int64_t ColumnInt64(int column) const;  // a boolean column reads as 0 or 1
  double ColumnDouble(int column) const;
  std::string ColumnText(int column) const;
  std::vector<std::uint8_t> ColumnBlob(int column) const;  // a bytea column
  bool ColumnIsNull(int column) const;
  int ColumnCount() const { return result_ ? PQnfields(result_.get()) : 0; }
  // Rows the executed statement changed (INSERT, UPDATE, DELETE).
  std::int64_t ChangedRows() const;

  // Forgets the result and the bindings.
  void Reset();

 private:
  void Set(int index, std::string value, int format);
  const char* Value(int column) const;

  struct ResultDeleter {
    void operator()(PGresult* result) const { PQclear(result); }
  };
  PgConnection& connection_;
  std::string name_;
  std::vector<int> slot_of_;  // SQLite number -> 0-based libpq parameter, -1 when unused
  std::vector<std::string> values_;
  std::vector<bool> null_;
  std::vector<int> formats_;  // 0 text, 1 binary
  std::unique_ptr<PGresult, ResultDeleter> result_;
  int row_ = -1;
};

// Resets a statement when the scope ends (StatementReset's counterpart).
class PgStatementReset {
 public:
  explicit PgStatementReset(PgStatement& statement) : statement_(statement) {}
  ~PgStatementReset() { statement_.Reset(); }
  PgStatementReset(const PgStatementReset&) = delete;
  PgStatementReset& operator=(const PgStatementReset&) = delete;

 private:
  PgStatement& statement_;
};

// BEGIN ... COMMIT, rolled back when the scope ends without Commit(). READ COMMITTED: each
// statement sees what was committed before it started, which is what lets an INSERT that waited
// on another transaction's row read that row next. `read_only` opens a REPEATABLE READ READ ONLY
// snapshot instead, for several reads as of one moment.
class PgTransaction {
 public:
  explicit PgTransaction(PgConnection& connection, bool read_only = false);
  ~PgTransaction();
  PgTransaction(const PgTransaction&) = delete;
  PgTransaction& operator=(const PgTransaction&) = delete;
  void Commit();

 private:
  PgConnection& connection_;
  bool done_ = false;
};

}  // namespace rivet::storage
