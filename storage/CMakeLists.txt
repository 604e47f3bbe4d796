# Storage: SQLite only. The repository interface and its SQLite implementation live here; it
# uses the core's record types (calibration, measurement result) and never sees gRPC.
rivet_add_library(rivet_storage
  SRCS sqlite.cc schema.cc point_codec.cc page_token.cc
  DEPS SQLite::SQLite3 rivet_core_pipeline rivet_core_calibration rivet_core_util nlohmann_json::nlohmann_json)

rivet_add_test(storage_test
  SRCS sqlite_test.cc codec_test.cc
  DEPS rivet_storage
  PREFIX storage.)
