# The calibration engine: Eigen and Ceres only, no protobuf, no gRPC, no I/O.
# Public headers: calibration.h, kinematics.h, rotation.h. Everything under
# internal/ (namespace tcpcal::internal) is the solver's own, included only by
# the solver and its tests: the stages of Solve() over their fit state, one
# file per method, and the closed form and statistics they share.
add_library(tcpcal_solver
  calibration.cc
  kinematics.cc
  rotation.cc
  # The model and its formulations, one file per method.
  internal/model.cc
  internal/linear_model.cc
  internal/pivot_model.cc
  internal/pairwise_model.cc
  internal/base_tool.cc
  internal/direct_input.cc
  # Stage 2, the tool frame: its rows, its start, fit and summary.
  internal/rotation_manifold.cc
  internal/frame_rows.cc
  internal/frame_information.cc
  internal/frame_start.cc
  internal/frame_fit.cc
  internal/frame_summary.cc
  # The stages of Solve(), in order.
  internal/fit_state.cc
  internal/observability.cc
  internal/initial_guess.cc
  internal/robust_fit.cc
  internal/outliers.cc
  internal/refine.cc
  internal/summarise.cc
  internal/repetitions.cc
  internal/result_guard.cc
  # Shared pieces.
  internal/statistics.cc
  internal/validation.cc
)
add_library(tcpcal::solver ALIAS tcpcal_solver)
target_include_directories(tcpcal_solver PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_solver
  PUBLIC Eigen3::Eigen
  PRIVATE Ceres::ceres
)
