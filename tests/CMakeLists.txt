include(GoogleTest)

# Test support (tcpcal::testing, synthetic approach logs with known ground
# truth) is defined in support/CMakeLists.txt, added from the top level so that
# it is built even without the tests.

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

# Ingest, engine edge and CLI.
tcpcal_add_test(approach_log_test SOURCES approach_log_test.cc
  LIBS tcpcal::client)
tcpcal_add_test(engine_test SOURCES engine_test.cc LIBS tcpcal::engine)
tcpcal_add_test(datasets_test SOURCES datasets_test.cc
  LIBS tcpcal::client tcpcal::engine)
tcpcal_add_test(cli_test SOURCES cli_test.cc LIBS tcpcal::proto)
add_dependencies(cli_test tcpcal)
