#include "storage/testing/test_databases.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "storage/postgres/postgres.h"
#include "storage/sqlite/sqlite.h"

namespace rivet::storage::testing {
namespace {

class SqliteTestDatabase final : public TestDatabase {
 public:
  SqliteTestDatabase() : path_((dir_.path() / "rivet.db").string()) {}
  const std::string& location() const override { return path_; }
  void Execute(const std::string& sql) override { Connection(path_).Execute(sql); }
  std::vector<std::string> Row(const std::string& sql) override {
    Connection connection(path_);
    Statement statement(connection.handle(), sql);
    std::vector<std::string> row;
    if (!statement.Step()) return row;
    for (int i = 0; i < sqlite3_column_count(statement.handle()); ++i) row.push_back(statement.ColumnText(i));
    return row;
  }

 private:
  const rivet::testing::TempDir dir_;
  const std::string path_;
};

// "postgresql://USER@/DATABASE?QUERY" with DATABASE replaced.
std::string WithDatabase(const std::string& uri, const std::string& database) {
  const std::size_t slash = uri.find("@/");
  const std::size_t query = uri.find('?', slash == std::string::npos ? 0 : slash);
  if (slash == std::string::npos) throw std::invalid_argument("test PostgreSQL URI '" + uri + "' has no @/");
  return uri.substr(0, slash + 2) + database + (query == std::string::npos ? "" : uri.substr(query));
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  std::string content = text.str();
  while (!content.empty() && (content.back() == '\n' || content.back() == ' ')) content.pop_back();
  return content;
}

// The server's URI, or empty with `skip` saying why there is none.
std::string PostgresServerUri(std::string& skip) {
  if (const char* uri = std::getenv("RIVET_TEST_POSTGRES_URI"); uri != nullptr && *uri != '\0') return uri;
  const char* state = std::getenv("RIVET_TEST_POSTGRES_STATE");
  if (state == nullptr || *state == '\0') {
    skip =
        "no PostgreSQL for the tests: run them with ctest (its fixture 'postgres' starts one), or set "
        "RIVET_TEST_POSTGRES_URI=postgresql://USER@/postgres?host=SOCKET_DIR";
    return {};
  }
  std::string uri = ReadFile(std::string(state) + "/uri");
  if (uri.empty()) {
    skip = ReadFile(std::string(state) + "/skip");
    if (skip.empty())
      skip = "the ctest fixture 'postgres' left neither uri nor skip in " + std::string(state);
  }
  return uri;
}

bool PostgresRequired() {
  const char* required = std::getenv("RIVET_REQUIRE_POSTGRES");
  return required != nullptr && std::string_view(required) == "1";
}

class PostgresTestDatabase final : public TestDatabase {
 public:
  explicit PostgresTestDatabase(std::string server_uri) : server_uri_(std::move(server_uri)) {
    static std::atomic<int> counter{0};
    name_ = "rivet_test_" + std::to_string(getpid()) + "_" + std::to_string(counter++);
    PgConnection admin(server_uri_);
    admin.Execute("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
    // FILE_COPY: a plain copy of template1, faster than WAL_LOG for a small template.
    admin.Execute("CREATE DATABASE " + name_ + " STRATEGY FILE_COPY");
    uri_ = WithDatabase(server_uri_, name_);
  }
  ~PostgresTestDatabase() override {
    try {
      PgConnection(server_uri_).Execute("DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
    } catch (...) {  // NOLINT(bugprone-empty-catch): the server's folder is removed with it anyway
    }
  }
  const std::string& location() const override { return uri_; }
  void Execute(const std::string& sql) override { PgConnection(uri_).Execute(sql); }
  std::vector<std::string> Row(const std::string& sql) override {
    PgConnection connection(uri_);
    PgStatement statement(connection, sql);
    std::vector<std::string> row;
    if (!statement.Step()) return row;
    for (int i = 0; i < statement.ColumnCount(); ++i) row.push_back(statement.ColumnText(i));
    return row;
  }

 private:
  std::string server_uri_, name_, uri_;
};

}  // namespace

const char* BackendName(Backend backend) { return backend == Backend::kSqlite ? "SQLite" : "PostgreSQL"; }

std::unique_ptr<TestDatabase> MakeTestDatabase(Backend backend, std::string& skip) {
  if (backend == Backend::kSqlite) return std::make_unique<SqliteTestDatabase>();
  const std::string uri = PostgresServerUri(skip);
  if (uri.empty() && PostgresRequired()) throw std::runtime_error("RIVET_REQUIRE_POSTGRES=1, and " + skip);
  if (uri.empty()) return nullptr;
  return std::make_unique<PostgresTestDatabase>(uri);
}

}  // namespace rivet::storage::testing
