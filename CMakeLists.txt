cmake_minimum_required(VERSION 3.18)
project(tcpcal VERSION 0.1.0 LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
add_compile_options(-Wall -Wextra)

# The project's own datasets (approach logs with ground truth, malformed logs,
# real recordings, joint logs with robot models, tool-frame logs; see
# datasets/README.md). Tests and benchmarks read them from here.
set(TCPCAL_DATASETS_DIR "${PROJECT_SOURCE_DIR}/datasets")

# Debian 12 packages only; see README.md for the apt-get line.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(gflags REQUIRED)
find_package(glog REQUIRED)
find_package(Protobuf REQUIRED)
find_package(absl REQUIRED)
find_package(gRPC REQUIRED)
find_package(SQLite3 REQUIRED)
# libpq (libpq-dev), for the PostgreSQL tool library and its tests.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)
# The HTTP front end of tcpcal-server (libcpp-httplib-dev: Debian builds it
# as a library, with OpenSSL; its .pc carries the matching defines).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# zlib (zlib1g-dev): the HTTP answers are gzipped by the server itself.
find_package(ZLIB REQUIRED)
# URDF robot models (liburdfdom-dev; its config also finds console_bridge
# and urdfdom_headers).
find_package(urdfdom REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

option(TCPCAL_BUILD_TESTS "Build the tests (ctest)" ON)
option(TCPCAL_BUILD_BENCHMARKS "Build the benchmarks" ON)
# The sanitizer build (scripts/dev.sh sanitize, in its own folder): every
# target with AddressSanitizer and UndefinedBehaviorSanitizer, halting at the
# first report. TCPCAL_FUZZ adds the libFuzzer targets of fuzz/ (clang only)
# and coverage instrumentation for them; it implies TCPCAL_SANITIZE.
option(TCPCAL_SANITIZE "Build with ASan and UBSan" OFF)
option(TCPCAL_FUZZ "Build the libFuzzer targets (clang; implies TCPCAL_SANITIZE)"
       OFF)
if(TCPCAL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TCPCAL_FUZZ needs clang (libFuzzer): configure with "
                        "-DCMAKE_CXX_COMPILER=clang++")
  endif()
  set(TCPCAL_SANITIZE ON)
  # Coverage for libFuzzer in every object; the fuzzers link -fsanitize=fuzzer.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(TCPCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

enable_testing()

# In dependency order (README, "Layout").
add_subdirectory(proto)
add_subdirectory(solver)
add_subdirectory(engine)
add_subdirectory(io)
# The controllers' tool-data formats (export, import); Eigen and solver/.
add_subdirectory(controllers)
add_subdirectory(store)
add_subdirectory(client)
# The web page's files, embedded for the server's HTTP front end.
add_subdirectory(web)
add_subdirectory(server)
add_subdirectory(cli)
# The synthetic generator (tcpcal::testing): tests and tcpcal-bench use it.
add_subdirectory(tests/support)
if(TCPCAL_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(TCPCAL_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(TCPCAL_FUZZ)
  add_subdirectory(fuzz)
endif()
