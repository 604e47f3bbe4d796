# Benchmarks and evaluation programs (Google Benchmark); `make bench` runs them.
rivet_add_benchmark(sim_bench SRCS sim_bench.cc DEPS rivet_sim)
add_executable(eval_calibration eval_calibration.cc)
target_link_libraries(eval_calibration PRIVATE rivet_build_options rivet_core_calibration rivet_sim)
set_target_properties(eval_calibration PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
rivet_add_benchmark(crossings_bench SRCS crossings_bench.cc DEPS rivet_core_crossings rivet_sim)
add_executable(eval_measurement eval_measurement.cc)
target_link_libraries(eval_measurement PRIVATE rivet_build_options rivet_core_pipeline rivet_core_calibration rivet_sim)
set_target_properties(eval_measurement PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
