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

# The same files as one descriptor set with their comments (protoc's --include_source_info), for
# what describes the API from the protos themselves (rivetweb's OpenAPI document): the compiled-in
# descriptors carry no comments.
set(RIVET_PROTO_DESCRIPTOR_SET ${generated_dir}/rivet_api.desc CACHE INTERNAL "")
set(proto_paths)
foreach(proto ${RIVET_PROTO_FILES})
  list(APPEND proto_paths ${CMAKE_CURRENT_SOURCE_DIR}/${proto})
endforeach()
add_custom_command(
  OUTPUT ${RIVET_PROTO_DESCRIPTOR_SET}
  COMMAND protobuf::protoc
    --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
    --include_source_info --include_imports
    --descriptor_set_out=${RIVET_PROTO_DESCRIPTOR_SET}
    ${proto_paths}
  DEPENDS ${proto_paths} protobuf::protoc
  COMMENT "protoc: the API's descriptor set with comments"
  VERBATIM)
add_custom_target(rivet_proto_descriptor_set DEPENDS ${RIVET_PROTO_DESCRIPTOR_SET})

add_library(rivet_proto STATIC ${generated_srcs})
# Generated code is not ours to warn about; consumers see its headers as system headers.
target_include_directories(rivet_proto SYSTEM PUBLIC ${generated_dir})
target_link_libraries(rivet_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
# The .proto sources, for reflection-free clients (the Python MES example generates from them).
set(RIVET_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "")
