# Storage: SQLite only. The repository interface and its SQLite implementation live here; it
# uses the core's record types (calibration, measurement result) and never sees gRPC.
rivet_add_library(rivet_storage
  SRCS sqlite.cc schema.cc point_codec.cc page_token.cc measurement_columns.cc session.cc checkpointer.cc
       sqlite_repository.cc calibration_store.cc measurement_store.cc part_statistics.cc
       study_store.cc quality_statistics.cc device_check_store.cc
  DEPS SQLite::SQLite3 rivet_core_pipeline rivet_core_stats rivet_core_calibration rivet_core_util nlohmann_json::nlohmann_json)

# Records with every field set, for the tests, the benchmark and the fuzz targets' seeds.
if(RIVET_BUILD_TESTS OR RIVET_BUILD_BENCHMARKS OR RIVET_FUZZ)
  rivet_add_library(rivet_storage_test_records SRCS test_records.cc DEPS rivet_storage)
endif()

rivet_add_test(storage_test
  SRCS sqlite_test.cc schema_test.cc codec_test.cc repository_test.cc part_statistics_test.cc
       study_store_test.cc quality_statistics_test.cc device_check_store_test.cc
  DEPS rivet_storage rivet_storage_test_records
  PREFIX storage.)

rivet_add_benchmark(storage_bench SRCS repository_bench.cc DEPS rivet_storage rivet_storage_test_records)
