#!/usr/bin/env bash
# tcpcal's one entry point for a fresh Debian 12 machine:
#   scripts/dev.sh setup   install what is missing, configure, build
#   scripts/dev.sh serve [FLAGS]
#                          setup, then run tcpcal-server in the foreground
#                          (127.0.0.1:50051, tool library var/tcpcal.db;
#                          FLAGS go to the server, see tcpcal-server --help)
#   scripts/dev.sh demo    setup, then calibrate the bundled example locally
#   scripts/dev.sh test    setup, then run every test with ctest
#   --verbose (before the command or after it): the whole of cmake's and
#                          make's output instead of one line of progress
# Installing needs root (or sudo); nothing is downloaded but Debian packages.
set -euo pipefail

cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}
VERBOSE=0

PACKAGES=(
  cmake g++ make pkg-config
  libceres-dev libeigen3-dev libgoogle-glog-dev libgflags-dev
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc
  libabsl-dev libsqlite3-dev libgtest-dev libgmock-dev libbenchmark-dev
  liburdfdom-dev python3-numpy python3-grpcio python3-protobuf
  libpq-dev postgresql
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
build() {
  if [ "$VERBOSE" -eq 1 ]; then
    cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
    cmake --build "$BUILD_DIR" -j "$JOBS"
    return
  fi
  mkdir -p "$BUILD_DIR"
  local log="$BUILD_DIR/build.log" start=$SECONDS tty=0
  [ -t 2 ] && tty=1
  : >"$log"
  if ! cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release >>"$log" 2>&1; then
    echo "dev.sh: cmake failed; the end of $log:" >&2
    tail -n 40 "$log" >&2
    exit 1
  fi
  set +e
  cmake --build "$BUILD_DIR" -j "$JOBS" 2>&1 | tee -a "$log" |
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
  echo "dev.sh: built in $((SECONDS - start)) s (full output: $log)" >&2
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
  *)
    echo "usage: scripts/dev.sh [--verbose] setup|serve [FLAGS]|demo|test" >&2
    exit 2
    ;;
esac
