# Readers of the input files into proto problems and models: approach logs
# (datasets/FORMAT.md) and robot models (URDF, DH tables). No gRPC.
add_library(tcpcal_io
  approach_log.cc
  robot_model_file.cc
  text_scan.cc
)
add_library(tcpcal::io ALIAS tcpcal_io)
target_include_directories(tcpcal_io PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_io
  PUBLIC tcpcal::proto tcpcal::solver absl::status absl::statusor absl::strings
  PRIVATE urdfdom::urdfdom_model
)
