#pragma once
// The numbered schema steps of both databases (storage/sqlite/schema.cc and
// storage/postgres/postgres_schema.cc, one counterpart a number).

namespace rivet::storage {

// One numbered schema step. Migrations are applied in order; the database records the last one
// applied (SQLite: `PRAGMA user_version`; PostgreSQL: schema_migrations), and each is applied in
// its own transaction together with that record.
struct Migration {
  int version;
  const char* description;
  const char* sql;
};

}  // namespace rivet::storage
