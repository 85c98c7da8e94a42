# Client-side stubs of the standard gRPC health protocol: the tests call the
# server's health service as any client would.
add_library(tcpcal_test_health standard/health.proto)
protobuf_generate(TARGET tcpcal_test_health LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
protobuf_generate(TARGET tcpcal_test_health LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR})
target_include_directories(tcpcal_test_health PUBLIC
  ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tcpcal_test_health PUBLIC protobuf::libprotobuf
  gRPC::grpc++)
target_compile_options(tcpcal_test_health PRIVATE -w)

# Python stubs of the project's API and of the standard protocols, generated
# at build time with protoc and Debian's grpc_python_plugin, for the Python
# client test.
file(GLOB TCPCAL_API_PROTOS RELATIVE ${PROJECT_SOURCE_DIR}/proto
     CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/proto/tcpcal/v1/*.proto)
set(TCPCAL_PYTHON_STUBS ${CMAKE_CURRENT_BINARY_DIR}/python CACHE INTERNAL "")
add_custom_command(
  OUTPUT ${TCPCAL_PYTHON_STUBS}/tcpcal/v1/service_pb2_grpc.py
         ${TCPCAL_PYTHON_STUBS}/standard/health_pb2_grpc.py
  COMMAND ${CMAKE_COMMAND} -E make_directory ${TCPCAL_PYTHON_STUBS}
  COMMAND protobuf::protoc
          -I ${PROJECT_SOURCE_DIR}/proto -I ${CMAKE_CURRENT_SOURCE_DIR}
          --python_out=${TCPCAL_PYTHON_STUBS}
          --grpc_python_out=${TCPCAL_PYTHON_STUBS}
          --plugin=protoc-gen-grpc_python=$<TARGET_FILE:gRPC::grpc_python_plugin>
          ${TCPCAL_API_PROTOS} standard/health.proto standard/reflection.proto
  DEPENDS ${PROJECT_SOURCE_DIR}/proto/tcpcal/v1/service.proto
          ${CMAKE_CURRENT_SOURCE_DIR}/standard/health.proto
          ${CMAKE_CURRENT_SOURCE_DIR}/standard/reflection.proto
  COMMENT "Generating Python stubs for the Python client test"
  VERBATIM)
add_custom_target(tcpcal_python_stubs ALL
  DEPENDS ${TCPCAL_PYTHON_STUBS}/tcpcal/v1/service_pb2_grpc.py)
