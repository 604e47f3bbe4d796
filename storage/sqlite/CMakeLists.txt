# The SQLite implementation of the repository (one host): WAL, pooled sessions, one writer at a
# time, numbered migrations by PRAGMA user_version.
rivet_add_library(rivet_storage_sqlite
  SRCS sqlite.cc schema.cc session.cc checkpointer.cc statement_columns.cc sqlite_repository.cc
       measurement_store.cc
  DEPS rivet_storage SQLite::SQLite3)

rivet_add_test(storage_sqlite_test
  SRCS sqlite_test.cc schema_test.cc
  DEPS rivet_storage_sqlite rivet_storage_test_records rivet_test_util
  PREFIX storage.)
