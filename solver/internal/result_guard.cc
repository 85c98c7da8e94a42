#include "solver/internal/result_guard.h"

#include <Eigen/Core>
#include <cmath>
#include <utility>
#include <vector>

#include "solver/internal/validation.h"

namespace tcpcal::internal {
namespace {

// Collects the first non-finite number, by field name.
class Finder {
 public:
  bool found() const { return !what_.empty(); }
  const std::string& what() const { return what_; }

  void Number(const std::string& field, double v) {
    if (!found() && !std::isfinite(v)) what_ = field + " = " + Text(v);
  }
  template <typename Derived>
  void Matrix(const std::string& field, const Eigen::MatrixBase<Derived>& m) {
    for (Eigen::Index r = 0; r < m.rows() && !found(); ++r) {
      for (Eigen::Index c = 0; c < m.cols() && !found(); ++c) {
        if (!std::isfinite(m(r, c))) {
          what_ = (m.cols() == 1
                       ? Printf("%s.%c", field.c_str(), r < 3 ? "xyz"[r] : '?')
                       : Printf("%s(%d,%d)", field.c_str(), static_cast<int>(r),
                                static_cast<int>(c))) +
                  " = " + Text(m(r, c));
        }
      }
    }
  }

 private:
  static std::string Text(double v) {
    return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  }
  std::string what_;
};

}  // namespace

std::string FirstNonFinite(const SolveResult& r) {
  Finder f;
  f.Matrix("tcp_in_flange", r.tcp_in_flange);
  f.Matrix("tcp_covariance_mm2", r.tcp_covariance_mm2);
  for (size_t g = 0; g < r.pins.size(); ++g) {
    f.Matrix(Printf("pins[%zu].pin_in_world", g), r.pins[g].pin_in_world);
    f.Matrix(Printf("pins[%zu].covariance_mm2", g), r.pins[g].covariance_mm2);
  }
  for (size_t k = 0; k < r.unobservable_directions_in_flange.size(); ++k) {
    f.Matrix(Printf("unobservable_directions_in_flange[%zu]", k),
             r.unobservable_directions_in_flange[k]);
  }
  f.Matrix("singular_values", r.singular_values);
  // +inf is what a singular information honestly has.
  if (std::isnan(r.condition_number)) f.Number("condition_number", NAN);
  f.Number("max_orientation_spread_deg", r.max_orientation_spread_deg);
  for (size_t i = 0; i < r.residual_mm.size(); ++i) {
    f.Number(Printf("residual_mm[%zu]", i), r.residual_mm[i]);
  }
  f.Number("rms_residual_mm", r.rms_residual_mm);
  f.Number("mean_residual_mm", r.mean_residual_mm);
  f.Number("max_residual_mm", r.max_residual_mm);
  f.Number("sigma_mm", r.sigma_mm);
  f.Number("loss_scale_mm", r.loss_scale_mm);
  for (size_t g = 0; g < r.group_results.size(); ++g) {
    f.Matrix(Printf("group_results[%zu].tcp_in_flange", g),
             r.group_results[g].tcp_in_flange);
  }
  f.Number("group_spread_mm", r.group_spread_mm);
  if (r.tool_frame) {
    const ToolFrameResult& t = *r.tool_frame;
    f.Matrix("tool_frame.tool_rotation", t.tool_rotation);
    f.Matrix("tool_frame.rotation_covariance_rad2", t.rotation_covariance_rad2);
    f.Matrix("tool_frame.covariance", t.covariance);
    f.Matrix("tool_frame.rotation_stddev_deg", t.rotation_stddev_deg);
    for (size_t k = 0; k < t.unobservable_axes_in_tool.size(); ++k) {
      f.Matrix(Printf("tool_frame.unobservable_axes_in_tool[%zu]", k),
               t.unobservable_axes_in_tool[k]);
    }
    f.Number("tool_frame.jog_sigma_mm", t.jog_sigma_mm);
  }
  return f.what();
}

void GuardFinite(SolveResult* result) {
  const std::string what = FirstNonFinite(*result);
  if (what.empty()) return;
  SolveResult failed;
  failed.status = SolveStatus::kFailed;
  failed.message = "numerical failure: " + what + " (was " +
                   ToString(result->status) +
                   "); the poses or options are too extreme to solve";
  failed.warnings = std::move(result->warnings);
  failed.method = result->method;
  failed.formulation = result->formulation;
  failed.loss = result->loss;
  failed.iterations = result->iterations;
  *result = std::move(failed);
}

}  // namespace tcpcal::internal
