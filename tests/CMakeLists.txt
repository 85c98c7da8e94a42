include(GoogleTest)

# Test support (tcpcal::testing, synthetic approach logs with known ground
# truth) is defined in support/CMakeLists.txt, added from the top level so that
# it is built even without the tests.

# tcpcal_add_test(NAME [DATASETS] SOURCES... LIBS ...): one gtest binary, its
# tests registered with ctest one by one. Tests find the project's datasets
# through TCPCAL_DATASETS_DIR and the built CLI through TCPCAL_CLI. DATASETS:
# the binary reads the datasets, and its main() first checks that they are
# there (support/datasets_main.cc). FILTER: a gtest filter of the cases to
# register one by one (the others are registered by the caller).
function(tcpcal_add_test name)
  cmake_parse_arguments(ARG "DATASETS" "FILTER" "SOURCES;LIBS" ${ARGN})
  if(ARG_DATASETS)
    add_executable(${name} ${ARG_SOURCES}
                   ${CMAKE_CURRENT_SOURCE_DIR}/support/datasets_main.cc)
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest)
  else()
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  endif()
  target_compile_definitions(${name} PRIVATE
    TCPCAL_DATASETS_DIR="${TCPCAL_DATASETS_DIR}"
    TCPCAL_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    TCPCAL_CLI="$<TARGET_FILE:tcpcal>")
  if(ARG_FILTER)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_FILTER ${ARG_FILTER})
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
  endif()
endfunction()

# The test support library's process and folder helpers.
tcpcal_add_test(support_test SOURCES support_test.cc LIBS tcpcal::testing)

# Solver (no proto), one binary per unit of solver/ (solver_test_util.h:
# the helpers they share). Ceres for the tests that check against it or
# include the solver's internal headers.
tcpcal_add_test(rotation_test SOURCES rotation_test.cc LIBS tcpcal::solver)
tcpcal_add_test(statistics_test SOURCES statistics_test.cc LIBS tcpcal::solver)
foreach(unit
    cost_functions linear_model
    pivot_model pairwise_model base_tool direct_input repetitions
    robust_fit observability covariance solve
    frame_rows frame_solve frame_monte_carlo)
  tcpcal_add_test(${unit}_test SOURCES ${unit}_test.cc
    LIBS tcpcal::solver tcpcal::testing Ceres::ceres)
endforeach()
# The synthetic generator of tests/support, checked against the datasets.
tcpcal_add_test(synthetic_test DATASETS SOURCES synthetic_test.cc
  LIBS tcpcal::solver tcpcal::testing)
tcpcal_add_test(monte_carlo_test SOURCES monte_carlo_test.cc
  LIBS tcpcal::solver tcpcal::testing)
# Forward kinematics, checked through the model files and the engine edge.
tcpcal_add_test(kinematics_test SOURCES kinematics_test.cc
  LIBS tcpcal::solver tcpcal::io tcpcal::engine)

# Ingest, engine edge and CLI.
tcpcal_add_test(text_scan_test SOURCES text_scan_test.cc LIBS tcpcal::io)
tcpcal_add_test(approach_log_test DATASETS SOURCES approach_log_test.cc
  LIBS tcpcal::io tcpcal::testing)
tcpcal_add_test(robot_model_file_test DATASETS SOURCES robot_model_file_test.cc
  LIBS tcpcal::io tcpcal::engine tcpcal::testing)
tcpcal_add_test(engine_test SOURCES engine_test.cc
  LIBS tcpcal::engine tcpcal::testing)
# No input takes the process down: hostile problems (hostile_inputs.h)
# with every loss and formulation through the edge and the solver, the
# guard in front of Ceres and the last guard of Solve().
tcpcal_add_test(hostile_input_test SOURCES hostile_input_test.cc
  LIBS tcpcal::engine tcpcal::solver tcpcal::testing Ceres::ceres)
tcpcal_add_test(datasets_test DATASETS SOURCES datasets_test.cc
  LIBS tcpcal::io tcpcal::engine)
tcpcal_add_test(output_test DATASETS SOURCES output_test.cc LIBS tcpcal::cli)
tcpcal_add_test(flags_test SOURCES flags_test.cc LIBS tcpcal::flags)
tcpcal_add_test(commands_test SOURCES commands_test.cc LIBS tcpcal::cli_commands)
tcpcal_add_test(cli_test DATASETS SOURCES cli_test.cc LIBS tcpcal::proto tcpcal::testing)
add_dependencies(cli_test tcpcal)

# The tool library and robot-model store: real SQLite files in a temp dir,
# and a real PostgreSQL server that the binary starts itself. The SQLite
# cases are ctest tests one by one; the PostgreSQL ones run as one ctest
# test, in one process, so that they share one server (initdb takes seconds
# on a busy machine).
tcpcal_add_test(drift_test SOURCES drift_test.cc LIBS tcpcal::store)
tcpcal_add_test(store_test SOURCES store_test.cc
  LIBS tcpcal::store tcpcal::testing SQLite::SQLite3 PkgConfig::LIBPQ
       Threads::Threads
  FILTER "-*Postgres*")
add_test(NAME store_test_postgres
  COMMAND store_test --gtest_filter=*Postgres*)
set_tests_properties(store_test_postgres PROPERTIES TIMEOUT 300)

# Client-side stubs of the standard gRPC protocols the tests speak.
add_subdirectory(proto)

# The server's bounded solver pool.
tcpcal_add_test(work_pool_test SOURCES work_pool_test.cc LIBS tcpcal::service)
# The service's units on their own: the save policy and the robot-model
# cache, on real SQLite files.
tcpcal_add_test(save_policy_test SOURCES save_policy_test.cc
  LIBS tcpcal::service tcpcal::testing)
tcpcal_add_test(model_cache_test SOURCES model_cache_test.cc
  LIBS tcpcal::service tcpcal::io tcpcal::testing)

# The gRPC service in process: a real server on 127.0.0.1, real SQLite.
tcpcal_add_test(server_test DATASETS SOURCES server_test.cc
  LIBS tcpcal::service tcpcal::client tcpcal::testing tcpcal_test_health)

# Access control and transport security: TLS, mutual TLS, tokens and
# roles, saved_by, pages, names, a locked store (certificates made by the
# test with openssl).
tcpcal_add_test(security_test DATASETS SOURCES security_test.cc
  LIBS tcpcal::service tcpcal::client tcpcal::testing SQLite::SQLite3)
add_dependencies(security_test tcpcal)

# The issue's hostile requests against tcpcal-server as a process with its
# default flags: statuses, messages, the server staying up, peak memory.
tcpcal_add_test(hostile_test DATASETS SOURCES hostile_test.cc
  LIBS tcpcal::client tcpcal::testing SQLite::SQLite3)
target_compile_definitions(hostile_test PRIVATE
  TCPCAL_SERVER="$<TARGET_FILE:tcpcal_server>")
add_dependencies(hostile_test tcpcal_server)

# tcpcal-server as a process (signals, restarts) and the CLI against it.
tcpcal_add_test(server_process_test DATASETS SOURCES server_process_test.cc
  LIBS tcpcal::client tcpcal::testing tcpcal_test_health SQLite::SQLite3)
target_compile_definitions(server_process_test PRIVATE
  TCPCAL_SERVER="$<TARGET_FILE:tcpcal_server>"
  TCPCAL_EXAMPLE="$<TARGET_FILE:calibrate_file>")
add_dependencies(server_process_test tcpcal_server tcpcal calibrate_file)

# The crash inputs of hostile_inputs.h through tcpcal-server as a process
# and through the CLI, locally and with --server.
tcpcal_add_test(hostile_input_server_test DATASETS
  SOURCES hostile_input_server_test.cc LIBS tcpcal::client tcpcal::testing)
target_compile_definitions(hostile_input_server_test PRIVATE
  TCPCAL_SERVER="$<TARGET_FILE:tcpcal_server>")
add_dependencies(hostile_input_server_test tcpcal_server tcpcal)

# The client's target lists and request ids (no server).
tcpcal_add_test(client_test SOURCES client_test.cc LIBS tcpcal::client)

# Several tcpcal-server replicas on one PostgreSQL server that the binary
# starts itself: a replica SIGKILLed and restarted under eight clients'
# saves, retries on another replica, replicas that stop or turn NOT_SERVING
# avoided, the database going away and back. One ctest test, one process:
# the cases share the PostgreSQL server.
add_executable(replicas_test replicas_test.cc)
target_link_libraries(replicas_test PRIVATE tcpcal::client tcpcal::testing
  tcpcal_test_health GTest::gtest_main)
target_compile_definitions(replicas_test PRIVATE
  TCPCAL_DATASETS_DIR="${TCPCAL_DATASETS_DIR}"
  TCPCAL_SERVER="$<TARGET_FILE:tcpcal_server>")
add_dependencies(replicas_test tcpcal_server)
add_test(NAME replicas_test COMMAND replicas_test)
set_tests_properties(replicas_test PROPERTIES TIMEOUT 300)

# Another language as a client: Debian's /usr/bin/python3 with python3-grpcio
# and python3-protobuf, against a real tcpcal-server.
add_test(NAME python_client_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
          --stubs ${TCPCAL_PYTHON_STUBS}
          --server $<TARGET_FILE:tcpcal_server>
          --datasets ${TCPCAL_DATASETS_DIR})
set_tests_properties(python_client_test PROPERTIES TIMEOUT 120)

# Joint-angle logs through the engine edge and the binary.
tcpcal_add_test(joint_log_test DATASETS SOURCES joint_log_test.cc
  LIBS tcpcal::io tcpcal::engine tcpcal::testing)
add_dependencies(joint_log_test tcpcal)

# The contract checks (contract/, the project's copies of the yardsticks that
# come with the datasets) on the CLI: every dataset within its truth's bound,
# every malformed input answered as bad/EXPECTED.md says. The
# joint-angle datasets get their robot models from the .args files beside the
# logs; check_datasets.py does not look into subfolders, hence two runs.
add_test(NAME check_datasets
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/contract/check_datasets.py
          $<TARGET_FILE:tcpcal> -- ${TCPCAL_DATASETS_DIR})
add_test(NAME check_datasets_joints
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/contract/check_datasets.py
          $<TARGET_FILE:tcpcal> -- ${TCPCAL_DATASETS_DIR}/joints)
add_test(NAME check_bad_inputs
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/contract/check_bad_inputs.py
          $<TARGET_FILE:tcpcal> -- ${TCPCAL_DATASETS_DIR}/bad)
# The tool frame (stage 2): TCP and rotation against the truth files'
# Cramer-Rao bounds, the 5D spin named, malformed orientation rows refused
# by line.
add_test(NAME check_frame
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/contract/check_frame.py
          $<TARGET_FILE:tcpcal> -- ${TCPCAL_DATASETS_DIR}/frame)
set_tests_properties(check_datasets check_datasets_joints check_bad_inputs
  check_frame PROPERTIES TIMEOUT 300)

# The optional extra: the same checks from the data source beside the
# checkout (../shared, if there), on its own datasets. Skipped without it.
set(TCPCAL_EXTRA_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH
    "Optional folder with tools/ and datasets/ to check the CLI against too")
add_test(NAME shared_checks
  COMMAND /bin/sh ${CMAKE_CURRENT_SOURCE_DIR}/contract/shared_checks.sh
          $<TARGET_FILE:tcpcal> ${TCPCAL_EXTRA_DATA_DIR})
set_tests_properties(shared_checks PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)

# The controllers' tool-data formats: round trips, malformed files, the
# makers' published examples (datasets/frame truth files read as JSON).
tcpcal_add_test(controllers_test DATASETS SOURCES controllers_test.cc
  LIBS tcpcal::controllers tcpcal::solver protobuf::libprotobuf)
# tcpcal export, tools export and tools import: the binary against a real
# tcpcal-server, each export parsed back by the controllers library.
tcpcal_add_test(controllers_cli_test DATASETS SOURCES controllers_cli_test.cc
  LIBS tcpcal::controllers tcpcal::proto tcpcal::testing)
target_compile_definitions(controllers_cli_test PRIVATE
  TCPCAL_SERVER="$<TARGET_FILE:tcpcal_server>")
add_dependencies(controllers_cli_test tcpcal tcpcal_server)

# The server's metrics registry (its text checked by a strict parser of the
# Prometheus format, prometheus_text.cc) and the HTTP front end end to end:
# the JSON API against gRPC, /metrics after known calls, the page's files.
tcpcal_add_test(metrics_test SOURCES metrics_test.cc prometheus_text.cc
  LIBS tcpcal::service tcpcal::testing)
tcpcal_add_test(http_server_test SOURCES http_server_test.cc prometheus_text.cc
  LIBS tcpcal::service tcpcal::client tcpcal::testing PkgConfig::HTTPLIB)

# The web page in Debian's headless Chromium (chromium, chromium-driver,
# python3-selenium), against tcpcal-server --http filled through the CLI;
# skipped (exit 77) where they are not installed. It prints the first paint
# of a 1,000-tool fleet; it asserts nothing about time.
add_test(NAME web_browser_test
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/web_browser_test.py
          --server $<TARGET_FILE:tcpcal_server>
          --cli $<TARGET_FILE:tcpcal>
          --datasets ${TCPCAL_DATASETS_DIR})
set_tests_properties(web_browser_test PROPERTIES TIMEOUT 300
  SKIP_RETURN_CODE 77)
