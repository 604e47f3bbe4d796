#pragma once
// The numbered migrations of the rivetd database. Append only: a released migration is never
// edited, so every database can be brought from any older version to the newest.
#include <span>

#include "storage/sqlite/sqlite.h"

namespace rivet::storage {

std::span<const Migration> RivetMigrations();

// Opens the database at `path`, creating the file and its folder's schema when missing, and
// brings it to the newest schema version.
int OpenAndMigrate(Connection& connection);

}  // namespace rivet::storage
