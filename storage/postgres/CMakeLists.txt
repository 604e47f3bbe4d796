# The PostgreSQL implementation of the repository (many hosts on one database server): the only
# library that links libpq.
rivet_add_library(rivet_storage_postgres
  SRCS postgres.cc postgres_schema.cc pg_statement_columns.cc postgres_repository.cc
  DEPS rivet_storage PostgreSQL::PostgreSQL)

# rivetctl migrate: one station's SQLite history copied into PostgreSQL and verified.
rivet_add_library(rivet_storage_migration
  SRCS postgres_migration.cc
  DEPS rivet_storage_open rivet_storage_sqlite rivet_storage_postgres)

rivet_add_test(storage_postgres_test
  SRCS postgres_test.cc postgres_migration_test.cc
  DEPS rivet_storage_migration rivet_storage_test_records rivet_storage_test_databases
  PREFIX storage.
  PROPERTIES ${RIVET_POSTGRES_TEST_PROPERTIES})
