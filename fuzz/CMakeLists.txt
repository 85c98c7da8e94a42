# libFuzzer targets (README, "Fuzzing"), one per entry point, each with its
# seed corpus in <name>_corpus/ beside it. Built only with -DTCPCAL_FUZZ=ON
# and clang (Debian's clang-14 with libfuzzer-14-dev), which also builds
# everything else with AddressSanitizer and UndefinedBehaviorSanitizer
# (top-level CMakeLists.txt) and coverage for the fuzzers; scripts/dev.sh
# fuzz runs each for a bounded time.
add_library(tcpcal_fuzz_checks STATIC fuzz_checks.cc)
target_include_directories(tcpcal_fuzz_checks PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(tcpcal_fuzz_checks
  PUBLIC tcpcal::proto Eigen3::Eigen absl::strings glog::glog)

function(tcpcal_add_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE tcpcal_fuzz_checks ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

# The approach-log reader, and the local solve of what it reads.
tcpcal_add_fuzzer(approach_log_fuzzer tcpcal::io tcpcal::engine)
# The request validator (FromProto) and the solver.
tcpcal_add_fuzzer(solve_fuzzer tcpcal::engine)
# The URDF and DH readers, the edge's chain and forward kinematics.
tcpcal_add_fuzzer(robot_model_fuzzer tcpcal::io tcpcal::engine)
# Raw request bytes into the service's handlers, in process.
tcpcal_add_fuzzer(service_fuzzer tcpcal::service)

# Writes solve_corpus/ and service_corpus/ from the datasets (scripts/dev.sh
# fuzz-seeds); the corpora are committed.
add_executable(make_fuzz_seeds make_fuzz_seeds.cc)
target_link_libraries(make_fuzz_seeds PRIVATE tcpcal::io tcpcal::proto)
