# Generated protobuf code, compiled once into one library that others link.
add_library(tcpcal_proto
  tcpcal/v1/calibration.proto
)
add_library(tcpcal::proto ALIAS tcpcal_proto)
protobuf_generate(
  TARGET tcpcal_proto
  LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}
)
target_include_directories(tcpcal_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(tcpcal_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to warn about.
target_compile_options(tcpcal_proto PRIVATE -w)
