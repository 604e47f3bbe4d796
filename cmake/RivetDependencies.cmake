# Every third-party dependency is a Debian 12 package (docker/packages.txt) found here, once.
find_package(Threads REQUIRED)
find_package(Protobuf 3.21 REQUIRED)      # CMake's FindProtobuf: Debian ships no config file
find_package(gRPC 1.51 CONFIG REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SQLite3 3.40 REQUIRED)
find_package(OpenSSL REQUIRED)            # libcrypto: SHA-256 of frames and source images
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 2.1 CONFIG REQUIRED)
find_package(spdlog 1.10 REQUIRED)
if(RIVET_BUILD_TESTS)
  find_package(GTest 1.12 REQUIRED)
endif()
if(RIVET_BUILD_BENCHMARKS)
  find_package(benchmark 1.7 REQUIRED)
endif()

# OpenCV's Debian config exports plain library names, not namespaced targets: wrap them.
add_library(rivet_opencv INTERFACE)
target_include_directories(rivet_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rivet_opencv INTERFACE ${OpenCV_LIBS})

find_program(RIVET_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
