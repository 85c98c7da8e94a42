# Benchmarks (Google Benchmark). Timings are never ctest tests: run the binary
# by hand, e.g.
#   build/benchmarks/tcpcal_benchmarks
#   build/benchmarks/tcpcal_benchmarks --benchmark_filter='BM_(ClosedForm|RobustWithCovariance)/poses:8/'
# The one ctest below only proves the binary runs; it asserts nothing about
# time.
add_executable(tcpcal_benchmarks
  solver_benchmark.cc
  kinematics_benchmark.cc
)
target_link_libraries(tcpcal_benchmarks PRIVATE
  tcpcal::solver
  tcpcal::engine
  tcpcal::io
  tcpcal::cli
  benchmark::benchmark_main
)
target_compile_definitions(tcpcal_benchmarks PRIVATE
  TCPCAL_DATASETS_DIR="${TCPCAL_DATASETS_DIR}"
)

add_test(NAME tcpcal_benchmarks_smoke
  COMMAND tcpcal_benchmarks --benchmark_filter=^BM_ClosedForm/poses:8/
          --benchmark_min_time=0.01)
set_tests_properties(tcpcal_benchmarks_smoke PROPERTIES
  LABELS "benchmark;smoke" TIMEOUT 60)

# gRPC on loopback: each call beside an echo of the same payload.
#   build/benchmarks/tcpcal_rpc_benchmarks
add_executable(tcpcal_rpc_benchmarks rpc_benchmark.cc)
target_link_libraries(tcpcal_rpc_benchmarks PRIVATE
  tcpcal::service tcpcal::client tcpcal::testing glog::glog
  benchmark::benchmark)
target_compile_definitions(tcpcal_rpc_benchmarks PRIVATE
  TCPCAL_DATASETS_DIR="${TCPCAL_DATASETS_DIR}")
add_test(NAME tcpcal_rpc_benchmarks_smoke
  COMMAND tcpcal_rpc_benchmarks
          --benchmark_filter=^BM_\(Echo|Calibrate\)Unary/.*threads:1$
          --benchmark_min_time=0.01)
set_tests_properties(tcpcal_rpc_benchmarks_smoke PROPERTIES
  LABELS "benchmark;smoke" TIMEOUT 120)

# The HTTP front end (--http): /metrics and the JSON API of a 1,000-tool
# library over loopback, beside the registry's render, the JSON printer and
# gRPC's ListTools. By hand (README, "The web page, the JSON API and
# metrics"):
#   build/benchmarks/tcpcal_http_benchmarks
add_executable(tcpcal_http_benchmarks http_benchmark.cc)
target_link_libraries(tcpcal_http_benchmarks PRIVATE
  tcpcal::service tcpcal::client tcpcal::testing glog::glog
  benchmark::benchmark PkgConfig::HTTPLIB)
target_compile_definitions(tcpcal_http_benchmarks PRIVATE
  TCPCAL_DATASETS_DIR="${TCPCAL_DATASETS_DIR}")

# The SQLite store: Get throughput and latency beside concurrent saves, with
# and without the separate reader connection. By hand only:
#   build/benchmarks/tcpcal_store_benchmark [DIR] [SECONDS]
add_executable(tcpcal_store_benchmark store_benchmark.cc)
target_link_libraries(tcpcal_store_benchmark PRIVATE tcpcal::store Threads::Threads)

# Saves and solves through tcpcal-server replicas on one PostgreSQL database
# (started by the binary, fsync on), beside one server on SQLite. By hand
# (README, "Several servers"):
#   build/benchmarks/tcpcal-replicas-bench --out bench-out/replicas.json
# The smoke test runs two short cases: it proves the binary runs, nothing
# about time.
add_executable(tcpcal_replicas_bench replicas_benchmark.cc)
set_target_properties(tcpcal_replicas_bench PROPERTIES
  OUTPUT_NAME tcpcal-replicas-bench)
target_link_libraries(tcpcal_replicas_bench PRIVATE
  tcpcal::client tcpcal::testing gflags)
target_compile_definitions(tcpcal_replicas_bench PRIVATE
  TCPCAL_DATASETS_DIR="${TCPCAL_DATASETS_DIR}")
add_dependencies(tcpcal_replicas_bench tcpcal_server)
add_test(NAME tcpcal_replicas_bench_smoke
  COMMAND tcpcal_replicas_bench --cases=save_pg_3,save_sqlite_1,solve_pg_3
          --seconds=0.2 --warmup_seconds=0.1 --clients=2)
set_tests_properties(tcpcal_replicas_bench_smoke PROPERTIES
  LABELS "benchmark;smoke" TIMEOUT 180)

# tcpcal-bench: accuracy on stored datasets, Monte Carlo sweeps, generated
# datasets, speed, and load on tcpcal-server (gRPC), each written as JSON, Markdown and SVG (README.md,
# "Benchmarks"). Built with or without the tests.
# Each subcommand is X.cc (its flags and run), X_measure.cc and X_report.cc
# (bench/report.h); report, table and svg_plot are the pieces they share.
# The reports' JSON is nlohmann-json (Debian nlohmann-json3-dev).
find_package(nlohmann_json 3 REQUIRED)
add_library(tcpcal_bench_core STATIC
  bench/accuracy.cc
  bench/accuracy_measure.cc
  bench/accuracy_report.cc
  bench/estimators.cc
  bench/generate.cc
  bench/generate_measure.cc
  bench/generate_report.cc
  bench/load.cc
  bench/load_measure.cc
  bench/load_report.cc
  bench/load_requests.cc
  bench/load_server.cc
  bench/report.cc
  bench/speed.cc
  bench/speed_measure.cc
  bench/speed_report.cc
  bench/subcommands.cc
  bench/svg_plot.cc
  bench/sweep.cc
  bench/sweep_measure.cc
  bench/sweep_report.cc
  bench/table.cc
)
target_include_directories(tcpcal_bench_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_bench_core PUBLIC
  tcpcal::solver
  tcpcal::engine
  tcpcal::io
  tcpcal::flags
  tcpcal::client
  tcpcal::testing
  nlohmann_json::nlohmann_json
  glog::glog
  absl::strings
)
add_executable(tcpcal_bench bench/bench_main.cc)
set_target_properties(tcpcal_bench PROPERTIES OUTPUT_NAME tcpcal-bench)
target_link_libraries(tcpcal_bench PRIVATE tcpcal_bench_core)
# `tcpcal-bench load` starts ../server/tcpcal-server (beside it) unless given
# --server; build the two together so the smoke test finds it.
add_dependencies(tcpcal_bench tcpcal_server)

if(TCPCAL_BUILD_TESTS)
  include(GoogleTest)
  add_executable(bench_core_test bench/bench_core_test.cc)
  target_link_libraries(bench_core_test PRIVATE tcpcal_bench_core
                        GTest::gtest_main)
  gtest_discover_tests(bench_core_test DISCOVERY_TIMEOUT 60)
endif()

# Smoke test: every subcommand on small inputs (seconds), the JSON parsed
# strictly (no NaN / Infinity), key figures present and finite, every SVG
# parsed as XML. No timing assertions.
add_test(NAME tcpcal_bench_smoke
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/bench_smoke.py
          $<TARGET_FILE:tcpcal_bench> ${CMAKE_CURRENT_BINARY_DIR}/bench_smoke
          ${TCPCAL_DATASETS_DIR})
set_tests_properties(tcpcal_bench_smoke PROPERTIES
  LABELS "benchmark;smoke" TIMEOUT 120)

# The CLI's speed (README, "Performance"): its JSON printer beside
# protobuf's, and the naive closed-form program that
# benchmarks/cli_speed.sh runs the CLI against as whole processes.
#   build/benchmarks/tcpcal_cli_json_benchmarks
#   benchmarks/cli_speed.sh build
add_executable(tcpcal_cli_json_benchmarks cli_json_benchmark.cc)
target_link_libraries(tcpcal_cli_json_benchmarks PRIVATE
  tcpcal::cli tcpcal::io tcpcal::engine benchmark::benchmark)
target_compile_definitions(tcpcal_cli_json_benchmarks PRIVATE
  TCPCAL_DATASETS_DIR="${TCPCAL_DATASETS_DIR}")
add_test(NAME tcpcal_cli_json_benchmarks_smoke
  COMMAND tcpcal_cli_json_benchmarks --benchmark_filter=Fleet
          --benchmark_min_time=0.01)
set_tests_properties(tcpcal_cli_json_benchmarks_smoke PROPERTIES
  LABELS "benchmark;smoke" TIMEOUT 120)
add_executable(naive_closed_form naive_closed_form.cc)
target_link_libraries(naive_closed_form PRIVATE Eigen3::Eigen)
