#include "solver/internal/frame_start.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <set>
#include <vector>

#include "solver/internal/frame_rows.h"
#include "solver/internal/rotation_manifold.h"
#include "solver/internal/validation.h"

namespace tcpcal::internal {
namespace {

// A tool vector (tool frame) and its measured direction (flange frame).
struct Pair {
  Eigen::Vector3d in_tool;
  Eigen::Vector3d in_flange;  // unit
  double weight;
  int row = -1;
};

// Two directions of one axis agree when they differ by less than this many
// times their touch noise's angle (sigma / length each).
constexpr double kAgreementSigmas = 6.0;

// The rotation R maximising sum w (R k_i) . d_i.
Eigen::Matrix3d Kabsch(const std::vector<Pair>& pairs) {
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (const Pair& p : pairs)
    h += p.weight * p.in_flange * p.in_tool.transpose();
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0
                ? -1.0
                : 1.0;
  return svd.matrixU() * d * svd.matrixV().transpose();
}

// The vector from the TCP to the point of a touching row, flange frame.
Eigen::Vector3d PointInFlange(const ModelRow& row, const Estimate& e) {
  return row.rotation.transpose() * (e.pins_in_world[row.pin] - row.position) -
         e.tcp_in_flange;
}

// A jog row's travel in the flange frame.
Eigen::Vector3d JogInFlange(const ModelData& data, const ModelRow& row) {
  const ModelRow& origin = data.rows[row.origin_row];
  return origin.rotation.transpose() * (row.position - origin.position);
}

void AddPair(const Eigen::Vector3d& in_tool, const Eigen::Vector3d& v,
             std::vector<Pair>* pairs, int row = -1) {
  const double length = v.norm();
  if (length > 0.0) pairs->push_back({in_tool, v / length, length, row});
}

// A robust start: the directions of each taught axis that agree with the
// most others (a consensus over its rows, the touch noise sigma telling
// what agrees). A mis-touched axis point tilts its direction by up to
// |e| / s, which would tilt a plain mean by its share; its rows outside the
// consensus are left out of the first fit (the outlier rounds judge them
// again). With two rows or fewer of an axis nothing is left out.
std::vector<Pair> Consensus(const std::vector<Pair>& pairs, double sigma,
                            std::vector<bool>* excluded) {
  std::vector<Pair> kept;
  for (int axis = 0; axis < 3; ++axis) {
    std::vector<const Pair*> of_axis;
    for (const Pair& p : pairs) {
      if (p.in_tool[axis] != 0.0) of_axis.push_back(&p);
    }
    if (of_axis.size() <= 2) {
      for (const Pair* p : of_axis) kept.push_back(*p);
      continue;
    }
    auto agree = [sigma](const Pair& a, const Pair& b) {
      const Eigen::Vector3d da = a.in_tool.sum() * a.in_flange;
      const Eigen::Vector3d db = b.in_tool.sum() * b.in_flange;
      return (da - db).norm() <=
             kAgreementSigmas * sigma * (1.0 / a.weight + 1.0 / b.weight);
    };
    size_t best = 0, best_count = 0;
    for (size_t i = 0; i < of_axis.size(); ++i) {
      size_t count = 0;
      for (const Pair* q : of_axis) count += agree(*of_axis[i], *q);
      if (count > best_count) {
        best = i;
        best_count = count;
      }
    }
    for (const Pair* q : of_axis) {
      if (best_count >= 2 && !agree(*of_axis[best], *q)) {
        if (q->row >= 0) (*excluded)[q->row] = true;
        continue;
      }
      kept.push_back(*q);
    }
  }
  return kept;
}

}  // namespace

void OffsetsAt(const ModelData& data, Estimate* e) {
  e->offsets.assign(data.offset_count, 0.0);
  const Eigen::Matrix3d& r = e->tool_rotation;
  for (const ModelRow& row : data.rows) {
    const Eigen::Vector3d k = SignedAxis(row.tool_axis, row.axis_sign);
    switch (row.kind) {
      case RowKind::kAxis:
        e->offsets[row.offset] = PointInFlange(row, *e).dot(r * k);
        break;
      case RowKind::kJog:
        e->offsets[row.offset] = JogInFlange(data, row).dot(r * k);
        break;
      case RowKind::kPlane: {
        const Eigen::Vector3d m = r.transpose() * PointInFlange(row, *e);
        e->offsets[row.offset] = m.dot(k);
        e->offsets[row.offset + 1] = m[row.other_axis];
        break;
      }
      default:
        break;
    }
  }
}

bool StartFrame(const SolveOptions& options, FitState* fit,
                SolveResult* result) {
  const ModelData& data = fit->model->data();
  const FitState& touch = *fit->touch;
  Estimate& e = fit->estimate;
  e.tcp_in_flange = touch.estimate.tcp_in_flange;
  e.pins_in_world = touch.estimate.pins_in_world;
  fit->excluded.assign(fit->pose_count, false);
  for (size_t k = 0; k < fit->touch_rows.size(); ++k) {
    if (k < touch.excluded.size() && touch.excluded[k]) {
      fit->excluded[fit->touch_rows[k]] = true;
    }
  }
  // The taught axes' directions.
  std::vector<Pair> pairs;
  std::set<int> axes;
  for (int i = 0; i < fit->pose_count; ++i) {
    const ModelRow& row = data.rows[i];
    const Eigen::Vector3d k = SignedAxis(row.tool_axis, row.axis_sign);
    if (row.kind == RowKind::kAxis) {
      AddPair(k, PointInFlange(row, e), &pairs, i);
      axes.insert(row.tool_axis);
    } else if (row.kind == RowKind::kJog) {
      AddPair(k, JogInFlange(data, row), &pairs, i);
      axes.insert(row.tool_axis);
    }
  }
  const double sigma =
      std::max({touch.sigma_hat, options.sigma_mm, options.jog_sigma_mm, 1e-3});
  pairs = Consensus(pairs, sigma, &fit->excluded);
  if (axes.size() >= 2) {
    e.tool_rotation = Kabsch(pairs);
  } else if (axes.size() == 1) {
    const int k0 = *axes.begin();
    fit->single_axis = k0;
    Eigen::Vector3d a = Eigen::Vector3d::Zero();
    for (const Pair& p : pairs) a += p.weight * p.in_tool[k0] * p.in_flange;
    a.normalize();
    e.tool_rotation = MinimalRotation(SignedAxis(k0, 1), a);
    // Plane rows through the axis that name another axis' side fix the
    // spin; those that name the taught axis' side leave a half turn open.
    std::vector<Pair> spin;
    bool side_of_taught_axis = false;
    for (const ModelRow& row : data.rows) {
      if (row.kind != RowKind::kPlane) continue;
      if (row.tool_axis != k0 && row.other_axis != k0) continue;
      if (row.tool_axis == k0) {
        side_of_taught_axis = true;
        continue;
      }
      const Eigen::Vector3d v = PointInFlange(row, e);
      AddPair(SignedAxis(row.tool_axis, row.axis_sign), v - v.dot(a) * a,
              &spin);
    }
    if (!spin.empty()) {
      pairs.insert(pairs.end(), spin.begin(), spin.end());
      e.tool_rotation = Kabsch(pairs);
      fit->single_axis = -1;
    } else {
      fit->sign_open = side_of_taught_axis;
    }
  } else if (data.prior_rotation_information > 0.0) {
    e.tool_rotation = data.prior_rotation;
  } else {
    Refuse(
        "the orientation rows teach no tool axis: plane rows fix the spin "
        "about a taught axis only; add axis rows (axis+z, ...) or jog rows, "
        "or give a CAD frame with a sigma",
        result);
    return false;
  }
  OffsetsAt(data, &e);
  return true;
}

}  // namespace tcpcal::internal
