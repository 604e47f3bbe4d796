# The test main (fixed seeds) and helpers, integration tests, and benchmarks. Unit tests sit
# beside the code they test (core/image/frame_test.cc) and are registered in that folder.
# Shared by the tests and the benchmarks that measure simulated frames.
add_library(rivet_sim_support STATIC sim_support.cc)
target_link_libraries(rivet_sim_support PUBLIC rivet_build_options rivet_core_calibration rivet_sim)

if(RIVET_BUILD_TESTS)
  add_library(rivet_test_main STATIC test_main.cc test_util.cc)
  target_link_libraries(rivet_test_main PUBLIC rivet_build_options GTest::gtest GTest::gmock rivet_opencv)
  target_compile_definitions(rivet_test_main PRIVATE RIVET_DEFAULT_BIN_DIR="${PROJECT_BINARY_DIR}/bin")
  add_subdirectory(integration)
endif()
if(RIVET_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
