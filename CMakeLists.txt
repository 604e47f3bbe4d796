# rivetd / rivetctl: software of the optical rivet-inspection head.
# One target per folder's library or binary, linked by target; includes are rooted at the
# repository ("core/image/frame.h") through the rivet_build_options interface target.
cmake_minimum_required(VERSION 3.25)
project(rivet VERSION 0.1.0 LANGUAGES CXX)

option(RIVET_BUILD_TESTS "Build the unit and integration tests" ON)
option(RIVET_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(RIVET_WERROR "Treat compiler warnings as errors" OFF)
option(RIVET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RIVET_FUZZ "Build the libFuzzer targets (clang; coverage, ASan and UBSan everywhere)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(RivetCompiler)
include(RivetDependencies)
include(RivetHelpers)

if(RIVET_BUILD_TESTS)
  enable_testing()
endif()

add_subdirectory(proto)
add_subdirectory(core)
add_subdirectory(storage)
add_subdirectory(api)
add_subdirectory(server)
add_subdirectory(clients)
add_subdirectory(tests)
