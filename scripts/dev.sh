#!/usr/bin/env bash
# tcpcal's one entry point for a fresh Debian 12 machine:
#   scripts/dev.sh setup   install what is missing, configure, build
#   scripts/dev.sh serve [FLAGS]
#                          setup, then run tcpcal-server in the foreground
#                          (127.0.0.1:50051, tool library var/tcpcal.db;
#                          FLAGS go to the server, see tcpcal-server --help)
#   scripts/dev.sh demo    setup, then calibrate the bundled example locally
#   scripts/dev.sh test    setup, then run every test with ctest
# Installing needs root (or sudo); nothing is downloaded but Debian packages.
set -euo pipefail

cd "$(dirname "$0")/.."
BUILD_DIR=${BUILD_DIR:-build}
JOBS=${JOBS:-$(nproc)}

PACKAGES=(
  cmake g++ make pkg-config
  libceres-dev libeigen3-dev libgoogle-glog-dev libgflags-dev
  libprotobuf-dev protobuf-compiler libgrpc++-dev protobuf-compiler-grpc
  libabsl-dev libsqlite3-dev libgtest-dev libgmock-dev libbenchmark-dev
  liburdfdom-dev python3-numpy python3-grpcio python3-protobuf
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

build() {
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release
  cmake --build "$BUILD_DIR" -j "$JOBS"
}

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
    "$BUILD_DIR/client/tcpcal" solve tests/data/four_point.csv
    ;;
  test)
    install_missing
    build
    ctest --test-dir "$BUILD_DIR" --output-on-failure -j "$JOBS"
    ;;
  *)
    echo "usage: scripts/dev.sh setup|serve [FLAGS]|demo|test" >&2
    exit 2
    ;;
esac
