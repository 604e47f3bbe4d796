# The service: a thin translation between the API (rivet_proto, translated by api/) and the core and storage.
add_subdirectory(cameras)
add_subdirectory(auth)

configure_file(version.h.in ${CMAKE_CURRENT_BINARY_DIR}/gen/server/version.h @ONLY)

rivet_add_library(rivet_server
  SRCS admission.cc auth/auth.cc calibration_service.cc config.cc device_check_service.cc device_gate.cc interceptors.cc logging.cc
       measure_use_case.cc measurement_service.cc metrics.cc quality_service.cc request_id.cc
       server.cc statistics_service.cc status.cc stream_gate.cc system_service.cc
  DEPS rivet_proto rivet_api rivet_core rivet_sim rivet_server_cameras rivet_storage_open rivet_policy gRPC::grpc++_reflection CLI11::CLI11
       spdlog::spdlog OpenSSL::SSL prometheus-cpp::pull
  PRIVATE_DEPS ICU::uc)
target_include_directories(rivet_server PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/gen)

rivet_add_executable(rivetd SRCS main.cc DEPS rivet_server)

rivet_add_test(server_test SRCS server_test.cc DEPS rivet_server)
rivet_add_test(server_service_test SRCS service_test.cc
  DEPS rivet_server rivet_sim_support rivet_service_support rivet_storage_test_records)
# The measure use case without a server: real SQLite, a simulated device.
rivet_add_test(server_measure_use_case_test SRCS measure_use_case_test.cc
  DEPS rivet_server rivet_sim_support rivet_test_util)
rivet_add_test(server_admission_test SRCS admission_test.cc DEPS rivet_server)
rivet_add_test(server_quality_test SRCS quality_service_test.cc DEPS rivet_server rivet_storage_test_records)
rivet_add_test(server_device_gate_test SRCS device_gate_test.cc DEPS rivet_server rivet_storage_test_records)

rivet_add_test(server_metrics_test SRCS metrics_test.cc DEPS rivet_server)
rivet_add_test(server_request_id_test SRCS request_id_test.cc DEPS rivet_server)
rivet_add_test(server_logging_test SRCS logging_test.cc DEPS rivet_server)
