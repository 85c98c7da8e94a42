include(GoogleTest)

# Test support: synthetic approach logs with known ground truth.
add_library(tcpcal_testing
  support/synthetic.cc
)
add_library(tcpcal::testing ALIAS tcpcal_testing)
target_include_directories(tcpcal_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_testing PUBLIC tcpcal::solver)

# tcpcal_add_test(NAME SOURCES... LIBS ...): one gtest binary, its tests
# registered with ctest one by one. Tests find the shared datasets through
# TCPCAL_SHARED_DIR and the built CLI through TCPCAL_CLI.
function(tcpcal_add_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    TCPCAL_SHARED_DIR="${TCPCAL_SHARED_DIR}"
    TCPCAL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    TCPCAL_CLI="$<TARGET_FILE:tcpcal>")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

# Solver (no proto).
tcpcal_add_test(rotation_test SOURCES rotation_test.cc LIBS tcpcal::solver)
tcpcal_add_test(calibration_test SOURCES calibration_test.cc
  LIBS tcpcal::solver tcpcal::testing Ceres::ceres)
tcpcal_add_test(monte_carlo_test SOURCES monte_carlo_test.cc
  LIBS tcpcal::solver tcpcal::testing)
# Forward kinematics, checked through the model files and the engine edge.
tcpcal_add_test(kinematics_test SOURCES kinematics_test.cc
  LIBS tcpcal::solver tcpcal::client tcpcal::engine)

# Ingest, engine edge and CLI.
tcpcal_add_test(approach_log_test SOURCES approach_log_test.cc
  LIBS tcpcal::client)
tcpcal_add_test(robot_model_file_test SOURCES robot_model_file_test.cc
  LIBS tcpcal::client tcpcal::engine)
tcpcal_add_test(engine_test SOURCES engine_test.cc LIBS tcpcal::engine)
tcpcal_add_test(datasets_test SOURCES datasets_test.cc
  LIBS tcpcal::client tcpcal::engine)
tcpcal_add_test(cli_test SOURCES cli_test.cc LIBS tcpcal::proto)
add_dependencies(cli_test tcpcal)
# Joint-angle logs through the engine edge and the binary.
tcpcal_add_test(joint_log_test SOURCES joint_log_test.cc
  LIBS tcpcal::client tcpcal::engine)
add_dependencies(joint_log_test tcpcal)

# The shared yardstick on the joint-angle datasets (their robot models come
# from the .args files beside the logs).
add_test(NAME check_datasets_joints
  COMMAND /usr/bin/python3 ${TCPCAL_SHARED_DIR}/tools/check_datasets.py
          $<TARGET_FILE:tcpcal> -- ${TCPCAL_SHARED_DIR}/datasets/joints)
set_tests_properties(check_datasets_joints PROPERTIES TIMEOUT 120)
