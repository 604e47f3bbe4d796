// OpenRepository, the factory: the one place that links both backends (target rivet_storage_open).
#include "storage/repository.h"

namespace rivet::storage {

std::unique_ptr<Repository> OpenRepository(const std::string& database, const RepositoryOptions& options) {
  if (IsPostgresUri(database)) return OpenPostgresRepository(database, options);
  return OpenSqliteRepository(database, options);
}

}  // namespace rivet::storage
