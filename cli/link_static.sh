#!/bin/sh
# Link launcher of tcpcal-solve (cli/CMakeLists.txt, RULE_LAUNCH_LINK; the
# option TCPCAL_STATIC_SOLVE). Runs the link command it is given with every
# system shared library on it (a full path under /usr/lib) that has a static
# archive beside it (libX.so -> libX.a: absl, protobuf, glog, gflags,
# SuiteSparse, LAPACK and BLAS on Debian 12) replaced by that archive; the
# shared libraries those archives themselves need are looked up in their
# .so files (readelf, NEEDED) and added, as archives too where there is one.
#
# Why: a local solve is a short process, and loading 57 shared objects (27
# of them absl's) was most of its start: tcpcal-solve --version took 25 ms
# of CPU against 14 ms linked this way, a 450-problem fleet 70 against 47
# (perf stat on a busy 2-core VM). CMake cannot link one target against the
# static variant of an imported shared library, hence a launcher; only
# tcpcal-solve uses it: tcpcal-remote links gRPC, whose shared libraries use
# the shared absl, and two copies of absl must not meet in one process.
set -eu

# The libraries the compiler driver adds itself, or that must stay shared.
keep_shared() {
  case "$1" in
    libc.so* | libm.so* | libstdc++.so* | libgcc_s.so* | ld-linux* | \
      libpthread.so* | libdl.so* | librt.so* | libutil.so*) return 0 ;;
  esac
  return 1
}

# The static archive beside a shared library's path, or nothing: none, or
# one built without -fPIC (absolute 32-bit relocations: libunwind's), which
# cannot go into a position-independent executable.
archive_of() {
  a="${1%%.so*}.a"
  if [ -f "$a" ] && ! readelf -r "$a" | grep -qE 'R_X86_64_32S? '; then
    echo "$a"
  fi
  return 0
}

archives=""
extra=""
seen=" "
# Adds the archive of shared library $1 (a path; $2 its archive) and,
# recursively, of what it needs, or those as shared libraries.
add_archive() {
  real=$(readlink -f "$1")
  case "$seen" in *" $real "*) return 0 ;; esac
  seen="$seen$real "
  archives="$archives $2"
  dir=$(dirname "$1")
  for needed in $(readelf -d "$real" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p'); do
    keep_shared "$needed" && continue
    path="$dir/$needed"
    archive=""
    [ -e "$path" ] && archive=$(archive_of "$path")
    if [ -n "$archive" ]; then
      add_archive "$path" "$archive"
    else
      case "$extra " in *" -l:$needed "*) ;; *) extra="$extra -l:$needed" ;; esac
    fi
  done
}

n=$#
while [ "$n" -gt 0 ]; do
  arg=$1
  shift
  n=$((n - 1))
  case "$arg" in
    /usr/lib/*.so | /usr/lib/*.so.*)
      archive=""
      keep_shared "$(basename "$arg")" || archive=$(archive_of "$arg")
      if [ -n "$archive" ]; then
        add_archive "$arg" "$archive"
        continue
      fi
      ;;
  esac
  set -- "$@" "$arg"
done
# The archives once more as a group (they need each other in any order),
# then the shared libraries they need.
# shellcheck disable=SC2086  # lists of words
exec "$@" -Wl,--start-group $archives -Wl,--end-group $extra
