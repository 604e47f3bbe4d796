#pragma once
// A database of either kind for the repository tests, so that one suite runs against both
// backends: a SQLite file in a temporary folder, or a fresh database (dropped afterwards) on the
// throw-away PostgreSQL that the ctest fixture "postgres" starts (tests/postgres/test_server.sh).
// The PostgreSQL server is found through RIVET_TEST_POSTGRES_URI (a server of your own: a URI of
// the form postgresql://USER@/DATABASE?host=DIR, whose user may create databases) or else
// RIVET_TEST_POSTGRES_STATE (the fixture's folder, which ctest sets).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "storage/repository.h"
#include "tests/test_util.h"

namespace rivet::storage::testing {

enum class Backend { kSqlite, kPostgres };
const char* BackendName(Backend backend);  // "SQLite", "PostgreSQL"

class TestDatabase {
 public:
  virtual ~TestDatabase() = default;
  // What OpenRepository takes: a file's path or a postgresql:// URI.
  virtual const std::string& location() const = 0;
  std::unique_ptr<Repository> Open(const RepositoryOptions& options = {}) const {
    return OpenRepository(location(), options);
  }
  // Runs SQL beside the repository, on a connection of its own; throws std::runtime_error
  // (SqliteError, PgError or BusyError) with the database's message when it fails.
  virtual void Execute(const std::string& sql) = 0;
  // The first row of a query, each column as text.
  virtual std::vector<std::string> Row(const std::string& sql) = 0;
  std::int64_t Count(const std::string& table) {
    return std::stoll(Row("SELECT COUNT(*) FROM " + table).at(0));
  }
};

// A new, empty database; nullptr with `skip` saying why when the backend cannot be had here
// (no PostgreSQL server: the test skips with that message, it never passes silently). Where
// RIVET_REQUIRE_POSTGRES=1 (CI, .ci/run) a missing server is a failure instead: std::runtime_error
// with that message, so that a machine which lost PostgreSQL does not go green on SQLite alone.
std::unique_ptr<TestDatabase> MakeTestDatabase(Backend backend, std::string& skip);

}  // namespace rivet::storage::testing
