# The test main (fixed seeds) and helpers, integration tests, and benchmarks. Unit tests sit
# beside the code they test (core/image/frame_test.cc) and are registered in that folder.
# Shared by the tests and the benchmarks that measure simulated frames.
add_library(rivet_sim_support STATIC sim_support.cc)
target_link_libraries(rivet_sim_support PUBLIC rivet_build_options rivet_core_calibration rivet_sim)
# Aravis's fake camera showing simulated frames (tests/fake_camera_support.h).
add_library(rivet_fake_camera_support STATIC fake_camera_support.cc)
target_link_libraries(rivet_fake_camera_support PUBLIC rivet_build_options rivet_core_image PkgConfig::ARAVIS)
# The simulated heads other than the nominal one (tests/sim_devices.h), for every evaluation.
add_library(rivet_sim_devices STATIC sim_devices.cc)
target_link_libraries(rivet_sim_devices PUBLIC rivet_build_options rivet_sim)

# Temporary folders, free loopback ports and the build's binaries, without GoogleTest: also
# linked by the benchmarks that start rivetd.
add_library(rivet_test_util STATIC test_util.cc)
target_link_libraries(rivet_test_util PUBLIC rivet_build_options)
target_compile_definitions(rivet_test_util PRIVATE RIVET_DEFAULT_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
# The built rivetd as a child process (integration tests, load_bench, crash_bench).
add_library(rivet_server_process STATIC integration/server_process.cc)
target_link_libraries(rivet_server_process PUBLIC rivet_build_options rivet_client rivet_test_util)
# What a client of the real rivetd needs in the tests and benchmarks: a calibrated simulated
# device, Measure requests, hostile frames, the server's memory, the database as SQLite reads it.
add_library(rivet_service_support STATIC service_support.cc)
target_link_libraries(rivet_service_support PUBLIC rivet_build_options rivet_client rivet_api
  rivet_sim_support rivet_storage_sqlite ZLIB::ZLIB)

if(RIVET_BUILD_TESTS)
  # Throw-away CAs and certificates made by openssl, for the tests over real TLS (GoogleTest's
  # assertions: only where the tests are built, not in the fuzz preset).
  add_library(rivet_test_certificates STATIC integration/test_certificates.cc)
  target_link_libraries(rivet_test_certificates PUBLIC rivet_build_options rivet_server_process GTest::gtest)
  add_library(rivet_test_main STATIC test_main.cc)
  target_link_libraries(rivet_test_main PUBLIC rivet_build_options rivet_test_util GTest::gtest GTest::gmock
    rivet_opencv)
  add_subdirectory(integration)
endif()
if(RIVET_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
# The fuzz targets: libFuzzer binaries in the fuzz preset, seed-and-mutant replays in make test.
if(RIVET_FUZZ OR RIVET_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()

# The containers, proven on the host (no Docker engine runs here): the runtime image's package
# list against the built binaries, and the Dockerfile and compose.yaml against each other.
if(RIVET_BUILD_TESTS)
  add_test(NAME docker_runtime_packages
    COMMAND ${RIVET_PYTHON3} -m unittest --verbose runtime_packages_test
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/docker)
  set_tests_properties(docker_runtime_packages PROPERTIES
    LABELS unit TIMEOUT 120
    ENVIRONMENT "RIVET_DEFAULT_BIN_DIR=${PROJECT_BINARY_DIR}/bin;PYTHONDONTWRITEBYTECODE=1")
  add_test(NAME docker_container_config
    COMMAND ${RIVET_PYTHON3} -m unittest --verbose container_config_test
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/docker)
  set_tests_properties(docker_container_config PROPERTIES
    LABELS unit TIMEOUT 60 ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
endif()
