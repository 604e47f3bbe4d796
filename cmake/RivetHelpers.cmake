# rivet_add_library(NAME SRCS ... DEPS ...): a first-party static library.
# rivet_add_executable(NAME SRCS ... DEPS ...): a first-party binary.
# rivet_add_test(NAME SRCS ... DEPS ... [LABELS ...] [PREFIX p] [PROPERTIES k v ...] [DEFINES ...]): a GoogleTest
#   binary with the project's test main (fixed random seeds), registered with ctest test by test
#   (named "<p>Suite.Test" with a PREFIX, so that `ctest -R <p>` selects one module's tests);
#   PROPERTIES are more ctest properties of every test (e.g. FIXTURES_REQUIRED, ENVIRONMENT).
include(CMakeParseArguments)
include(GoogleTest)

function(rivet_add_library name)
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SRCS})
  target_link_libraries(${name} PUBLIC rivet_build_options ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
endfunction()

function(rivet_add_executable name)
  cmake_parse_arguments(ARG "" "OUTPUT_NAME" "SRCS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  target_link_libraries(${name} PRIVATE rivet_build_options ${ARG_DEPS})
  if(ARG_OUTPUT_NAME)
    set_target_properties(${name} PROPERTIES OUTPUT_NAME ${ARG_OUTPUT_NAME})
  endif()
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
endfunction()

function(rivet_add_test name)
  if(NOT RIVET_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "TIMEOUT;PREFIX" "SRCS;DEPS;LABELS;PROPERTIES;DEFINES" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  target_link_libraries(${name} PRIVATE rivet_build_options rivet_test_main ${ARG_DEPS})
  target_compile_definitions(${name} PRIVATE ${ARG_DEFINES})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests)
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name}
    TEST_PREFIX "${ARG_PREFIX}"
    WORKING_DIRECTORY ${PROJECT_BINARY_DIR}
    PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT} ${ARG_PROPERTIES}
    DISCOVERY_TIMEOUT 60)
endfunction()

function(rivet_add_benchmark name)
  if(NOT RIVET_BUILD_BENCHMARKS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "" "SRCS;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SRCS})
  target_link_libraries(${name} PRIVATE rivet_build_options benchmark::benchmark ${ARG_DEPS})
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endfunction()

# rivet_embed_files(OUT header.h FILES path=kName ...): a header holding the files as string views
# (cmake/embed_files.cmake), regenerated when one changes; add OUT to a target's sources.
# rivet_embed_bytes(OUT header.h FILE data.bin NAME kName): a header with the file's bytes as
# `inline constexpr unsigned char kName[]` (binary files, which rivet_embed_files' raw strings
# cannot hold), regenerated when the file changes.
function(rivet_embed_bytes)
  cmake_parse_arguments(ARG "" "OUT;FILE;NAME" "" ${ARGN})
  add_custom_command(OUTPUT ${ARG_OUT}
    COMMAND ${CMAKE_COMMAND} "-DOUT=${ARG_OUT}" "-DFILE=${ARG_FILE}" "-DNAME=${ARG_NAME}"
            -P ${PROJECT_SOURCE_DIR}/cmake/embed_bytes.cmake
    DEPENDS ${ARG_FILE} ${PROJECT_SOURCE_DIR}/cmake/embed_bytes.cmake
    COMMENT "Embedding ${ARG_OUT}" VERBATIM)
endfunction()

function(rivet_embed_files)
  cmake_parse_arguments(ARG "" "OUT" "FILES" ${ARGN})
  set(entries "")
  set(depends "")
  foreach(entry IN LISTS ARG_FILES)
    string(REPLACE "=" ";" parts "${entry}")
    list(GET parts 0 file)
    list(GET parts 1 name)
    get_filename_component(file "${file}" ABSOLUTE)
    list(APPEND entries "${file}=${name}")
    list(APPEND depends "${file}")
  endforeach()
  string(REPLACE ";" "|" joined "${entries}")
  add_custom_command(OUTPUT ${ARG_OUT}
    COMMAND ${CMAKE_COMMAND} "-DOUT=${ARG_OUT}" "-DFILES=${joined}" -P ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    DEPENDS ${depends} ${PROJECT_SOURCE_DIR}/cmake/embed_files.cmake
    COMMENT "Embedding ${ARG_OUT}" VERBATIM)
endfunction()
