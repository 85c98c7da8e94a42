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
  tcpcal::client
  tcpcal::cli
  benchmark::benchmark_main
)
target_compile_definitions(tcpcal_benchmarks PRIVATE
  TCPCAL_SHARED_DIR="${TCPCAL_SHARED_DIR}"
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
  tcpcal::service tcpcal::rpc_client glog::glog benchmark::benchmark)
target_compile_definitions(tcpcal_rpc_benchmarks PRIVATE
  TCPCAL_SHARED_DIR="${TCPCAL_SHARED_DIR}")
add_test(NAME tcpcal_rpc_benchmarks_smoke
  COMMAND tcpcal_rpc_benchmarks
          --benchmark_filter=^BM_\(Echo|Calibrate\)Unary/.*threads:1$
          --benchmark_min_time=0.01)
set_tests_properties(tcpcal_rpc_benchmarks_smoke PROPERTIES
  LABELS "benchmark;smoke" TIMEOUT 120)

# The SQLite store: Get throughput and latency beside concurrent saves, with
# and without the separate reader connection. By hand only:
#   build/benchmarks/tcpcal_store_benchmark [DIR] [SECONDS]
add_executable(tcpcal_store_benchmark store_benchmark.cc)
target_link_libraries(tcpcal_store_benchmark PRIVATE tcpcal::store Threads::Threads)
