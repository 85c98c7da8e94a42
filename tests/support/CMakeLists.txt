# The seeded synthetic generator with ground truth, a runner of binaries for
# their tests, tcpcal-server as a child process, a throwaway PostgreSQL
# server, and temporary folders (tcpcal::testing). Built whatever TCPCAL_BUILD_TESTS says: the tests use it,
# and so does tcpcal-bench (benchmarks/), which must build with
# -DTCPCAL_BUILD_TESTS=OFF.
add_library(tcpcal_testing
  command.cc
  postgres_cluster.cc
  server_process.cc
  synthetic.cc
  synthetic_frame.cc
  temp_dir.cc
  test_certs.cc
)
add_library(tcpcal::testing ALIAS tcpcal_testing)
target_include_directories(tcpcal_testing PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_testing PUBLIC tcpcal::solver
  PRIVATE PkgConfig::LIBPQ)
