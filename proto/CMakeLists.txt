# Generated protobuf code, compiled once into libraries that others link:
#   tcpcal::proto  the messages (no gRPC; the solver edge and CLI use these)
#   tcpcal::grpc   the service stubs (server and client library only)
set(TCPCAL_PROTOS
  tcpcal/v1/robot_model.proto
  tcpcal/v1/calibration.proto
  tcpcal/v1/tool_library.proto
  tcpcal/v1/service.proto
)

add_library(tcpcal_proto ${TCPCAL_PROTOS} result_util.cc)
add_library(tcpcal::proto ALIAS tcpcal_proto)
protobuf_generate(
  TARGET tcpcal_proto
  LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}
  OUT_VAR tcpcal_proto_sources
)
target_include_directories(tcpcal_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR}
                                              ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to warn about.
set_source_files_properties(${tcpcal_proto_sources} PROPERTIES
                            COMPILE_OPTIONS -w)

add_library(tcpcal_grpc tcpcal/v1/service.proto)
add_library(tcpcal::grpc ALIAS tcpcal_grpc)
protobuf_generate(
  TARGET tcpcal_grpc
  LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>"
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}
)
target_include_directories(tcpcal_grpc PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tcpcal_grpc PUBLIC tcpcal::proto gRPC::grpc++)
target_compile_options(tcpcal_grpc PRIVATE -w)

# The .proto files are the API for other languages too: tests generate Python
# stubs from them with Debian's grpc_python_plugin.
set(TCPCAL_PROTO_DIR ${CMAKE_CURRENT_SOURCE_DIR} CACHE INTERNAL "")
