#include "benchmarks/bench/estimators.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>

namespace tcpcal::bench {
namespace {

double Seconds(std::chrono::steady_clock::time_point a,
               std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

Estimate FromSolveResult(const SolveResult& r) {
  Estimate e;
  e.status = r.status;
  e.message = r.message;
  if (r.status == SolveStatus::kOk) {
    e.tcp = r.tcp_in_flange;
    e.has_covariance = r.has_covariance;
    if (r.has_covariance) e.covariance = r.tcp_covariance_mm2;
  }
  e.outliers = r.outliers;
  if (r.tool_frame) {
    e.has_frame = true;
    e.frame_status = r.tool_frame->status;
    e.rotation = r.tool_frame->tool_rotation;
    e.has_rotation_covariance = r.tool_frame->has_covariance;
    e.rotation_covariance = r.tool_frame->rotation_covariance_rad2;
  }
  return e;
}

// The TCP-only estimators written here take no orientation rows.
bool HasOrientationRows(const Problem& problem) {
  for (const FlangePose& p : problem.poses) {
    if (p.role == PoseRole::kAxis || p.role == PoseRole::kPlane ||
        p.role == PoseRole::kJog) {
      return true;
    }
  }
  return false;
}

Estimate PairwiseAveraged(const Problem& problem, const SolveOptions& base) {
  SolveOptions options = base;
  options.loss = LossType::kNone;
  options.formulation = Formulation::kPairwise;
  if (problem.method != Method::kMultiApproach) {
    Estimate e;
    e.applicable = false;
    e.status = SolveStatus::kInvalidInput;
    e.message = std::string(
                    "the pairwise form applies to multi-approach "
                    "problems only, not ") +
                ToString(problem.method);
    return e;
  }
  // Split into repetitions (approach groups), keeping the pose indices.
  std::map<int, std::vector<int>> groups;
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    groups[problem.poses[i].group].push_back(static_cast<int>(i));
  }
  if (groups.size() <= 1) return FromSolveResult(Solve(problem, options));
  Estimate e;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  Eigen::Matrix3d cov_sum = Eigen::Matrix3d::Zero();
  int observable = 0;
  bool all_covariances = true;
  std::string first_failure;
  SolveStatus first_status = SolveStatus::kUnderdetermined;
  for (const auto& [group, indices] : groups) {
    Problem sub = problem;
    sub.poses.clear();
    for (int i : indices) sub.poses.push_back(problem.poses[i]);
    const SolveResult r = Solve(sub, options);
    for (int o : r.outliers) e.outliers.push_back(indices[o]);
    if (r.status != SolveStatus::kOk) {
      if (first_failure.empty()) {
        first_failure = "group " + std::to_string(group) + ": " + r.message;
        first_status = r.status;
      }
      continue;
    }
    ++observable;
    sum += r.tcp_in_flange;
    all_covariances = all_covariances && r.has_covariance;
    if (r.has_covariance) cov_sum += r.tcp_covariance_mm2;
  }
  std::sort(e.outliers.begin(), e.outliers.end());
  if (observable == 0) {
    e.status = first_status;
    e.message = "no repetition is observable alone; " + first_failure;
    return e;
  }
  e.status = SolveStatus::kOk;
  e.tcp = sum / observable;
  e.has_covariance = all_covariances;
  if (all_covariances) {
    e.covariance = cov_sum / (static_cast<double>(observable) * observable);
  }
  e.message = "average of " + std::to_string(observable) + " of " +
              std::to_string(groups.size()) + " repetitions solved alone";
  if (!first_failure.empty()) e.message += " (" + first_failure + ")";
  return e;
}

}  // namespace

const std::vector<Estimator>& AllEstimators() {
  static const auto* all = new std::vector<Estimator>{
      {EstimatorId::kClosedForm, "closed_form",
       "stacked linear least squares, pins eliminated (bench's own, no Ceres)"},
      {EstimatorId::kPairwiseAveraged, "pairwise_avg",
       "paper's pairwise eq. (7), least squares, repetitions solved alone "
       "and averaged"},
      {EstimatorId::kPivotLs, "pivot_ls",
       "engine, pivot form, no loss (joint solve of all repetitions)"},
      {EstimatorId::kHuber, "huber", "engine, pivot form, Huber loss"},
      {EstimatorId::kCauchy, "cauchy",
       "engine, pivot form, Cauchy loss (the service's default)"},
      {EstimatorId::kSoftL1, "soft_l1", "engine, pivot form, soft-L1 loss"},
      {EstimatorId::kTukey, "tukey", "engine, pivot form, Tukey biweight"},
  };
  return *all;
}

Estimate ClosedFormLeastSquares(const Problem& problem, double rank_tolerance,
                                double outlier_threshold_sigma) {
  Estimate e;
  if (problem.method != Method::kMultiApproach &&
      problem.method != Method::kBaseTool) {
    e.applicable = false;
    e.status = SolveStatus::kInvalidInput;
    e.message = std::string(
                    "closed form covers multi-approach and base-tool "
                    "problems, not ") +
                ToString(problem.method);
    return e;
  }
  const bool base_tool = problem.method == Method::kBaseTool;
  if (base_tool && !problem.reference_tcp) {
    e.status = SolveStatus::kInvalidInput;
    e.message = "base-tool problem without the reference TCP";
    return e;
  }
  const Eigen::Vector3d t_ref = base_tool ? problem.reference_tcp->tcp_in_flange
                                          : Eigen::Vector3d::Zero();
  // Pass 1, per pin: W = rows, S = sum of R over tool rows, c = sum of the
  // known part k (p for tool rows, R t_ref + p for reference rows).
  std::map<int, int> pin_of_group;
  std::vector<int> pin(problem.poses.size());
  std::vector<double> w;
  std::vector<Eigen::Matrix3d> s;
  std::vector<Eigen::Vector3d> c;
  int tool_rows = 0;
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    const FlangePose& p = problem.poses[i];
    auto it = pin_of_group.find(p.group);
    if (it == pin_of_group.end()) {
      it = pin_of_group.emplace(p.group, static_cast<int>(w.size())).first;
      w.push_back(0.0);
      s.push_back(Eigen::Matrix3d::Zero());
      c.push_back(Eigen::Vector3d::Zero());
    }
    const int g = it->second;
    pin[i] = g;
    w[g] += 1.0;
    const bool reference = p.role == PoseRole::kReference;
    if (reference && !base_tool) {
      e.status = SolveStatus::kInvalidInput;
      e.message = "reference pose " + std::to_string(i) +
                  " in a problem without the base-tool method";
      return e;
    }
    if (reference) {
      c[g] += p.world_from_flange_rotation * t_ref + p.flange_in_world;
    } else {
      ++tool_rows;
      s[g] += p.world_from_flange_rotation;
      c[g] += p.flange_in_world;
    }
  }
  // Pass 2: residual r_i = A_i t + b_i with q_g(t) = (S t + c) / W,
  // A_i = R_i - S/W (tool) or -S/W (reference), b_i = k_i - c/W.
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  Eigen::Vector3d g_vec = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    const FlangePose& p = problem.poses[i];
    const int g = pin[i];
    const bool reference = p.role == PoseRole::kReference;
    Eigen::Matrix3d a = -s[g] / w[g];
    Eigen::Vector3d b = -c[g] / w[g];
    if (reference) {
      b += p.world_from_flange_rotation * t_ref + p.flange_in_world;
    } else {
      a += p.world_from_flange_rotation;
      b += p.flange_in_world;
    }
    h.noalias() += a.transpose() * a;
    g_vec.noalias() += a.transpose() * b;
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(h);
  const Eigen::Vector3d lambda = eig.eigenvalues().cwiseMax(0.0);  // ascending
  if (tool_rows == 0 || !(lambda(2) > 0.0) ||
      std::sqrt(lambda(0)) < rank_tolerance * std::sqrt(lambda(2))) {
    e.status = SolveStatus::kUnderdetermined;
    e.message = "the poses do not determine the TCP along (" +
                std::to_string(eig.eigenvectors()(0, 0)) + ", " +
                std::to_string(eig.eigenvectors()(1, 0)) + ", " +
                std::to_string(eig.eigenvectors()(2, 0)) + ") (flange frame)";
    return e;
  }
  const Eigen::Matrix3d h_inv = h.inverse();
  e.tcp = -h_inv * g_vec;
  e.status = SolveStatus::kOk;
  // Residuals, sigma-hat over all rows, outliers by the engine's rule.
  std::vector<Eigen::Vector3d> q(w.size());
  for (size_t g = 0; g < w.size(); ++g) q[g] = (s[g] * e.tcp + c[g]) / w[g];
  double sum_sq = 0.0;
  std::vector<double> miss(problem.poses.size());
  for (size_t i = 0; i < problem.poses.size(); ++i) {
    const FlangePose& p = problem.poses[i];
    const Eigen::Vector3d& tcp = p.role == PoseRole::kReference ? t_ref : e.tcp;
    miss[i] =
        (p.world_from_flange_rotation * tcp + p.flange_in_world - q[pin[i]])
            .norm();
    sum_sq += miss[i] * miss[i];
  }
  const int dof = 3 * static_cast<int>(problem.poses.size()) - 3 -
                  3 * static_cast<int>(w.size());
  if (dof > 0) {
    const double sigma2 = sum_sq / dof;
    e.covariance = sigma2 * h_inv;
    e.has_covariance = true;
    const double limit = outlier_threshold_sigma * std::sqrt(sigma2);
    for (size_t i = 0; i < miss.size(); ++i) {
      if (problem.poses[i].role != PoseRole::kReference && miss[i] > limit) {
        e.outliers.push_back(static_cast<int>(i));
      }
    }
  }
  e.message = "closed form";
  return e;
}

Judgement Judge(const Estimate& estimate, const Truth& truth) {
  Judgement j;
  j.as_expected = truth.expect_status == ToString(estimate.status);
  if (estimate.status == SolveStatus::kOk && truth.expect_status == "OK") {
    const Eigen::Vector3d e = estimate.tcp - truth.tcp;
    j.error_mm = e.norm();
    if (truth.has_crlb) {
      j.error_over_crlb = j.error_mm / std::sqrt(truth.crlb.trace());
      j.chi2_crlb = e.dot(truth.crlb.ldlt().solve(e));
    }
    if (estimate.has_covariance) {
      j.chi2_reported = e.dot(estimate.covariance.ldlt().solve(e));
      j.covered = j.chi2_reported <= kChi2Dof3P99;
    }
  }
  if (truth.has_rotation && estimate.has_frame) {
    j.frame_as_expected =
        truth.expect_frame_status == ToString(estimate.frame_status);
    if (estimate.frame_status == SolveStatus::kOk &&
        truth.expect_frame_status == "OK") {
      const Eigen::AngleAxisd turn(truth.rotation.transpose() *
                                   estimate.rotation);
      const Eigen::Vector3d d = turn.angle() * turn.axis();
      j.rotation_error_deg = turn.angle() * 180.0 / M_PI;
      if (truth.has_crlb_rotation) {
        j.rotation_over_crlb =
            turn.angle() / std::sqrt(truth.crlb_rotation.trace());
        j.rotation_chi2_crlb = d.dot(truth.crlb_rotation.ldlt().solve(d));
      }
    }
  }
  size_t a = 0, b = 0;  // merge the two ascending index lists
  while (a < truth.outliers.size() || b < estimate.outliers.size()) {
    if (b == estimate.outliers.size() ||
        (a < truth.outliers.size() &&
         truth.outliers[a] < estimate.outliers[b])) {
      ++j.outliers_missed;
      ++a;
    } else if (a == truth.outliers.size() ||
               estimate.outliers[b] < truth.outliers[a]) {
      ++j.outliers_extra;
      ++b;
    } else {
      ++j.outliers_found;
      ++a;
      ++b;
    }
  }
  return j;
}

Estimate RunEstimator(EstimatorId id, const Problem& problem,
                      const SolveOptions& base) {
  const auto start = std::chrono::steady_clock::now();
  Estimate e;
  SolveOptions options = base;
  options.formulation = Formulation::kPivot;
  if ((id == EstimatorId::kClosedForm ||
       id == EstimatorId::kPairwiseAveraged) &&
      HasOrientationRows(problem)) {
    e.applicable = false;
    e.status = SolveStatus::kInvalidInput;
    e.message = "a TCP-only estimator: the log has orientation rows";
    return e;
  }
  switch (id) {
    case EstimatorId::kClosedForm:
      e = ClosedFormLeastSquares(problem, base.rank_tolerance,
                                 base.outlier_threshold_sigma);
      break;
    case EstimatorId::kPairwiseAveraged:
      e = PairwiseAveraged(problem, base);
      break;
    case EstimatorId::kPivotLs:
      options.loss = LossType::kNone;
      e = FromSolveResult(Solve(problem, options));
      break;
    case EstimatorId::kHuber:
      options.loss = LossType::kHuber;
      e = FromSolveResult(Solve(problem, options));
      break;
    case EstimatorId::kCauchy:
      options.loss = LossType::kCauchy;
      e = FromSolveResult(Solve(problem, options));
      break;
    case EstimatorId::kSoftL1:
      options.loss = LossType::kSoftL1;
      e = FromSolveResult(Solve(problem, options));
      break;
    case EstimatorId::kTukey:
      options.loss = LossType::kTukey;
      e = FromSolveResult(Solve(problem, options));
      break;
  }
  e.seconds = Seconds(start, std::chrono::steady_clock::now());
  return e;
}

}  // namespace tcpcal::bench
