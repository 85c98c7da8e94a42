#include "tests/support/synthetic.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>

#include "solver/rotation.h"
#include "tests/support/random.h"

namespace tcpcal {
namespace testing {
namespace {

Eigen::Vector3d RandomTcp(std::mt19937_64& rng) {
  const double length_mm = Uniform(50.0, 300.0, rng);
  const double off_axis = Uniform(0.0, 25.0 * kDegToRad, rng);
  const double azimuth = Uniform(0.0, 2.0 * kPi, rng);
  return length_mm * Eigen::Vector3d(std::sin(off_axis) * std::cos(azimuth),
                                     std::sin(off_axis) * std::sin(azimuth),
                                     std::cos(off_axis));
}

Eigen::Matrix3d RandomApproachRotation(const SyntheticSpec& spec,
                                       const Eigen::Vector3d& tool_axis,
                                       std::mt19937_64& rng) {
  const double tilt =
      Uniform(spec.tilt_min_deg, spec.tilt_max_deg, rng) * kDegToRad;
  const double azimuth = Uniform(0.0, 2.0 * kPi, rng);
  const double spin = Uniform(-0.5, 0.5, rng) * spec.spin_range_deg * kDegToRad;
  return ApproachRotation(tool_axis, tilt, azimuth, spin);
}

Eigen::Vector3d AxisOrZ(const Eigen::Vector3d& v) {
  return v.norm() > 0.0 ? Eigen::Vector3d(v.normalized())
                        : Eigen::Vector3d::UnitZ();
}

// The touch error of every pose, then the flange positions from them.
void DrawTouchErrors(const SyntheticSpec& spec, std::mt19937_64& rng,
                     SyntheticProblem* s) {
  const int n = static_cast<int>(s->problem.poses.size());
  s->touch_error_in_world.assign(n, Eigen::Vector3d::Zero());
  for (int i = 0; i < n; ++i) {
    FlangePose& pose = s->problem.poses[i];
    Eigen::Vector3d& e = s->touch_error_in_world[i];
    if (s->is_inlier[i]) {
      e = spec.sigma_mm * Gaussian3(rng);
    } else {
      const Eigen::Vector3d direction = RandomUnitVector(rng);
      e = Uniform(spec.outlier_min_mm, spec.outlier_max_mm, rng) * direction;
    }
    const Eigen::Vector3d& tip_in_flange = pose.role == PoseRole::kReference
                                               ? *s->reference_tcp
                                               : s->tcp_in_flange;
    pose.flange_in_world = s->pins_in_world[pose.group] + e -
                           pose.world_from_flange_rotation * tip_in_flange;
  }
}

bool IsZero(const Eigen::Matrix3d& m) { return (m.array() == 0.0).all(); }

// Dense J^T J (unit sigma) of the model over the used poses; see
// CramerRaoTcp for the unknowns.
struct NormalEquations {
  Eigen::MatrixXd jtj;
  // Offset of the reference TCP's block, -1 when it is a constant.
  int reference_offset = -1;
};

NormalEquations BuildNormalEquations(const Problem& problem,
                                     const std::vector<bool>& use,
                                     bool reference_is_unknown) {
  const bool pin_known = problem.method == Method::kDirectMeasured &&
                         problem.pin_in_world.has_value();
  const bool has_reference = problem.reference_tcp.has_value();
  const int n = static_cast<int>(problem.poses.size());
  auto used = [&](int i) {
    if (!use.empty() && !use[i]) return false;
    const FlangePose& pose = problem.poses[i];
    if (pose.role == PoseRole::kReference) return has_reference && !pin_known;
    return true;
  };

  std::map<int, int> pin_offset;
  int size = 3;
  if (!pin_known) {
    for (int i = 0; i < n; ++i) {
      if (used(i) && pin_offset.count(problem.poses[i].group) == 0) {
        pin_offset[problem.poses[i].group] = 0;
      }
    }
    for (auto& [group, offset] : pin_offset) {
      offset = size;
      size += 3;
    }
  }
  NormalEquations normal;
  if (reference_is_unknown) {
    normal.reference_offset = size;
    size += 3;
  }

  Eigen::MatrixXd& h = normal.jtj;
  h = Eigen::MatrixXd::Zero(size, size);
  const Eigen::Matrix3d identity = Eigen::Matrix3d::Identity();
  for (int i = 0; i < n; ++i) {
    if (!used(i)) continue;
    const FlangePose& pose = problem.poses[i];
    const Eigen::Matrix3d& r = pose.world_from_flange_rotation;
    // Row blocks: d e / d x for each unknown x this row touches.
    std::vector<std::pair<int, Eigen::Matrix3d>> blocks;
    if (pose.role == PoseRole::kTool) {
      blocks.emplace_back(0, r);
    } else if (normal.reference_offset >= 0) {
      blocks.emplace_back(normal.reference_offset, r);
    }
    if (!pin_known) blocks.emplace_back(pin_offset.at(pose.group), -identity);
    for (const auto& [a, ja] : blocks) {
      for (const auto& [b, jb] : blocks) {
        h.block<3, 3>(a, b) += ja.transpose() * jb;
      }
    }
  }
  return normal;
}

// Schur complement of the (symmetric, others-block positive definite) matrix
// onto its leading 3x3 block.
Eigen::Matrix3d SchurOntoTcp(const Eigen::MatrixXd& m) {
  const int rest = static_cast<int>(m.rows()) - 3;
  Eigen::Matrix3d s = m.topLeftCorner<3, 3>();
  if (rest > 0) {
    const Eigen::MatrixXd others = m.bottomRightCorner(rest, rest);
    const Eigen::MatrixXd cross = m.bottomLeftCorner(rest, 3);
    s -= cross.transpose() * others.ldlt().solve(cross);
  }
  return 0.5 * (s + s.transpose());
}

bool Observable(const Eigen::Matrix3d& information, double relative_tolerance) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(information);
  const double largest = eigen.eigenvalues()(2);
  return largest > 0.0 && eigen.eigenvalues()(0) > relative_tolerance * largest;
}

std::string FormatDouble(double value) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.17g", value);
  return buffer;
}

std::string JsonVector(const Eigen::Vector3d& v) {
  return "[" + FormatDouble(v.x()) + ", " + FormatDouble(v.y()) + ", " +
         FormatDouble(v.z()) + "]";
}

}  // namespace

SyntheticProblem MakeSynthetic(const SyntheticSpec& spec,
                               std::mt19937_64& rng) {
  SyntheticProblem s;
  s.sigma_mm = spec.sigma_mm;
  s.tcp_in_flange = spec.tcp_in_flange ? *spec.tcp_in_flange : RandomTcp(rng);
  const Eigen::Vector3d tool_axis = AxisOrZ(s.tcp_in_flange);
  const int groups = std::max(spec.groups, 0);
  const int poses_per_group = std::max(spec.poses_per_group, 0);
  const int references_per_group = std::max(spec.reference_poses_per_group, 0);

  for (int g = 0; g < groups; ++g) {
    const Eigen::Vector3d offset(Uniform(-1.0, 1.0, rng),
                                 Uniform(-1.0, 1.0, rng),
                                 Uniform(-1.0, 1.0, rng));
    s.pins_in_world.push_back(spec.pin_nominal_in_world +
                              spec.pin_spread_mm * offset);
  }

  // Orientations shared by all groups (kTwoApproaches, kIdentical).
  std::vector<Eigen::Matrix3d> shared;
  if (spec.geometry == Geometry::kTwoApproaches) {
    shared.push_back(RandomApproachRotation(spec, tool_axis, rng));
    Eigen::Matrix3d second;
    do {
      second = RandomApproachRotation(spec, tool_axis, rng);
    } while (AngleBetweenDeg(shared[0], second) < 15.0);
    shared.push_back(second);
  } else if (spec.geometry == Geometry::kIdentical) {
    shared.push_back(RandomApproachRotation(spec, tool_axis, rng));
  }

  Problem& problem = s.problem;
  std::vector<int> tool_indices;
  if (references_per_group > 0) {
    problem.method = Method::kBaseTool;
    s.reference_tcp = spec.reference_tcp_in_flange;
    TcpPrior reference;
    reference.tcp_in_flange = spec.reference_tcp_in_flange;
    problem.reference_tcp = reference;
  }
  const Eigen::Vector3d spin_axis = AxisOrZ(spec.spin_axis_in_flange);
  for (int g = 0; g < groups; ++g) {
    for (int k = 0; k < references_per_group; ++k) {
      FlangePose pose;
      pose.group = g;
      pose.role = PoseRole::kReference;
      pose.world_from_flange_rotation = RandomApproachRotation(
          spec, AxisOrZ(spec.reference_tcp_in_flange), rng);
      problem.poses.push_back(pose);
    }
    const Eigen::Matrix3d spin_base =
        spec.geometry == Geometry::kSpinOnly
            ? RandomApproachRotation(spec, tool_axis, rng)
            : Eigen::Matrix3d::Identity();
    for (int k = 0; k < poses_per_group; ++k) {
      FlangePose pose;
      pose.group = g;
      switch (spec.geometry) {
        case Geometry::kTilted:
          pose.world_from_flange_rotation =
              RandomApproachRotation(spec, tool_axis, rng);
          break;
        case Geometry::kSpinOnly: {
          const double spin = spec.spin_range_deg * kDegToRad *
                              ((k + 0.5) / poses_per_group - 0.5);
          pose.world_from_flange_rotation =
              spin_base * Eigen::AngleAxisd(spin, spin_axis).toRotationMatrix();
          break;
        }
        case Geometry::kTwoApproaches:
          pose.world_from_flange_rotation = shared[k % 2];
          break;
        case Geometry::kIdentical:
          pose.world_from_flange_rotation = shared[0];
          break;
      }
      tool_indices.push_back(static_cast<int>(problem.poses.size()));
      problem.poses.push_back(pose);
    }
  }

  // Planted outliers: a uniformly random subset of the tool poses.
  const int tool_count = static_cast<int>(tool_indices.size());
  const int outlier_count = std::clamp(
      static_cast<int>(std::lround(spec.outlier_fraction * tool_count)), 0,
      tool_count);
  for (int k = 0; k < outlier_count; ++k) {
    std::swap(tool_indices[k],
              tool_indices[k + UniformIndex(tool_count - k, rng)]);
  }
  s.outliers.assign(tool_indices.begin(), tool_indices.begin() + outlier_count);
  std::sort(s.outliers.begin(), s.outliers.end());
  s.is_inlier.assign(problem.poses.size(), true);
  for (int index : s.outliers) s.is_inlier[index] = false;

  DrawTouchErrors(spec, rng, &s);

  s.crlb_tcp_cov = CramerRaoTcp(problem, s.is_inlier, spec.sigma_mm);
  s.crlb_tcp_rms_mm = std::sqrt(s.crlb_tcp_cov.trace());
  s.unobservable_directions_in_flange =
      UnobservableTcpDirections(problem, s.is_inlier);
  return s;
}

void RedrawTouchErrors(const SyntheticSpec& spec, std::mt19937_64& rng,
                       SyntheticProblem* synthetic) {
  synthetic->sigma_mm = spec.sigma_mm;
  DrawTouchErrors(spec, rng, synthetic);
  synthetic->crlb_tcp_cov =
      CramerRaoTcp(synthetic->problem, synthetic->is_inlier, spec.sigma_mm);
  synthetic->crlb_tcp_rms_mm = std::sqrt(synthetic->crlb_tcp_cov.trace());
}

Eigen::Matrix3d CramerRaoTcp(const Problem& problem,
                             const std::vector<bool>& use, double sigma_mm) {
  const Eigen::Matrix3d infinite =
      Eigen::Matrix3d::Constant(std::numeric_limits<double>::infinity());
  if (problem.method == Method::kDirectCad) {
    return problem.cad_tcp ? problem.cad_tcp->covariance_mm2
                           : Eigen::Matrix3d::Zero();
  }
  const bool reference_uncertain =
      problem.reference_tcp.has_value() &&
      !IsZero(problem.reference_tcp->covariance_mm2) && sigma_mm > 0.0;
  const bool has_cad_prior = problem.cad_tcp.has_value() &&
                             !IsZero(problem.cad_tcp->covariance_mm2) &&
                             sigma_mm > 0.0;
  const NormalEquations normal =
      BuildNormalEquations(problem, use, reference_uncertain);

  if (sigma_mm <= 0.0) {
    return Observable(SchurOntoTcp(normal.jtj), 1e-10) ? Eigen::Matrix3d::Zero()
                                                       : infinite;
  }

  // Fisher information: J^T J / sigma^2 plus the priors' information.
  Eigen::MatrixXd information = normal.jtj / (sigma_mm * sigma_mm);
  if (has_cad_prior) {
    information.topLeftCorner<3, 3>() +=
        problem.cad_tcp->covariance_mm2.inverse();
  }
  if (reference_uncertain) {
    information.block<3, 3>(normal.reference_offset, normal.reference_offset) +=
        problem.reference_tcp->covariance_mm2.inverse();
  }
  if (!Observable(SchurOntoTcp(information), 1e-10)) return infinite;

  const int size = static_cast<int>(information.rows());
  const Eigen::MatrixXd tcp_columns = information.ldlt().solve(
      Eigen::MatrixXd::Identity(size, size).leftCols(3));
  const Eigen::Matrix3d covariance = tcp_columns.topRows(3);
  return 0.5 * (covariance + covariance.transpose());
}

Eigen::Matrix3d TcpInformation(const Problem& problem,
                               const std::vector<bool>& use) {
  if (problem.method == Method::kDirectCad) return Eigen::Matrix3d::Zero();
  return SchurOntoTcp(BuildNormalEquations(problem, use, false).jtj);
}

std::vector<Eigen::Vector3d> UnobservableTcpDirections(
    const Problem& problem, const std::vector<bool>& use,
    double relative_tolerance) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eigen(
      TcpInformation(problem, use));
  const double largest = eigen.eigenvalues()(2);
  std::vector<Eigen::Vector3d> directions;
  for (int k = 0; k < 3; ++k) {
    if (largest <= 0.0 ||
        eigen.eigenvalues()(k) < relative_tolerance * largest) {
      directions.push_back(eigen.eigenvectors().col(k).normalized());
    }
  }
  return directions;
}

double MaxOrientationSpreadDeg(const Problem& problem) {
  double spread_deg = 0.0;
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    if (problem.poses[i].role != PoseRole::kTool) continue;
    for (size_t j = i + 1; j < problem.poses.size(); ++j) {
      if (problem.poses[j].role != PoseRole::kTool) continue;
      spread_deg = std::max(
          spread_deg,
          AngleBetweenDeg(problem.poses[i].world_from_flange_rotation,
                          problem.poses[j].world_from_flange_rotation));
    }
  }
  return spread_deg;
}

void WriteApproachLogCsv(const std::vector<LabeledSynthetic>& problems,
                         std::ostream& out) {
  out << "robot,tool,group,role,x,y,z,qw,qx,qy,qz\n";
  for (const LabeledSynthetic& labeled : problems) {
    for (const FlangePose& pose : labeled.synthetic->problem.poses) {
      Eigen::Quaterniond q(pose.world_from_flange_rotation);
      q.normalize();
      if (q.w() < 0.0) q.coeffs() *= -1.0;
      out << labeled.robot << ',' << labeled.tool << ',' << pose.group << ','
          << (pose.role == PoseRole::kReference ? "reference" : "tool");
      for (double value :
           {pose.flange_in_world.x(), pose.flange_in_world.y(),
            pose.flange_in_world.z(), q.w(), q.x(), q.y(), q.z()}) {
        out << ',' << FormatDouble(value);
      }
      out << '\n';
    }
  }
}

void WriteTruthJson(const std::vector<LabeledSynthetic>& problems,
                    std::ostream& out) {
  out << "{\"problems\": [";
  for (size_t k = 0; k < problems.size(); ++k) {
    const SyntheticProblem& s = *problems[k].synthetic;
    const bool observable = s.unobservable_directions_in_flange.empty();
    out << (k == 0 ? "\n" : ",\n") << "  {\"robot\": \"" << problems[k].robot
        << "\", \"tool\": \"" << problems[k].tool << "\",\n"
        << "   \"expect_status\": \"" << (observable ? "OK" : "UNDERDETERMINED")
        << "\",\n"
        << "   \"tcp\": " << JsonVector(s.tcp_in_flange) << ",\n"
        << "   \"tips\": {";
    for (size_t g = 0; g < s.pins_in_world.size(); ++g) {
      out << (g == 0 ? "" : ", ") << '"' << g
          << "\": " << JsonVector(s.pins_in_world[g]);
    }
    out << "},\n   \"sigma_mm\": " << FormatDouble(s.sigma_mm)
        << ",\n   \"outliers\": [";
    for (size_t i = 0; i < s.outliers.size(); ++i) {
      out << (i == 0 ? "" : ", ") << s.outliers[i];
    }
    out << "],\n   \"poses\": " << s.problem.poses.size();
    if (s.reference_tcp) {
      out << ",\n   \"reference_tcp\": " << JsonVector(*s.reference_tcp);
    }
    if (observable) {
      out << ",\n   \"crlb_tcp_cov\": [";
      for (int i = 0; i < 9; ++i) {
        out << (i == 0 ? "" : ", ")
            << FormatDouble(s.crlb_tcp_cov(i / 3, i % 3));
      }
      out << "],\n   \"crlb_tcp_rms_mm\": " << FormatDouble(s.crlb_tcp_rms_mm);
    } else {
      out << ",\n   \"unobservable_axis_flange\": "
          << JsonVector(s.unobservable_directions_in_flange.front());
    }
    out << "}";
  }
  out << "\n]}\n";
}

}  // namespace testing
}  // namespace tcpcal
