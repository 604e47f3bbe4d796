# Storage: the repository interface and its two implementations, SQLite (one host) and
# PostgreSQL (many hosts on one database server), side by side; it uses the core's record types
# (calibration, measurement result) and never sees gRPC.
# The two byte formats a client or a stored row brings in (points, page tokens), apart from the
# databases: their fuzz targets need only this.
rivet_add_library(rivet_storage_codec
  SRCS rows/point_codec.cc rows/page_token.cc
  DEPS rivet_core_measurement rivet_core_util)

rivet_add_library(rivet_storage
  SRCS sqlite/sqlite.cc sqlite/schema.cc rows/measurement_columns.cc sqlite/session.cc sqlite/checkpointer.cc
       sqlite/sqlite_repository.cc sqlite/calibration_store.cc sqlite/measurement_store.cc sqlite/study_store.cc sqlite/device_check_store.cc
       repository_rules.cc postgres/postgres.cc postgres/postgres_schema.cc postgres/postgres_repository.cc
       postgres/postgres_migration.cc rows/row_digest.cc
  DEPS rivet_storage_codec SQLite::SQLite3 PostgreSQL::PostgreSQL rivet_core_measurement
       rivet_core_calibration_record rivet_core_image rivet_core_util nlohmann_json::nlohmann_json)

# Records with every field set, for the tests, the benchmark and the fuzz targets' seeds.
if(RIVET_BUILD_TESTS OR RIVET_BUILD_BENCHMARKS OR RIVET_FUZZ)
  rivet_add_library(rivet_storage_test_records SRCS testing/test_records.cc DEPS rivet_storage)
endif()

# The repository suite runs against both backends (storage/testing/test_databases.h): the PostgreSQL
# cases on a throw-away server that the fixture "postgres" starts before them and stops after
# them, whatever their outcome (tests/postgres/test_server.sh); without the server's binaries
# they skip, saying so.
if(RIVET_BUILD_TESTS OR RIVET_BUILD_BENCHMARKS)
  rivet_add_library(rivet_storage_test_databases SRCS testing/test_databases.cc DEPS rivet_storage rivet_test_util)
endif()
if(RIVET_BUILD_TESTS)
  set(RIVET_POSTGRES_TEST_STATE ${PROJECT_BINARY_DIR}/postgres-test)
  add_test(NAME storage.postgres_start
    COMMAND ${PROJECT_SOURCE_DIR}/tests/postgres/test_server.sh start ${RIVET_POSTGRES_TEST_STATE})
  add_test(NAME storage.postgres_stop
    COMMAND ${PROJECT_SOURCE_DIR}/tests/postgres/test_server.sh stop ${RIVET_POSTGRES_TEST_STATE})
  set_tests_properties(storage.postgres_start PROPERTIES FIXTURES_SETUP postgres LABELS unit TIMEOUT 60)
  set_tests_properties(storage.postgres_stop PROPERTIES FIXTURES_CLEANUP postgres LABELS unit TIMEOUT 60)
endif()

rivet_add_test(storage_test
  SRCS sqlite/sqlite_test.cc sqlite/schema_test.cc rows/codec_test.cc repository_test.cc study_store_test.cc
       postgres/postgres_test.cc postgres/postgres_migration_test.cc
       device_check_store_test.cc
  DEPS rivet_storage rivet_storage_test_records rivet_storage_test_databases rivet_core_stats
  PREFIX storage.
  PROPERTIES FIXTURES_REQUIRED postgres ENVIRONMENT RIVET_TEST_POSTGRES_STATE=${RIVET_POSTGRES_TEST_STATE})

rivet_add_benchmark(storage_bench SRCS repository_bench.cc
  DEPS rivet_storage rivet_storage_test_records rivet_storage_test_databases rivet_core_stats)
