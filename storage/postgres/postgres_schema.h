#pragma once
// The numbered migrations of the rivetd database on PostgreSQL: one counterpart of each SQLite
// migration (storage/sqlite/schema.cc), with the same version and description, in the same order, so
// that a database of either kind at version N holds the same tables, columns, constraints and
// immutability rules. Append only, like the SQLite list; a new SQLite migration needs its
// counterpart here (storage_test checks that the two lists agree).
//
// The version is recorded in schema_migrations (one row a migration applied), PostgreSQL having
// no user_version; each migration runs in its own transaction together with its row, under an
// advisory lock, so that several rivetd starting at once on one database migrate it once.
#include <span>

#include "storage/postgres/postgres.h"
#include "storage/rows/migration.h"

namespace rivet::storage {

std::span<const Migration> PostgresMigrations();

// Brings the database to the newest version; returns it. Refuses (PgError) a database that a
// newer software migrated past the newest migration known here.
int MigratePostgres(PgConnection& connection);

// The version the database is at (0 when nothing was ever applied).
int PostgresSchemaVersion(PgConnection& connection);

}  // namespace rivet::storage
