#include "storage/postgres/postgres.h"

#include <algorithm>
#include <charconv>
#include <cstring>

#include "storage/errors.h"

namespace rivet::storage {
namespace {

constexpr unsigned kBoolOid = 16;  // pg_type.oid of boolean (catalog/pg_type_d.h BOOLOID)

// What a SQLSTATE means for the caller: may a retry succeed (BusyError), is it a write that
// contradicts what is stored (ConflictError), or something else (PgError).
[[noreturn]] void ThrowFor(const std::string& sqlstate, const std::string& message) {
  const std::string klass = sqlstate.substr(0, 2);
  if (klass == "08" ||                               // connection exception
      klass == "53" ||                               // insufficient resources (too many connections)
      klass == "57" ||                               // operator intervention (shutdown, crash)
      sqlstate == "40001" || sqlstate == "40P01" ||  // serialisation failure, deadlock
      sqlstate == "55P03") {                         // lock not available
    throw BusyError(message);
  }
  if (sqlstate == "23505") throw ConflictError(message);
  throw PgError(message, sqlstate);
}

// Throws for a failed result (or a connection that broke under it); does nothing for success.
void Check(PGconn* conn, const PGresult* result, std::string_view what) {
  const ExecStatusType status = PQresultStatus(result);
  if (result != nullptr &&
      (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK || status == PGRES_EMPTY_QUERY)) {
    return;
  }
  const char* sqlstate = result != nullptr ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  const char* reason = result != nullptr ? PQresultErrorMessage(result) : "";
  if (reason == nullptr || *reason == '\0') reason = PQerrorMessage(conn);
  std::string message = "PostgreSQL: " + std::string(reason);
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  message += " (in: " + std::string(what.substr(0, 200)) + ")";
  if (PQstatus(conn) != CONNECTION_OK) {
    throw BusyError("the PostgreSQL connection was lost: " + message);
  }
  ThrowFor(sqlstate != nullptr ? sqlstate : "", message);
}

struct ResultDeleter {
  void operator()(PGresult* result) const { PQclear(result); }
};
using Result = std::unique_ptr<PGresult, ResultDeleter>;

// "?12" -> "$k", k the dense number of 12 in order of first use. Storage's SQL has no string
// literal holding a question mark, so every '?' followed by digits is a parameter.
std::string Renumber(std::string_view sql, std::vector<int>& slot_of) {
  std::string out;
  out.reserve(sql.size());
  int next = 0;
  for (std::size_t i = 0; i < sql.size(); ++i) {
    if (sql[i] != '?' || i + 1 >= sql.size() || sql[i + 1] < '0' || sql[i + 1] > '9') {
      out += sql[i];
      continue;
    }
    int number = 0;
    std::size_t j = i + 1;
    while (j < sql.size() && sql[j] >= '0' && sql[j] <= '9') number = number * 10 + (sql[j++] - '0');
    if (static_cast<int>(slot_of.size()) <= number) slot_of.resize(static_cast<std::size_t>(number) + 1, -1);
    int& slot = slot_of[static_cast<std::size_t>(number)];
    if (slot < 0) slot = next++;
    out += '$';
    out += std::to_string(slot + 1);
    i = j - 1;
  }
  return out;
}

}  // namespace

PgConnection::PgConnection(const std::string& uri) {
  conn_ = PQconnectdb(uri.c_str());
  if (conn_ == nullptr) throw BusyError("cannot connect to PostgreSQL: out of memory");
  if (PQstatus(conn_) != CONNECTION_OK) {
    std::string reason = PQerrorMessage(conn_);
    while (!reason.empty() && (reason.back() == '\n' || reason.back() == ' ')) reason.pop_back();
    PQfinish(conn_);
    conn_ = nullptr;
    throw BusyError("cannot connect to PostgreSQL at " + RedactedPostgresUri(uri) + ": " + reason);
  }
  // Notices (e.g. "relation already exists, skipping") are not errors: keep them off stderr.
  PQsetNoticeProcessor(
      conn_, [](void*, const char*) {}, nullptr);
}

PgConnection::~PgConnection() { PQfinish(conn_); }

void PgConnection::Execute(std::string_view sql) {
  const std::string text(sql);
  const Result result(PQexec(conn_, text.c_str()));
  Check(conn_, result.get(), text);
}

std::string PgConnection::NextStatementName() {
  std::string name(1, 's');  // (not "s" + ...: GCC 12 warns wrongly of an overlapping memcpy)
  name += std::to_string(++statements_);
  return name;
}

bool PgConnection::Reusable() const {
  return PQstatus(conn_) == CONNECTION_OK && PQtransactionStatus(conn_) == PQTRANS_IDLE;
}

PgStatement::PgStatement(PgConnection& connection, std::string_view sql)
    : connection_(connection), name_(connection.NextStatementName()) {
  const std::string text = Renumber(sql, slot_of_);
  int count = 0;
  for (const int slot : slot_of_) count = std::max(count, slot + 1);
  values_.resize(static_cast<std::size_t>(count));
  null_.assign(static_cast<std::size_t>(count), true);
  formats_.assign(static_cast<std::size_t>(count), 0);
  const Result result(PQprepare(connection_.handle(), name_.c_str(), text.c_str(), 0, nullptr));
  Check(connection_.handle(), result.get(), text);
}

PgStatement::~PgStatement() {
  // Not in a failed transaction (it refuses every command until it ends) nor on a lost
  // connection: the server forgets the statement with its session anyway.
  if (connection_.handle() == nullptr || PQstatus(connection_.handle()) != CONNECTION_OK ||
      PQtransactionStatus(connection_.handle()) == PQTRANS_INERROR) {
    return;
  }
  PQclear(PQexec(connection_.handle(), ("DEALLOCATE " + name_).c_str()));
}

void PgStatement::Set(int index, std::string value, int format) {
  if (index < 1) throw std::out_of_range("parameter ?" + std::to_string(index) + ": numbers start at 1");
  if (index >= static_cast<int>(slot_of_.size())) return;  // the SQL does not use it
  const int slot = slot_of_[static_cast<std::size_t>(index)];
  if (slot < 0) return;
  const auto i = static_cast<std::size_t>(slot);
  values_[i] = std::move(value);
  null_[i] = false;
  formats_[i] = format;
}

void PgStatement::Bind(int index, std::int64_t value) { Set(index, std::to_string(value), 0); }

void PgStatement::Bind(int index, double value) {
  char buffer[32];
  const auto end = std::to_chars(buffer, buffer + sizeof buffer, value).ptr;  // shortest exact
  Set(index, std::string(buffer, end), 0);
}

void PgStatement::Bind(int index, std::string_view value) { Set(index, std::string(value), 0); }

void PgStatement::BindBlob(int index, std::span<const std::uint8_t> value) {
  Set(index, std::string(reinterpret_cast<const char*>(value.data()), value.size()), 1);
}

void PgStatement::BindNull(int index) {
  if (index >= 1 && index < static_cast<int>(slot_of_.size())) {
    const int slot = slot_of_[static_cast<std::size_t>(index)];
    if (slot >= 0) null_[static_cast<std::size_t>(slot)] = true;
  }
}

bool PgStatement::Step() {
  if (!result_) {
    std::vector<const char*> values(values_.size());
    std::vector<int> lengths(values_.size());
    for (std::size_t i = 0; i < values_.size(); ++i) {
      values[i] = null_[i] ? nullptr : values_[i].data();
      lengths[i] = static_cast<int>(values_[i].size());
    }
    result_.reset(PQexecPrepared(connection_.handle(), name_.c_str(), static_cast<int>(values.size()),
                                 values.data(), lengths.data(), formats_.data(), 0));
    Check(connection_.handle(), result_.get(), name_);
    row_ = -1;
  }
  return ++row_ < PQntuples(result_.get());
}

const char* PgStatement::Value(int column) const {
  if (!result_ || row_ < 0 || row_ >= PQntuples(result_.get()) || column >= PQnfields(result_.get())) {
    throw std::logic_error("no row or no column " + std::to_string(column) + " to read");
  }
  return PQgetvalue(result_.get(), row_, column);
}

std::int64_t PgStatement::ColumnInt64(int column) const {
  const char* text = Value(column);
  if (PQftype(result_.get(), column) == kBoolOid) return text[0] == 't' ? 1 : 0;
  std::int64_t value = 0;
  std::from_chars(text, text + std::strlen(text), value);  // NULL reads as 0, as in SQLite
  return value;
}

double PgStatement::ColumnDouble(int column) const {
  const char* text = Value(column);
  double value = 0.0;
  std::from_chars(text, text + std::strlen(text), value);
  return value;
}

std::string PgStatement::ColumnText(int column) const {
  const char* text = Value(column);
  return {text, static_cast<std::size_t>(PQgetlength(result_.get(), row_, column))};
}

std::vector<std::uint8_t> PgStatement::ColumnBlob(int column) const {
  const char* text = Value(column);
  std::size_t size = 0;
  unsigned char* bytes = PQunescapeBytea(reinterpret_cast<const unsigned char*>(text), &size);
  if (bytes == nullptr) throw std::bad_alloc();
  std::vector<std::uint8_t> blob(bytes, bytes + size);
  PQfreemem(bytes);
  return blob;
}

bool PgStatement::ColumnIsNull(int column) const {
  Value(column);
  return PQgetisnull(result_.get(), row_, column) != 0;
}

std::int64_t PgStatement::ChangedRows() const {
  if (!result_) return 0;
  const char* text = PQcmdTuples(result_.get());
  std::int64_t rows = 0;
  std::from_chars(text, text + std::strlen(text), rows);
  return rows;
}

void PgStatement::Reset() {
  result_.reset();
  row_ = -1;
  null_.assign(null_.size(), true);
  formats_.assign(formats_.size(), 0);
}

PgTransaction::PgTransaction(PgConnection& connection, bool read_only) : connection_(connection) {
  connection_.Execute(read_only ? "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY" : "BEGIN");
}

PgTransaction::~PgTransaction() {
  if (done_) return;
  try {
    connection_.Execute("ROLLBACK");
  } catch (...) {  // NOLINT(bugprone-empty-catch): the pool closes a connection left in a transaction
  }
}

void PgTransaction::Commit() {
  connection_.Execute("COMMIT");
  done_ = true;
}

}  // namespace rivet::storage
