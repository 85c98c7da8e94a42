# Client-side stubs of the standard gRPC health protocol: the tests call the
# server's health service as any client would.
add_library(tcpcal_test_health grpc/health/v1/health.proto)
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
