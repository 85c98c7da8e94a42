#!/usr/bin/env bash
# tcpcal's one entry point for a fresh Debian 12 machine:
#   scripts/dev.sh setup   install what is missing, configure, build
#   scripts/dev.sh serve [FLAGS]
#                          setup, then run tcpcal-server in the foreground
#                          (127.0.0.1:50051, tool library var/tcpcal.db;
#                          FLAGS go to the server, see tcpcal-server --help)
#   scripts/dev.sh demo    setup, then calibrate the bundled example locally
#   scripts/dev.sh test    setup, then every test with ctest: what CI runs
#                          (.ci/run). The sanitizer suite and the fuzzers are
#                          not in it yet: the whole suite has not yet passed
#                          under the sanitizers, nor been timed on a fresh
#                          machine (README, "Sanitizers")
#   scripts/dev.sh sanitize
#                          the sanitizer build (clang, ASan + UBSan, halting
#                          at the first report; the fuzzers too) in
#                          build-sanitize/, and every test with ctest in it
#   scripts/dev.sh fuzz [SECONDS]
#                          the sanitizer build, then each fuzzer of fuzz/ for
#                          SECONDS (default $FUZZ_SECONDS, 60) from its seed
#                          corpus; a crash fails, its input kept under
#                          build-sanitize/fuzz/artifacts/ (the log says where)
#   scripts/dev.sh fuzz-seeds
#                          rewrite fuzz/*_corpus/ from datasets/ (committed)
#   --verbose (before the command or after it): the whole of cmake's and
#                          make's output instead of one line of progress
# Installing needs root (or sudo); nothing is downloaded but Debian packages.
set -euo pipefail

cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
SANITIZE_DIR=${SANITIZE_DIR:-build-sanitize}
JOBS=${JOBS:-$(nproc)}
FUZZ_SECONDS=${FUZZ_SECONDS:-60}
FUZZERS=(approach_log solve robot_model service)
VERBOSE=0

PACKAGES=(
  cmake g++ make pkg-config
  libceres-dev libeigen3-dev libgoogle-glog-dev libgflags-dev
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc
  libabsl-dev libsqlite3-dev libgtest-dev libgmock-dev libbenchmark-dev
  liburdfdom-dev python3-numpy python3-grpcio python3-protobuf
  libpq-dev postgresql
  libcli11-dev
  nlohmann-json3-dev
  libcpp-httplib-dev zlib1g-dev
  chromium chromium-driver python3-selenium
  clang-14 libfuzzer-14-dev libclang-rt-14-dev
)

install_missing() {
  local missing=()
  for p in "${PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
      missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "dev.sh: installing ${missing[*]}" >&2
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    command -v sudo >/dev/null || {
      echo "dev.sh: run as root, or install: apt-get install ${missing[*]}" >&2
      exit 2
    }
    sudo=(sudo)
  fi
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
    apt-get install -y -q --no-install-recommends "${missing[@]}"
}

# Configures and builds. Unless --verbose, cmake's and make's output goes to
# $BUILD_DIR/build.log and the terminal gets one line of progress (rewritten
# in place on a terminal, a short summary otherwise); a failed build prints
# the log's last lines, where the compiler's error is.
# build [DIR CMAKE_ARGS...]: the normal build in $BUILD_DIR by default.
build() {
  local dir=${1:-$BUILD_DIR}
  [ $# -gt 0 ] && shift
  local config=(-DCMAKE_BUILD_TYPE=Release "$@")
  if [ "$VERBOSE" -eq 1 ]; then
    cmake -S . -B "$dir" "${config[@]}"
    cmake --build "$dir" -j "$JOBS"
    return
  fi
  mkdir -p "$dir"
  local log="$dir/build.log" start=$SECONDS tty=0
  [ -t 2 ] && tty=1
  : >"$log"
  if ! cmake -S . -B "$dir" "${config[@]}" >>"$log" 2>&1; then
    echo "dev.sh: cmake failed; the end of $log:" >&2
    tail -n 40 "$log" >&2
    exit 1
  fi
  set +e
  cmake --build "$dir" -j "$JOBS" 2>&1 | tee -a "$log" |
    awk -v tty="$tty" '
      match($0, /^\[ *[0-9]+%\]/) {
        pct = substr($0, RSTART + 1, RLENGTH - 2) + 0
        if (tty) {
          line = substr($0, 1, 100)
          printf "\r\033[Kdev.sh: building %s", line > "/dev/stderr"
        } else if (pct >= next_mark) {
          printf "%s%d%%", (next_mark == 0 ? "dev.sh: building " : " "), pct > "/dev/stderr"
          while (next_mark <= pct) next_mark += 25
        }
      }
      END { if (tty) printf "\r\033[K" > "/dev/stderr"; else if (next_mark) printf "\n" > "/dev/stderr" }'
  local status=${PIPESTATUS[0]}
  set -e
  if [ "$status" -ne 0 ]; then
    echo "dev.sh: the build failed; the end of $log:" >&2
    tail -n 40 "$log" >&2
    exit 1
  fi
  echo "dev.sh: built $dir in $((SECONDS - start)) s (full output: $log)" >&2
}

# The sanitizer build: clang, ASan + UBSan on every library, tool and test,
# halting at the first report, -O1 with line tables for readable stacks, and
# the fuzzers. Not the benchmarks (their smoke tests run in the normal
# build): they are measurements, and building them twice costs CI minutes.
build_sanitize() {
  CC=clang-14 CXX=clang++-14 build "$SANITIZE_DIR" -DTCPCAL_FUZZ=ON \
    -DTCPCAL_BUILD_BENCHMARKS=OFF \
    "-DCMAKE_CXX_FLAGS_RELEASE=-O1 -gline-tables-only -DNDEBUG"
}

# What a sanitizer report does: stop the process with a stack trace, so
# that its test fails. Leak checks on (LeakSanitizer, part of ASan).
export_sanitizer_options() {
  export ASAN_OPTIONS=${ASAN_OPTIONS:-halt_on_error=1:abort_on_error=1:detect_leaks=1:detect_stack_use_after_return=0}
  export UBSAN_OPTIONS=${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}
}

# Every test of the sanitizer build.
test_sanitize() {
  export_sanitizer_options
  local start=$SECONDS
  ctest --test-dir "$SANITIZE_DIR" --output-on-failure -j "$JOBS"
  echo "dev.sh: sanitizer tests passed in $((SECONDS - start)) s" >&2
}

# One fuzzer for $2 seconds from its seed corpus (fuzz/NAME_corpus, read
# only) and what it found before (build-sanitize/fuzz/corpus/NAME). A crash
# or a timeout fails, its input saved under build-sanitize/fuzz/artifacts/.
run_fuzzer() {
  local name=$1 seconds=$2 dir=$SANITIZE_DIR/fuzz
  local work=$dir/corpus/$name log=$dir/$name.log
  mkdir -p "$work" "$dir/artifacts"
  if "$dir/${name}_fuzzer" -max_total_time="$seconds" -timeout=30 \
    -rss_limit_mb=4096 -print_final_stats=1 \
    -artifact_prefix="$dir/artifacts/$name-" "$work" "fuzz/${name}_corpus" \
    >"$log" 2>&1; then
    local runs rate
    runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
    rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log")
    echo "dev.sh: ${name}_fuzzer: ${runs:-?} runs in ${seconds} s" \
      "(${rate:-?}/s), no crash (log: $log)" >&2
    return 0
  fi
  echo "dev.sh: ${name}_fuzzer FAILED; the end of $log:" >&2
  tail -n 40 "$log" >&2
  echo "dev.sh: the input is kept in:" \
    "$(ls -t "$dir/artifacts/$name-"* 2>/dev/null | head -n 1)" >&2
  echo "dev.sh: reproduce: $dir/${name}_fuzzer INPUT" >&2
  return 1
}

# Every fuzzer, $JOBS at a time.
run_fuzzers() {
  local seconds=$1 failed=0 running=0 name
  export_sanitizer_options
  # gRPC's allocations of the in-process server still running at exit
  # (fuzz/lsan_suppressions.txt says why); nothing of ours.
  export LSAN_OPTIONS=${LSAN_OPTIONS:-suppressions=$PWD/fuzz/lsan_suppressions.txt}
  for name in "${FUZZERS[@]}"; do
    run_fuzzer "$name" "$seconds" &
    running=$((running + 1))
    if [ "$running" -ge "$JOBS" ]; then
      wait -n || failed=1
      running=$((running - 1))
    fi
  done
  while [ "$running" -gt 0 ]; do
    wait -n || failed=1
    running=$((running - 1))
  done
  return "$failed"
}

# The text fuzzers' seeds are dataset files (long logs cut to 60 lines); the
# proto fuzzers' are written by make_fuzz_seeds. Files of other names (the
# regression_* inputs of crashes found, the hostile_* ones) stay.
write_fuzz_seeds() {
  local out=fuzz/approach_log_corpus f name
  mkdir -p "$out" fuzz/robot_model_corpus
  for f in datasets/*.csv datasets/*/*.csv datasets/frame/bad/*.csv; do
    name=${f#datasets/}
    head -n 60 "$f" >"$out/${name//\//_}"
  done
  cp datasets/joints/robots/* tests/data/*.urdf fuzz/robot_model_corpus/
  "$SANITIZE_DIR/fuzz/make_fuzz_seeds" datasets fuzz
}

# --verbose may come before or after the command; the rest goes through.
args=()
for a in "$@"; do
  if [ "$a" = "--verbose" ] && [ ${#args[@]} -le 1 ]; then VERBOSE=1; else args+=("$a"); fi
done
set -- "${args[@]+"${args[@]}"}"

case "${1:-}" in
  serve)
    shift
    install_missing
    build
    exec "$BUILD_DIR/server/tcpcal-server" "$@"
    ;;
  setup)
    install_missing
    build
    ;;
  demo)
    install_missing
    build
    "$BUILD_DIR/cli/tcpcal" solve datasets/four_point.csv
    ;;
  test)
    install_missing
    build
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"
    ;;
  sanitize)
    install_missing
    build_sanitize
    test_sanitize
    ;;
  fuzz)
    install_missing
    build_sanitize
    run_fuzzers "${2:-$FUZZ_SECONDS}"
    ;;
  fuzz-seeds)
    install_missing
    build_sanitize
    write_fuzz_seeds
    ;;
  *)
    echo "usage: scripts/dev.sh [--verbose] setup|serve [FLAGS]|demo|test|sanitize|fuzz [SECONDS]|fuzz-seeds" >&2
    exit 2
    ;;
esac
