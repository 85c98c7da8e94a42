# The controllers' own tool-data formats (KUKA $config.dat, ABB RAPID
# tooldata, FANUC TP listings, URScript set_tcp): export and import. Plain
# C++17 and Eigen, no protobuf, no gRPC, so that the CLI and the server can
# both use it; the rotation conversions of the input logs come from
# tcpcal::solver (solver/rotation.h).
add_library(tcpcal_controllers
  abb.cc
  conventions.cc
  fanuc.cc
  kuka.cc
  text.cc
  tool_data.cc
  ur.cc
)
add_library(tcpcal::controllers ALIAS tcpcal_controllers)
target_include_directories(tcpcal_controllers PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_controllers
  PUBLIC Eigen3::Eigen absl::status absl::statusor
  PRIVATE tcpcal::solver absl::strings absl::str_format
)
