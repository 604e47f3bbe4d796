# rivet_proto: the generated API (messages and gRPC stubs) that the server and every client link.
set(RIVET_PROTO_FILES
  grpc/health/v1/health.proto
  rivet/v1/calibration.proto
  rivet/v1/device_check.proto
  rivet/v1/measurement.proto
  rivet/v1/measurement_service.proto
  rivet/v1/quality.proto
  rivet/v1/statistics.proto
  rivet/v1/system.proto
)

set(generated_dir ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${generated_dir})
set(generated_srcs)
foreach(proto ${RIVET_PROTO_FILES})
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  set(outs
    ${generated_dir}/${stem}.pb.cc ${generated_dir}/${stem}.pb.h
    ${generated_dir}/${stem}.grpc.pb.cc ${generated_dir}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${generated_dir}
      --grpc_out=${generated_dir}
      --plugin=protoc-gen-grpc=${RIVET_GRPC_CPP_PLUGIN}
      ${CMAKE_CURRENT_SOURCE_DIR}/${proto}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${proto} protobuf::protoc
    COMMENT "protoc ${proto}"
    VERBATIM)
  list(APPEND generated_srcs ${outs})
endforeach()

add_library(rivet_proto STATIC ${generated_srcs})
# Generated code is not ours to warn about; consumers see its headers as system headers.
target_include_directories(rivet_proto SYSTEM PUBLIC ${generated_dir})
target_link_libraries(rivet_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# The .proto sources, for reflection-free clients (the Python MES example generates from them).
set(RIVET_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "")
