# The gRPC services and the server around them: service.cc registers one
# handler per RPC family (service.h lists them); http_server.cc is the HTTP
# front end (the JSON API, /metrics, the web page of web/).
add_library(tcpcal_service
  admission.cc
  auth.cc
  calibrate_batch_handler.cc
  calibrate_handler.cc
  calibrator.cc
  echo_service.cc
  handler_util.cc
  http_api.cc
  http_server.cc
  metrics.cc
  model_cache.cc
  observed_store.cc
  request_scan.cc
  robot_model_handlers.cc
  save_policy.cc
  server.cc
  service.cc
  service_metrics.cc
  tool_library_handlers.cc
  work_pool.cc
)
add_library(tcpcal::service ALIAS tcpcal_service)
target_include_directories(tcpcal_service PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_service
  PUBLIC tcpcal::engine tcpcal::grpc tcpcal::store gRPC::grpc++
         gRPC::grpc++_reflection glog::glog absl::str_format
  PRIVATE tcpcal::web PkgConfig::HTTPLIB ZLIB::ZLIB
)

add_executable(tcpcal_server tcpcal_server_main.cc)
set_target_properties(tcpcal_server PROPERTIES OUTPUT_NAME tcpcal-server)
target_link_libraries(tcpcal_server PRIVATE tcpcal::service gflags)
