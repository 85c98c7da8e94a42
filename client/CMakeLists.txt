# Reading approach logs into proto problems, and the tcpcal CLI.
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

add_library(tcpcal_cli
  cli.cc
  output.cc
)
add_library(tcpcal::cli ALIAS tcpcal_cli)
target_include_directories(tcpcal_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_cli
  PUBLIC tcpcal::client tcpcal::engine absl::strings absl::str_format
)

add_executable(tcpcal tcpcal_main.cc)
target_link_libraries(tcpcal PRIVATE tcpcal::cli glog::glog)
