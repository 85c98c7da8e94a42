// Internal: the tip-miss model of one problem, and the interface its
// formulations share.
//
// Unknowns: the TCP t = tcp_in_flange and one pin q_g = pin_in_world per
// approach group g. Each pose is a row of the model with its own tip miss
// (mm, world frame):
//
//     tool row (pivot_model.h):         e_i = R_i t + p_i - q_g
//     reference row (base_tool.h):      e_j = R_j t_ref + p_j - q_g
//     known-pin row (direct_input.h):   e_i = R_i t + p_i - q_known
//
// and a CAD TCP with a covariance adds a prior on t (direct_input.h).
//
// Orientation rows (stage 2) add the tool rotation R (flange -> tool, on
// SO(3), perturbed on the right: R Exp(d), d about the tool's own axes) and
// each row's own offsets to the unknowns:
//
//     axis row (axis_row.h):    e_i = R_i (t + s_i R k) + p_i - q_g
//     plane row (plane_row.h):  e_i = R_i (t + R (u_i a + v_i b)) + p_i - q_g
//     jog row (jog_row.h):      f_j = p_j - p_o - L_j R_o R k
//
// The closed form (linear_model.h) is the TCP's from the touch rows alone;
// the orientation rows join in the frame stages (frame_start.h, frame_fit.h,
// frame_summary.h), where one Ceres problem holds every row.
//
// A formulation of the model (Model below: pivot_model.h, pairwise_model.h)
// says which residual terms the robust loss acts on (one per row, or one per
// pair of rows), how they reduce to a 3x3 system in t for fixed weights
// (linear_model.h), which Ceres blocks they make, and what covariance they
// give. The stages of Solve() (calibration.cc) see only that interface.
#ifndef TCPCAL_SOLVER_INTERNAL_MODEL_H_
#define TCPCAL_SOLVER_INTERNAL_MODEL_H_

#include <Eigen/Core>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "solver/calibration.h"
#include "solver/internal/linear_model.h"

namespace ceres {
class LossFunction;
class Problem;
}  // namespace ceres

namespace tcpcal::internal {

enum class RowKind {
  kTool,       // e = R t + p - q_g       (t and the group's pin unknown)
  kReference,  // e = R t_ref + p - q_g   (t_ref known)
  kKnownPin,   // e = R t + p - q_known   (the pin measured)
  kAxis,       // e = R_i (t + s R k) + p - q_g          (axis_row.h)
  kPlane,      // e = R_i (t + R (u a + v b)) + p - q_g  (plane_row.h)
  kJog         // f = p - p_o - L R_o R k                (jog_row.h)
};

// Whether a row kind teaches the orientation (and so needs the rotation).
inline bool IsOrientationRow(RowKind kind) {
  return kind == RowKind::kAxis || kind == RowKind::kPlane ||
         kind == RowKind::kJog;
}

struct ModelRow {
  Eigen::Matrix3d rotation;  // world_from_flange
  Eigen::Vector3d position;  // flange_in_world, mm
  RowKind kind = RowKind::kTool;
  int pin = -1;  // dense pin index, -1 for kKnownPin
  // kAxis, kJog: the tool axis k (0 x, 1 y, 2 z) and its side (+1, -1).
  // kPlane: the named side's axis and sign (offset u > 0 along it) and the
  // plane's other axis (offset v, either sign).
  int tool_axis = 2;
  int axis_sign = 1;
  int other_axis = -1;
  // kJog: the row index of its group's origin pose.
  int origin_row = -1;
  // Index of the row's first offset in Estimate::offsets (-1: none).
  int offset = -1;
};

// The poses and knowns of one problem in the model's terms.
struct ModelData {
  std::vector<ModelRow> rows;  // in pose order
  int pin_count = 0;
  std::vector<int> pin_group;  // pin index -> user group id
  Eigen::Vector3d known_pin_in_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d reference_tcp = Eigen::Vector3d::Zero();
  Eigen::Matrix3d reference_covariance = Eigen::Matrix3d::Zero();
  // Prior on t: information in mm^-2 (zero when none) and its mean.
  Eigen::Matrix3d prior_information = Eigen::Matrix3d::Zero();
  Eigen::Vector3d prior_tcp = Eigen::Vector3d::Zero();

  // Stage 2: whether any row is an orientation row, the number of row
  // offsets, and a prior on the rotation (information rad^-2 per axis about
  // the tool's axes, 0 when none).
  bool has_frame = false;
  int offset_count = 0;
  Eigen::Matrix3d prior_rotation = Eigen::Matrix3d::Identity();
  double prior_rotation_information = 0.0;
  bool free_spin = false;

  bool has_prior() const { return !prior_information.isZero(0.0); }
  // Number of unknowns the touch residuals determine (t and the pins).
  int unknowns() const { return 3 + 3 * pin_count; }
};

// Where Refine keeps the Ceres parameter blocks of an estimate.
struct ParameterBlocks {
  double* tcp_in_flange = nullptr;                              // 3 numbers
  std::vector<std::array<double, 3>>* pins_in_world = nullptr;  // per pin
  // Stage 2: the tool rotation as a unit quaternion (w, x, y, z) on the
  // right-perturbation manifold (rotation_manifold.h), the rows' offsets,
  // and the scale jog residuals are multiplied by (sigma_touch / sigma_jog,
  // so that the loss sees them in touch units).
  double* tool_rotation = nullptr;
  double* offsets = nullptr;
  double jog_weight = 1.0;
};

// A formulation of the model: its residual terms and what the stages need
// of them. Weights are per term; an empty weight vector means all 1.
class Model {
 public:
  explicit Model(ModelData data) : data_(std::move(data)) {}
  virtual ~Model() = default;
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const ModelData& data() const { return data_; }

  // The residual terms the loss acts on, and the scale of a term's norm
  // relative to a row's tip miss (the loss scale is multiplied by it).
  virtual int TermCount() const = 0;
  virtual double TermScaleRatio() const = 0;
  // Each term's norm at the TCP into *norms, given the rows' tip-miss
  // norms at the same estimate (ResidualNorms).
  virtual void TermNorms(const Eigen::Vector3d& tcp,
                         const std::vector<double>& row_norms,
                         std::vector<double>* norms) const = 0;
  // Per term: whether it uses a row left out of the fit.
  virtual void ExcludedTerms(const std::vector<bool>& excluded_rows,
                             std::vector<bool>* excluded_terms) const = 0;

  // The weighted least-squares system reduced onto t (linear_model.h).
  virtual void BuildReducedSystem(const std::vector<double>& weights,
                                  ReducedSystem* system) const = 0;
  // The weight behind the information, for the observability analysis: a
  // perfectly spread set of this weight has information scale * I.
  virtual double InformationScale(const std::vector<double>& weights) const = 0;
  // The pins at the TCP, for the weights the system was built with.
  virtual void PinsAt(const ReducedSystem& system, const Eigen::Vector3d& tcp,
                      std::vector<Eigen::Vector3d>* pins) const = 0;
  // Where the pins are not unknowns of the formulation, re-estimates them
  // at the TCP from the inlier rows and returns true; returns false, leaving
  // *pins, where the fit estimates them.
  virtual bool PinsFromInliers(const Eigen::Vector3d& tcp,
                               const std::vector<bool>& outlier,
                               std::vector<Eigen::Vector3d>* pins) const = 0;

  // One Ceres residual block per term that uses no excluded row, under the
  // loss (not owned by the problem).
  virtual void AddResidualBlocks(const std::vector<bool>& excluded_rows,
                                 ceres::LossFunction* loss,
                                 const ParameterBlocks& parameters,
                                 ceres::Problem* problem) const = 0;

  // Covariance of t for the estimator with these fixed weights: touch noise
  // sigma per axis on every row, the prior weighed with sigma_prior (as
  // SolveTcp did), plus the reference TCP's own uncertainty if any.
  virtual Eigen::Matrix3d TcpCovariance(const ReducedSystem& system,
                                        const std::vector<double>& weights,
                                        double sigma_mm,
                                        double sigma_prior_mm) const = 0;
  // Covariance of one pin (zero where the formulation has none).
  virtual Eigen::Matrix3d PinCovariance(const ReducedSystem& system, int pin,
                                        const Eigen::Matrix3d& tcp_covariance,
                                        double sigma_mm) const = 0;

  // The same formulation over one pin's inlier rows alone (repetitions.h),
  // or null when the formulation gives no per-group estimates.
  virtual std::unique_ptr<Model> GroupAlone(
      int pin, const std::vector<bool>& outlier) const = 0;

  // Convenience: the reduced system into a new object.
  ReducedSystem ReducedSystemAt(const std::vector<double>& weights) const {
    ReducedSystem system;
    BuildReducedSystem(weights, &system);
    return system;
  }

 private:
  const ModelData data_;
};

// The model of a problem whose poses are valid (finite, rotations): the
// knowns of its method taken and checked, the rows and pins laid out, the
// formulation of the options. Returns null with *error on a problem the
// method cannot take.
std::unique_ptr<Model> MakeModel(const Problem& problem,
                                 const SolveOptions& options,
                                 std::string* error);

// The touch rows of a frame model (tool, origin and reference rows) as a
// pivot model of their own, with the same pins and prior: the closed-form
// stages start the frame from it. *rows gets each of its rows' index in the
// full model.
std::unique_ptr<Model> TouchRowsModel(const ModelData& full,
                                      std::vector<int>* rows);

// Row i's tip miss e_i (mm, world frame) at (tcp, pins).
Eigen::Vector3d RowResidual(const ModelData& data, int row,
                            const Eigen::Vector3d& tcp,
                            const std::vector<Eigen::Vector3d>& pins);

// |e_i| per row into *norms, reusing its storage.
void ResidualNorms(const ModelData& data, const Eigen::Vector3d& tcp,
                   const std::vector<Eigen::Vector3d>& pins,
                   std::vector<double>* norms);

}  // namespace tcpcal::internal

#endif  // TCPCAL_SOLVER_INTERNAL_MODEL_H_
