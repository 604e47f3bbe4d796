# The service: a thin translation between the API (rivet_proto, translated by api/) and the core and storage.
configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/gen/server/version.h @ONLY)

# The policy file's parser: pure C++ on nlohmann-json, so that it is tested and fuzzed alone.
rivet_add_library(rivet_policy SRCS policy.cc DEPS nlohmann_json::nlohmann_json)

rivet_add_library(rivet_server
  SRCS admission.cc auth.cc calibration_service.cc camera.cc config.cc device_check_service.cc device_gate.cc genicam_camera.cc interceptors.cc logging.cc
       measure_use_case.cc measurement_service.cc metrics.cc quality_service.cc request_id.cc
       server.cc statistics_service.cc status.cc stream_gate.cc system_service.cc
  DEPS rivet_proto rivet_api rivet_core rivet_sim rivet_storage_open rivet_policy gRPC::grpc++_reflection CLI11::CLI11
       spdlog::spdlog OpenSSL::SSL prometheus-cpp::pull
  PRIVATE_DEPS PkgConfig::ARAVIS ICU::uc)
target_include_directories(rivet_server PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen)

rivet_add_executable(rivetd SRCS main.cc DEPS rivet_server)

rivet_add_test(server_test SRCS server_test.cc DEPS rivet_server)
rivet_add_test(server_service_test SRCS service_test.cc
  DEPS rivet_server rivet_sim_support rivet_service_support rivet_storage_test_records)
# The measure use case without a server: real SQLite, a simulated device.
rivet_add_test(server_measure_use_case_test SRCS measure_use_case_test.cc
  DEPS rivet_server rivet_sim_support rivet_test_util)
rivet_add_test(server_admission_test SRCS admission_test.cc DEPS rivet_server)
rivet_add_test(server_policy_test SRCS policy_test.cc DEPS rivet_policy)
rivet_add_test(server_auth_test SRCS auth_test.cc DEPS rivet_server)
rivet_add_test(server_quality_test SRCS quality_service_test.cc DEPS rivet_server rivet_storage_test_records)
rivet_add_test(server_device_gate_test SRCS device_gate_test.cc DEPS rivet_server rivet_storage_test_records)

# GenICam capture on Aravis's in-process fake camera (no hardware, nothing broadcast).
rivet_add_test(server_genicam_test SRCS genicam_camera_test.cc
  DEPS rivet_server rivet_sim_support rivet_service_support rivet_fake_camera_support PkgConfig::ARAVIS
  TIMEOUT 300)
rivet_add_test(server_metrics_test SRCS metrics_test.cc DEPS rivet_server)
rivet_add_test(server_request_id_test SRCS request_id_test.cc DEPS rivet_server)
rivet_add_test(server_logging_test SRCS logging_test.cc DEPS rivet_server)
