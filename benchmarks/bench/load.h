// Pieces of `tcpcal-bench load` (load.cc) that do not need a server, exposed
// for bench_core_test: latency percentiles, /proc status parsing, and the
// synthetic 8-pose requests.
#ifndef TCPCAL_BENCHMARKS_BENCH_LOAD_H_
#define TCPCAL_BENCHMARKS_BENCH_LOAD_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "tcpcal/v1/service.pb.h"

namespace tcpcal::bench {

// The q-quantile (0 <= q <= 1) of sorted values by the nearest-rank rule
// (the smallest value with at least q of the values at or below it; q = 1
// is the maximum). NaN when empty.
double Percentile(const std::vector<double>& sorted, double q);

// The value in kB of a "Name:   123 kB" line of a /proc/PID/status text
// (e.g. name "VmHWM"); nullopt when missing or malformed.
std::optional<int64_t> StatusFieldKb(const std::string& status_text,
                                     const std::string& name);

// Reads /proc/PID/status and returns StatusFieldKb of it; nullopt when the
// process is not there or not readable.
std::optional<int64_t> ProcStatusKb(int pid, const std::string& name);

// Synthetic 8-pose request number index of a fleet (or a pool): seeded by
// (seed, index) alone, so any request can be made without the others.
// Robot "robotNNNNN" = index / tools, tool "toolK" = index % tools + 1;
// one pin, tilted poses, touch noise 0.1 mm, no outliers. The request does
// not save.
v1::CalibrateRequest FleetRequest(uint64_t seed, int64_t index, int tools);

// Fleet problem number index, cheaply (a few hundred ns instead of the
// generator's ~15 us, which on a 2-core machine would compete with the
// server): the template moved by a rigid motion of the world frame seeded
// by (seed, index) (rotation about world z, shift within +-200 mm per
// axis), labelled as FleetRequest labels it. Every pose and pin moves with
// the world; the TCP (flange frame) is the template's.
v1::CalibrateRequest MovedFleetRequest(const v1::CalibrateRequest& tmpl,
                                       uint64_t seed, int64_t index, int tools);

}  // namespace tcpcal::bench

#endif  // TCPCAL_BENCHMARKS_BENCH_LOAD_H_
