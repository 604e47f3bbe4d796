# libFuzzer targets for every parser of outside input (issue 11), one file per target.
# - The fuzz preset (clang, RIVET_FUZZ=ON: every first-party object carries the coverage and the
#   sanitizers) links each with libFuzzer's main; `make fuzz` runs each (tests/fuzz/run.sh).
# - Every other build with tests links each with replay_main.cc instead, and ctest runs it on its
#   seeds and a fixed number of fixed-seed mutants of them (fuzz_replay_<target>, seconds each):
#   the contracts checked in make test with the release compiler. A crash file found by fuzzing
#   goes into tests/fuzz/regressions/<target>/, which the replay runs too, until it is fixed;
#   then it becomes a unit test beside its parser.
# rivet_fuzz_targets: the targets alone (what make test's short fuzzing builds: it takes the seed
# corpora the release build wrote); rivet_fuzzers: the targets and their seeds (make fuzz).
add_custom_target(rivet_fuzz_targets)
add_custom_target(rivet_fuzzers ALL)
add_dependencies(rivet_fuzzers rivet_fuzz_targets)
if(NOT RIVET_FUZZ)
  add_library(rivet_fuzz_replay_main STATIC replay_main.cc)
  target_link_libraries(rivet_fuzz_replay_main PRIVATE rivet_build_options)
endif()
# Mutants per seed in make test: 5 s for all eight targets on the development machine (scene JSON
# 3 s, frames 1 s: each accepted scene is rendered, each accepted frame decoded).
set(RIVET_FUZZ_REPLAY_MUTATIONS 5000)

function(rivet_add_fuzzer name)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE rivet_build_options ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  add_dependencies(rivet_fuzz_targets ${name})
  if(RIVET_FUZZ)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    return()
  endif()
  target_link_libraries(${name} PRIVATE rivet_fuzz_replay_main)
  set(inputs ${PROJECT_BINARY_DIR}/fuzz/seeds/${name})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
    list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${name})
  endif()
  add_test(NAME fuzz_replay_${name}
    COMMAND ${name} --mutations ${RIVET_FUZZ_REPLAY_MUTATIONS} ${inputs}
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}/fuzz)
  set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS unit TIMEOUT 120)
endfunction()

rivet_add_fuzzer(frame_fuzz DEPS rivet_core_image)
rivet_add_fuzzer(calibration_json_fuzz DEPS rivet_core_calibration_record)
rivet_add_fuzzer(target_json_fuzz DEPS rivet_core_calibration_record)
rivet_add_fuzzer(scene_json_fuzz DEPS rivet_sim)
rivet_add_fuzzer(calibration_set_json_fuzz DEPS rivet_sim)
rivet_add_fuzzer(page_token_fuzz DEPS rivet_storage_codec)
rivet_add_fuzzer(point_codec_fuzz DEPS rivet_storage_codec)
rivet_add_fuzzer(policy_fuzz DEPS rivet_policy)

# The seed corpora, written from the tests' own records at build time (fuzz/seeds/<target>/).
add_executable(fuzz_seeds fuzz_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE rivet_build_options rivet_core_image rivet_core_calibration rivet_sim
  rivet_storage rivet_storage_test_records rivet_opencv)
set(rivet_fuzz_seeds_stamp ${PROJECT_BINARY_DIR}/fuzz/seeds/.written)
add_custom_command(OUTPUT ${rivet_fuzz_seeds_stamp}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${PROJECT_BINARY_DIR}/fuzz/seeds
  COMMAND fuzz_seeds ${PROJECT_BINARY_DIR}/fuzz/seeds
  COMMAND ${CMAKE_COMMAND} -E touch ${rivet_fuzz_seeds_stamp}
  DEPENDS fuzz_seeds
  COMMENT "Writing the fuzz targets' seed corpora")
add_custom_target(rivet_fuzz_seeds DEPENDS ${rivet_fuzz_seeds_stamp})
add_dependencies(rivet_fuzzers rivet_fuzz_seeds)
