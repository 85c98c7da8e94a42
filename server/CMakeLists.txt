# The engine edge: proto <-> solver conversion and parallel batch solving,
# shared by the local CLI and the gRPC service.
add_library(tcpcal_engine
  batch.cc
  convert.cc
)
add_library(tcpcal::engine ALIAS tcpcal_engine)
target_include_directories(tcpcal_engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_engine
  PUBLIC tcpcal::proto tcpcal::solver Threads::Threads
)
target_link_libraries(tcpcal_engine PUBLIC absl::status absl::strings)

# The tool library and robot-model library: interfaces (store.h), drift, and
# the embedded SQLite implementation.
add_library(tcpcal_store
  drift.cc
  sqlite_store.cc
)
add_library(tcpcal::store ALIAS tcpcal_store)
target_include_directories(tcpcal_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_store
  PUBLIC tcpcal::proto absl::status absl::statusor absl::strings
  PRIVATE SQLite::SQLite3
)

# The gRPC service and the server around it.
add_library(tcpcal_service
  service.cc
  server.cc
  work_pool.cc
)
add_library(tcpcal::service ALIAS tcpcal_service)
target_include_directories(tcpcal_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_service
  PUBLIC tcpcal::engine tcpcal::grpc tcpcal::store gRPC::grpc++
         gRPC::grpc++_reflection glog::glog absl::str_format
)

add_executable(tcpcal_server tcpcal_server_main.cc)
set_target_properties(tcpcal_server PROPERTIES OUTPUT_NAME tcpcal-server)
target_link_libraries(tcpcal_server PRIVATE tcpcal::service gflags)
