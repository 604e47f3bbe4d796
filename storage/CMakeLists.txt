# Storage: SQLite only. The repository interface and its SQLite implementation live here.
rivet_add_library(rivet_storage
  SRCS sqlite.cc schema.cc
  DEPS SQLite::SQLite3)

rivet_add_test(storage_test SRCS sqlite_test.cc DEPS rivet_storage)
