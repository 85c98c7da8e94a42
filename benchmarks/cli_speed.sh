#!/usr/bin/env bash
# The CLI's speed as whole processes, against the issue's targets (README,
# "Performance"), measured with hyperfine:
#   tcpcal help                                   <= 10 ms
#   tcpcal solve --format json long_stream.csv    <= 1.5 x naive_closed_form
#   tcpcal solve --format json on a 450-problem
#     fleet (tcpcal-bench generate, here, in a
#     temporary folder)                           <= 3 x naive_closed_form
# naive_closed_form (benchmarks/naive_closed_form.cc) reads the same CSV
# with the plain C++ library and solves the stacked least-squares system
# with Eigen. Run it on a quiet machine; it prints each mean and the ratios.
#   benchmarks/cli_speed.sh [BUILD_DIR] [RUNS]
# BUILD_DIR defaults to build, RUNS (per command) to 40. Needs hyperfine
# and a build of tcpcal, tcpcal-bench and naive_closed_form:
#   cmake --build build --target tcpcal tcpcal_bench naive_closed_form
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
build=$(realpath "${1:-$here/../build}")
runs=${2:-40}
data="$here/../datasets"
tcpcal="$build/cli/tcpcal"
naive="$build/benchmarks/naive_closed_form"
bench="$build/benchmarks/tcpcal-bench"
for binary in "$tcpcal" "$naive" "$bench"; do
  if [ ! -x "$binary" ]; then
    echo "cli_speed.sh: $binary is missing; build it first:" >&2
    echo "  cmake --build $build --target tcpcal tcpcal_bench naive_closed_form" >&2
    exit 2
  fi
done
command -v hyperfine >/dev/null || {
  echo "cli_speed.sh: needs hyperfine (apt-get install hyperfine)" >&2
  exit 2
}

work=$(mktemp -d "${TMPDIR:-/tmp}/tcpcal-cli-speed-XXXXXX")
trap 'rm -rf "$work"' EXIT
"$bench" generate --out "$work" --name fleet450 --problems 450 --seed 1 \
  >"$work/generate.log" 2>&1 || { cat "$work/generate.log" >&2; exit 2; }
fleet="$work/fleet450.csv"
long="$data/long_stream.csv"

# One hyperfine run per group, its JSON in $work.
measure() {
  local name=$1
  shift
  hyperfine -N --warmup 5 --runs "$runs" --export-json "$work/$name.json" \
    "$@" >/dev/null
}
measure help "$tcpcal help"
measure four_point "$tcpcal solve $data/four_point.csv"
measure long "$naive $long" "$tcpcal solve --format json $long"
measure fleet "$naive $fleet" "$tcpcal solve --format json $fleet"

/usr/bin/python3 - "$work" <<'EOF'
import json, sys, os
work = sys.argv[1]
def runs(name):
    """Each command's mean and standard deviation of the wall time, and its
    mean CPU time (user + system), ms."""
    with open(os.path.join(work, name + ".json")) as f:
        return [(r["mean"] * 1000, r["stddev"] * 1000,
                 (r["user"] + r["system"]) * 1000) for r in json.load(f)["results"]]
def verdict(ok):
    return "holds" if ok else "MISSED"
def cell(r):
    return f"{r[0]:.2f} ± {r[1]:.2f} (CPU {r[2]:.2f})"
(help,) = runs("help")
(four,) = runs("four_point")
long_naive, long_cli = runs("long")
fleet_naive, fleet_cli = runs("fleet")
print("Wall time, mean ± standard deviation over the runs, and CPU time (user + "
      "system), ms; ratios of the wall times (of the CPU times):")
print()
print("| case | naive_closed_form | tcpcal | ratio | target | verdict |")
print("| --- | --- | --- | --- | --- | --- |")
print(f"| `tcpcal help` | | {cell(help)} | | <= 10 ms | {verdict(help[0] <= 10)} |")
print(f"| `tcpcal solve four_point.csv` (4 poses) | | {cell(four)} | | | |")
for name, naive, cli, target in [
        ("`long_stream.csv`, 20,000 poses, `--format json`", long_naive, long_cli, 1.5),
        ("450-problem fleet (`tcpcal-bench generate --problems 450`), `--format json`",
         fleet_naive, fleet_cli, 3)]:
    r = cli[0] / naive[0]
    print(f"| {name} | {cell(naive)} | {cell(cli)} | {r:.2f} ({cli[2] / naive[2]:.2f}) "
          f"| <= {target} | {verdict(r <= target)} |")
print()
print(f"load average: {' '.join(open('/proc/loadavg').read().split()[:3])}")
EOF
