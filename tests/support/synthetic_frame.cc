#include "tests/support/synthetic_frame.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "tests/support/random.h"

namespace tcpcal {
namespace testing {
namespace {

Eigen::Vector3d Axis(int axis, int sign) {
  Eigen::Vector3d k = Eigen::Vector3d::Zero();
  k[axis] = sign;
  return k;
}

// A pose of a role, with its true point (before noise).
void AddPose(PoseRole role, int axis, int sign, int normal,
             const Eigen::Matrix3d& rotation, const Eigen::Vector3d& point,
             FrameSynthetic* s) {
  FlangePose pose;
  pose.role = role;
  pose.tool_axis = axis;
  pose.axis_sign = sign;
  pose.plane_normal_axis = normal;
  pose.world_from_flange_rotation = rotation;
  s->problem.poses.push_back(pose);
  s->point_in_flange.push_back(point);
}

Eigen::Matrix3d ApproachFor(const Eigen::Vector3d& point,
                            std::mt19937_64& rng) {
  return ApproachRotation(point, Uniform(20.0, 50.0, rng) * kDegToRad,
                          Uniform(0.0, 2.0 * kPi, rng),
                          Uniform(-kPi, kPi, rng));
}

// The model's residual of pose i with unknowns x = [t, q, d, offsets...]
// (d about the tool's axes), whitened; offsets consumed in pose order.
Eigen::VectorXd Residuals(const FrameSynthetic& s, const FrameSpec& spec,
                          const std::vector<bool>& use,
                          const Eigen::VectorXd& x) {
  const Eigen::Vector3d t = x.segment<3>(0);
  const Eigen::Vector3d q = x.segment<3>(3);
  const Eigen::Vector3d d = x.segment<3>(6);
  const Eigen::Matrix3d r =
      s.tool_rotation *
      (d.norm() > 0
           ? Eigen::AngleAxisd(d.norm(), d.normalized()).toRotationMatrix()
           : Eigen::Matrix3d::Identity());
  const std::vector<FlangePose>& poses = s.problem.poses;
  Eigen::VectorXd out = Eigen::VectorXd::Zero(3 * poses.size());
  int next = 9;
  int origin = -1;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (poses[i].role == PoseRole::kOrigin) origin = static_cast<int>(i);
  }
  for (size_t i = 0; i < poses.size(); ++i) {
    const FlangePose& p = poses[i];
    const Eigen::Vector3d k = Axis(p.tool_axis, p.axis_sign);
    Eigen::Vector3d e;
    switch (p.role) {
      case PoseRole::kAxis:
        e = p.world_from_flange_rotation * (t + x[next++] * r * k) +
            p.flange_in_world - q;
        break;
      case PoseRole::kPlane: {
        const int other = 3 - p.tool_axis - p.plane_normal_axis;
        const double u = x[next++], v = x[next++];
        e = p.world_from_flange_rotation *
                (t + r * (u * k + v * Axis(other, 1))) +
            p.flange_in_world - q;
        break;
      }
      case PoseRole::kJog: {
        const FlangePose& o = poses[origin];
        e = (p.flange_in_world - o.flange_in_world -
             x[next++] * o.world_from_flange_rotation * r * k) /
            spec.jog_sigma_mm * spec.sigma_mm;
        break;
      }
      default:
        e = p.world_from_flange_rotation * t + p.flange_in_world - q;
    }
    if (use[i]) out.segment<3>(3 * i) = e / spec.sigma_mm;
  }
  return out;
}

}  // namespace

FrameSynthetic MakeFrameSynthetic(const FrameSpec& spec, std::mt19937_64& rng) {
  FrameSynthetic s;
  const double length = Uniform(120.0, 250.0, rng);
  const double off = Uniform(0.0, 20.0, rng) * kDegToRad;
  const double az = Uniform(0.0, 2.0 * kPi, rng);
  s.tcp_in_flange =
      length * Eigen::Vector3d(std::sin(off) * std::cos(az),
                               std::sin(off) * std::sin(az), std::cos(off));
  s.tool_rotation =
      (Eigen::AngleAxisd(Uniform(-kPi, kPi, rng), Eigen::Vector3d::UnitZ()) *
       Eigen::AngleAxisd(Uniform(10.0, 40.0, rng) * kDegToRad,
                         Eigen::Vector3d::UnitX()) *
       Eigen::AngleAxisd(Uniform(-kPi, kPi, rng), Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  s.pin_in_world =
      Eigen::Vector3d(700.0, 0.0, 150.0) +
      50.0 * Eigen::Vector3d(Uniform(-1, 1, rng), Uniform(-1, 1, rng),
                             Uniform(-1, 1, rng));
  const Eigen::Vector3d& t = s.tcp_in_flange;
  const Eigen::Matrix3d& r = s.tool_rotation;
  const bool fanuc = spec.procedure == FrameProcedure::kFanucSixPointXz ||
                     spec.procedure == FrameProcedure::kFanucSixPointXy;
  for (int k = 0; k < spec.approach_poses; ++k) {
    const bool origin = fanuc && k + 1 == spec.approach_poses;
    AddPose(origin ? PoseRole::kOrigin : PoseRole::kTool, 2, 1, -1,
            ApproachFor(t, rng), t, &s);
  }
  auto axis_points = [&](int axis, int sign, int repeats) {
    for (int n = 0; n < repeats; ++n) {
      const Eigen::Vector3d m = t + spec.lever_mm * r * Axis(axis, sign);
      AddPose(PoseRole::kAxis, axis, sign, -1, ApproachFor(m, rng), m, &s);
    }
  };
  const int repeats = spec.orientation_repeats;
  switch (spec.procedure) {
    case FrameProcedure::kKukaAbc2Point:
      axis_points(0, -1, repeats);
      for (int n = 0; n < repeats; ++n) {  // xy+y: u along +y, v along x
        const Eigen::Vector3d m =
            t + r * (spec.lever_mm * Axis(1, 1) +
                     Uniform(-20.0, 20.0, rng) * Axis(0, 1));
        AddPose(PoseRole::kPlane, 1, 1, 2, ApproachFor(m, rng), m, &s);
      }
      break;
    case FrameProcedure::kAbbElongator:
      axis_points(2, 1, repeats);
      axis_points(0, 1, repeats);
      break;
    case FrameProcedure::kFiveD:
      axis_points(2, 1, std::max(repeats, 2));
      break;
    case FrameProcedure::kFanucSixPointXz:
    case FrameProcedure::kFanucSixPointXy: {
      const int second =
          spec.procedure == FrameProcedure::kFanucSixPointXz ? 2 : 1;
      const Eigen::Matrix3d& ro =
          s.problem.poses[spec.approach_poses - 1].world_from_flange_rotation;
      for (int axis : {0, second}) {
        AddPose(PoseRole::kJog, axis, 1, -1, ro,
                spec.jog_mm * r * Axis(axis, 1), &s);
      }
      break;
    }
  }
  // The mis-touches, among the touching rows other than the origin.
  std::vector<int> candidates;
  for (size_t i = 0; i < s.problem.poses.size(); ++i) {
    const PoseRole role = s.problem.poses[i].role;
    if (role != PoseRole::kOrigin && role != PoseRole::kJog) {
      candidates.push_back(static_cast<int>(i));
    }
  }
  const int count =
      static_cast<int>(std::lround(spec.outlier_fraction * candidates.size()));
  for (int k = 0; k < count; ++k) {
    std::swap(candidates[k],
              candidates[k + UniformIndex(candidates.size() - k, rng)]);
    s.outliers.push_back(candidates[k]);
  }
  std::sort(s.outliers.begin(), s.outliers.end());
  s.is_inlier.assign(s.problem.poses.size(), true);
  for (int i : s.outliers) s.is_inlier[i] = false;
  RedrawFrameErrors(spec, rng, &s);
  FrameCramerRao(spec, &s);
  return s;
}

void RedrawFrameErrors(const FrameSpec& spec, std::mt19937_64& rng,
                       FrameSynthetic* s) {
  std::vector<FlangePose>& poses = s->problem.poses;
  int origin = -1;
  for (size_t i = 0; i < poses.size(); ++i) {
    FlangePose& p = poses[i];
    if (p.role == PoseRole::kJog) {
      const FlangePose& o = poses[origin];
      p.flange_in_world = o.flange_in_world +
                          o.world_from_flange_rotation * s->point_in_flange[i] +
                          spec.jog_sigma_mm * Gaussian3(rng);
      continue;
    }
    if (p.role == PoseRole::kOrigin) origin = static_cast<int>(i);
    const Eigen::Vector3d e =
        s->is_inlier[i] ? Eigen::Vector3d(spec.sigma_mm * Gaussian3(rng))
                        : Eigen::Vector3d(Uniform(spec.outlier_min_mm,
                                                  spec.outlier_max_mm, rng) *
                                          RandomUnitVector(rng));
    p.flange_in_world = s->pin_in_world + e -
                        p.world_from_flange_rotation * s->point_in_flange[i];
  }
}

void FrameCramerRao(const FrameSpec& spec, FrameSynthetic* s) {
  // Unknowns: t, q, d, then each orientation row's offsets in pose order.
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(9);
  std::vector<double> offsets;
  const Eigen::Matrix3d& r = s->tool_rotation;
  for (size_t i = 0; i < s->problem.poses.size(); ++i) {
    const FlangePose& p = s->problem.poses[i];
    const Eigen::Vector3d m =
        r.transpose() * (s->point_in_flange[i] - s->tcp_in_flange);
    switch (p.role) {
      case PoseRole::kAxis:
        offsets.push_back(m.norm());
        break;
      case PoseRole::kPlane:
        offsets.push_back(m[p.tool_axis] * p.axis_sign);
        offsets.push_back(m[3 - p.tool_axis - p.plane_normal_axis]);
        break;
      case PoseRole::kJog:
        offsets.push_back(s->point_in_flange[i].norm());
        break;
      default:
        break;
    }
  }
  x0.conservativeResize(9 + offsets.size());
  x0.segment<3>(0) = s->tcp_in_flange;
  x0.segment<3>(3) = s->pin_in_world;
  x0.segment<3>(6).setZero();
  for (size_t k = 0; k < offsets.size(); ++k) x0[9 + k] = offsets[k];
  // Noise-free poses for the Jacobian (it is taken at the truth).
  FrameSynthetic exact = *s;
  FrameSpec clean = spec;
  clean.sigma_mm = spec.sigma_mm;
  for (size_t i = 0; i < exact.problem.poses.size(); ++i) {
    FlangePose& p = exact.problem.poses[i];
    if (p.role == PoseRole::kJog) continue;
    p.flange_in_world =
        s->pin_in_world - p.world_from_flange_rotation * s->point_in_flange[i];
  }
  int origin = -1;
  for (size_t i = 0; i < exact.problem.poses.size(); ++i) {
    FlangePose& p = exact.problem.poses[i];
    if (p.role == PoseRole::kOrigin) origin = static_cast<int>(i);
    if (p.role == PoseRole::kJog) {
      const FlangePose& o = exact.problem.poses[origin];
      p.flange_in_world = o.flange_in_world +
                          o.world_from_flange_rotation * s->point_in_flange[i];
    }
  }
  const int n = static_cast<int>(x0.size());
  const int m = 3 * static_cast<int>(exact.problem.poses.size());
  Eigen::MatrixXd j(m, n);
  for (int c = 0; c < n; ++c) {
    const double h = c >= 6 && c < 9 ? 1e-6 : 1e-4;
    Eigen::VectorXd xp = x0, xm = x0;
    xp[c] += h;
    xm[c] -= h;
    j.col(c) = (Residuals(exact, clean, s->is_inlier, xp) -
                Residuals(exact, clean, s->is_inlier, xm)) /
               (2.0 * h);
  }
  // J is whitened with sigma_mm: the information is J^T J / sigma^2... the
  // residuals are already divided by sigma, so J^T J is the information.
  const Eigen::MatrixXd info = j.transpose() * j;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(info);
  const double largest = eigen.eigenvalues().maxCoeff();
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < n; ++k) {
    if (eigen.eigenvalues()[k] > 1e-10 * largest) {
      inv[k] = 1.0 / eigen.eigenvalues()[k];
    }
  }
  const Eigen::MatrixXd cov = eigen.eigenvectors() * inv.asDiagonal() *
                              eigen.eigenvectors().transpose();
  s->crlb_tcp_cov = cov.block<3, 3>(0, 0);
  s->crlb_rotation_cov = cov.block<3, 3>(6, 6);
}

}  // namespace testing
}  // namespace tcpcal
