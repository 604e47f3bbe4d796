# The MES example client. The build writes the Python stubs of the API into
# ${PROJECT_BINARY_DIR}/python (rivet/v1/*_pb2.py, *_pb2_grpc.py) and copies the client beside
# them, so that folder runs as it is and is what an integrator copies:
#   python3 build/release/python/rivet_mes.py --help
# The unit tests run the sources of this folder against those stubs.
set(RIVET_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "")

# Not grpc/health/v1/health.proto: its package would be a `grpc` folder on sys.path, which
# python3-grpcio's own `grpc` package shadows, and the client does not need it.
set(python_protos
  rivet/v1/calibration.proto
  rivet/v1/measurement.proto
  rivet/v1/measurement_service.proto
  rivet/v1/quality.proto
  rivet/v1/statistics.proto
  rivet/v1/system.proto
)
set(python_outputs)
foreach(proto ${python_protos})
  string(REGEX REPLACE "\\.proto$" "" stem ${proto})
  set(outs ${RIVET_PYTHON_DIR}/${stem}_pb2.py ${RIVET_PYTHON_DIR}/${stem}_pb2_grpc.py)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${RIVET_PYTHON_DIR}
    COMMAND protobuf::protoc
      --proto_path=${RIVET_PROTO_DIR}
      --python_out=${RIVET_PYTHON_DIR}
      --grpc_out=${RIVET_PYTHON_DIR}
      --plugin=protoc-gen-grpc=${RIVET_GRPC_PYTHON_PLUGIN}
      ${RIVET_PROTO_DIR}/${proto}
    DEPENDS ${RIVET_PROTO_DIR}/${proto} protobuf::protoc
    COMMENT "protoc (Python) ${proto}"
    VERBATIM)
  list(APPEND python_outputs ${outs})
endforeach()

set(client_modules rivet_mes.py mes_work_order.py mes_retry.py mes_transport.py)
foreach(module ${client_modules})
  add_custom_command(
    OUTPUT ${RIVET_PYTHON_DIR}/${module}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${module} ${RIVET_PYTHON_DIR}/${module}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}
    COMMENT "copy ${module} to python/"
    VERBATIM)
  list(APPEND python_outputs ${RIVET_PYTHON_DIR}/${module})
endforeach()

# Part of the default build (ALL), so `make build` leaves a runnable client.
add_custom_target(rivet_python ALL DEPENDS ${python_outputs})

if(RIVET_BUILD_TESTS)
  # CSV parsing, keys, retry policy, output and exit codes: no network, no server.
  add_test(NAME python_mes_unit
    COMMAND ${RIVET_PYTHON3} -m unittest discover --start-directory ${CMAKE_CURRENT_SOURCE_DIR}
      --pattern "*_test.py" --verbose)
  set_tests_properties(python_mes_unit PROPERTIES
    LABELS unit
    TIMEOUT 60
    ENVIRONMENT "PYTHONPATH=${RIVET_PYTHON_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
