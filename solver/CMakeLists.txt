# The calibration engine: Eigen and Ceres only, no protobuf, no gRPC.
add_library(tcpcal_solver
  calibration.cc
  kinematics.cc
  linear_model.cc
  rotation.cc
  statistics.cc
)
add_library(tcpcal::solver ALIAS tcpcal_solver)
target_include_directories(tcpcal_solver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_solver
  PUBLIC Eigen3::Eigen
  PRIVATE Ceres::ceres
)
