# Storage: the repository interface (repository.h, its rules, errors) and what both databases
# share (rows/: the column lists, the queries, the row mappers), then its two implementations,
# each its own library: SQLite (sqlite/, one host) and PostgreSQL (postgres/, many hosts on one
# database server, libpq; with the SQLite -> PostgreSQL migration tool). Only what opens a
# PostgreSQL database links libpq. It uses the core's record types (calibration, measurement
# result) and never sees gRPC.

# The two byte formats a client or a stored row brings in (points, page tokens), apart from the
# databases: their fuzz targets need only this.
rivet_add_library(rivet_storage_codec
  SRCS rows/point_codec.cc rows/page_token.cc
  DEPS rivet_core_measurement rivet_core_util)

# The interface and the rows both databases share: neither SQLite nor libpq.
rivet_add_library(rivet_storage
  SRCS repository.cc repository_rules.cc rows/measurement_columns.cc rows/row_digest.cc
  DEPS rivet_storage_codec rivet_core_measurement rivet_core_calibration_record rivet_core_image rivet_core_util
       nlohmann_json::nlohmann_json)

# Records with every field set, for the tests, the benchmark and the fuzz targets' seeds.
if(RIVET_BUILD_TESTS OR RIVET_BUILD_BENCHMARKS OR RIVET_FUZZ)
  rivet_add_library(rivet_storage_test_records SRCS testing/test_records.cc DEPS rivet_storage)
endif()

# The repository suite runs against both backends (storage/testing/test_databases.h): the
# PostgreSQL cases on a throw-away server that the fixture "postgres" starts before them and stops
# after them, whatever their outcome (tests/postgres/test_server.sh); without the server's binaries
# they skip, saying so.
if(RIVET_BUILD_TESTS OR RIVET_BUILD_BENCHMARKS)
  rivet_add_library(rivet_storage_test_databases SRCS testing/test_databases.cc
    DEPS rivet_storage_open rivet_test_util)
endif()
if(RIVET_BUILD_TESTS)
  set(RIVET_POSTGRES_TEST_STATE ${PROJECT_BINARY_DIR}/postgres-test)
  add_test(NAME storage.postgres_start
    COMMAND ${PROJECT_SOURCE_DIR}/tests/postgres/test_server.sh start ${RIVET_POSTGRES_TEST_STATE})
  add_test(NAME storage.postgres_stop
    COMMAND ${PROJECT_SOURCE_DIR}/tests/postgres/test_server.sh stop ${RIVET_POSTGRES_TEST_STATE})
  set_tests_properties(storage.postgres_start PROPERTIES FIXTURES_SETUP postgres LABELS unit TIMEOUT 60)
  set_tests_properties(storage.postgres_stop PROPERTIES FIXTURES_CLEANUP postgres LABELS unit TIMEOUT 60)
  # What every suite that reaches PostgreSQL sets (here and in postgres/).
  set(RIVET_POSTGRES_TEST_PROPERTIES
    FIXTURES_REQUIRED postgres ENVIRONMENT RIVET_TEST_POSTGRES_STATE=${RIVET_POSTGRES_TEST_STATE})
endif()

# The implementations (their suites need the fixture above).
add_subdirectory(sqlite)
add_subdirectory(postgres)

# OpenRepository: a postgresql:// URI opens PostgreSQL, anything else a SQLite file; links both.
rivet_add_library(rivet_storage_open
  SRCS open_repository.cc
  DEPS rivet_storage rivet_storage_sqlite rivet_storage_postgres)

# The interface's suites, on both backends.
rivet_add_test(storage_test
  SRCS repository_test.cc repository_study_test.cc repository_device_check_test.cc
       repository_assignable_cause_test.cc
  DEPS rivet_storage_test_records rivet_storage_test_databases rivet_core_stats
  PREFIX storage.
  PROPERTIES ${RIVET_POSTGRES_TEST_PROPERTIES})
rivet_add_test(storage_rows_test SRCS rows/codec_test.cc DEPS rivet_storage_codec PREFIX storage.)

rivet_add_benchmark(storage_bench SRCS repository_bench.cc
  DEPS rivet_storage_test_records rivet_storage_test_databases rivet_core_stats)
