// The requests of `tcpcal-bench load` (load.h): seeded synthetic 8-pose
// problems, and fleet problems made from them on the fly.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "benchmarks/bench/load.h"
#include "tests/support/synthetic.h"

namespace tcpcal::bench {

namespace {

uint64_t SplitMix64(uint64_t z) {
  z += 0x9E3779B97F4A7C15ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

uint64_t RequestSeed(uint64_t seed, int64_t index) {
  return SplitMix64(seed * 0x9E3779B97F4A7C15ull +
                    static_cast<uint64_t>(index) + 0x632BE59BD9B4E019ull);
}

void Label(int64_t index, int tools, v1::Problem* problem) {
  char robot[32];
  std::snprintf(robot, sizeof(robot), "robot%05lld",
                static_cast<long long>(index / std::max(1, tools)));
  problem->set_robot(robot);
  problem->set_tool("tool" + std::to_string(index % std::max(1, tools) + 1));
}

}  // namespace

v1::CalibrateRequest FleetRequest(uint64_t seed, int64_t index, int tools) {
  // Independent streams per request.
  std::mt19937_64 rng(RequestSeed(seed, index));
  testing::SyntheticSpec spec;
  spec.poses_per_group = 8;
  spec.sigma_mm = 0.1;
  const testing::SyntheticProblem sp = testing::MakeSynthetic(spec, rng);
  v1::CalibrateRequest request;
  v1::Problem* problem = request.mutable_problem();
  Label(index, tools, problem);
  problem->set_method(v1::METHOD_MULTI_APPROACH);
  problem->set_source("tcpcal-bench load");
  for (const FlangePose& pose : sp.problem.poses) {
    v1::Pose* p = problem->add_poses();
    p->mutable_position()->set_x(pose.flange_in_world.x());
    p->mutable_position()->set_y(pose.flange_in_world.y());
    p->mutable_position()->set_z(pose.flange_in_world.z());
    Eigen::Quaterniond q(pose.world_from_flange_rotation);
    q.normalize();
    p->mutable_quaternion()->set_w(q.w());
    p->mutable_quaternion()->set_x(q.x());
    p->mutable_quaternion()->set_y(q.y());
    p->mutable_quaternion()->set_z(q.z());
    p->set_group(pose.group);
  }
  return request;
}

v1::CalibrateRequest MovedFleetRequest(const v1::CalibrateRequest& tmpl,
                                       uint64_t seed, int64_t index,
                                       int tools) {
  uint64_t z = RequestSeed(seed ^ 0xF1EE7ull, index);
  auto uniform = [&z] {  // [0, 1), 53 bits
    z = SplitMix64(z);
    return static_cast<double>(z >> 11) * 0x1.0p-53;
  };
  const double angle = (2 * uniform() - 1) * M_PI;
  const Eigen::Vector3d shift(400 * uniform() - 200, 400 * uniform() - 200,
                              400 * uniform() - 200);
  const Eigen::Quaterniond turn(
      Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()));
  v1::CalibrateRequest request = tmpl;
  v1::Problem* problem = request.mutable_problem();
  Label(index, tools, problem);
  for (v1::Pose& pose : *problem->mutable_poses()) {
    v1::Vector3* p = pose.mutable_position();
    const Eigen::Vector3d moved =
        turn * Eigen::Vector3d(p->x(), p->y(), p->z()) + shift;
    p->set_x(moved.x());
    p->set_y(moved.y());
    p->set_z(moved.z());
    v1::Quaternion* q = pose.mutable_quaternion();
    const Eigen::Quaterniond r =
        (turn * Eigen::Quaterniond(q->w(), q->x(), q->y(), q->z()))
            .normalized();
    q->set_w(r.w());
    q->set_x(r.x());
    q->set_y(r.y());
    q->set_z(r.z());
  }
  return request;
}

}  // namespace tcpcal::bench
