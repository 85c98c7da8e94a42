# The command-line flag parser of tcpcal and tcpcal-bench (plain C++).
add_library(tcpcal_flags
  flags.cc
)
add_library(tcpcal::flags ALIAS tcpcal_flags)
target_include_directories(tcpcal_flags PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_flags PRIVATE absl::strings)

# Reading approach logs into proto problems (no gRPC).
add_library(tcpcal_client
  approach_log.cc
  robot_model_file.cc
)
add_library(tcpcal::client ALIAS tcpcal_client)
target_include_directories(tcpcal_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_client
  PUBLIC tcpcal::proto tcpcal::solver absl::status absl::statusor absl::strings
  PRIVATE urdfdom::urdfdom_model
)

# tcpcal::Client, the thin C++ client library of tcpcal-server.
add_library(tcpcal_rpc_client
  client.cc
)
add_library(tcpcal::rpc_client ALIAS tcpcal_rpc_client)
target_include_directories(tcpcal_rpc_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_rpc_client
  PUBLIC tcpcal::client tcpcal::grpc gRPC::grpc++ absl::status absl::statusor
  PRIVATE absl::strings
)

# The tcpcal command line.
add_library(tcpcal_cli
  cli.cc
  cli_tools.cc
  output.cc
)
add_library(tcpcal::cli ALIAS tcpcal_cli)
target_include_directories(tcpcal_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_cli
  PUBLIC tcpcal::client tcpcal::rpc_client tcpcal::engine absl::strings
         absl::str_format absl::time
  PRIVATE tcpcal::flags
)

add_executable(tcpcal tcpcal_main.cc)
target_link_libraries(tcpcal PRIVATE tcpcal::cli glog::glog)

# The README's example: a cell program calibrating a file (run by the tests).
add_executable(calibrate_file examples/calibrate_file.cc)
target_link_libraries(calibrate_file PRIVATE tcpcal::rpc_client)
