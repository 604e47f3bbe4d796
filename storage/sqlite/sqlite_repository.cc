#include "storage/sqlite/sqlite_repository.h"

#include "storage/rows/measurement_columns.h"
#include "storage/rows/session_queries.h"
#include "storage/sqlite/schema.h"

namespace rivet::storage {
namespace {

ConnectionOptions ConnectionOptionsOf(const RepositoryOptions& options) {
  ConnectionOptions connection;
  connection.busy_timeout_ms = options.busy_timeout_ms;
  return connection;
}

const RepositoryOptions& Checked(const RepositoryOptions& options) {
  if (const std::string problem = options.Check(); !problem.empty()) {
    throw std::invalid_argument("repository options: " + problem);
  }
  return options;
}

}  // namespace

SqliteRepository::SqliteRepository(const std::string& path, const RepositoryOptions& options)
    : checkpointer_(path, ConnectionOptionsOf(Checked(options))),
      pool_(path, ConnectionOptionsOf(options), options.max_connections,
            [this](Session& session) { checkpointer_.Watch(session.connection); }) {
  {
    // Migrate on a connection of its own: the sessions' statements name the newest tables.
    Connection connection(path, ConnectionOptionsOf(options));
    OpenAndMigrate(connection);
  }
  // Open one session now, so that a file that cannot be used fails here and not at first use.
  const SessionPool::Lease session = pool_.Acquire();
}

std::string SqliteRepository::HealthProblem() {
  try {
    SessionPool::Lease session = pool_.Acquire();
    return SchemaVersionProblem(SchemaVersion(session->connection), RivetMigrations().back().version);
  } catch (const std::exception& error) {
    return std::string("the database cannot be read: ") + error.what();
  }
}

std::unique_ptr<Repository> OpenSqliteRepository(const std::string& path, const RepositoryOptions& options) {
  return std::make_unique<SqliteRepository>(path, options);
}

}  // namespace rivet::storage
