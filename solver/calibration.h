// The TCP calibration engine: problem in, options in, result out.
//
// Model (see DESIGN.md). Unknowns: the TCP t = tcp_in_flange and one pin
// q_g = pin_in_world per approach group g. A tool pose i of group g, recorded
// as world_from_flange = [R_i p_i], gives the tip miss
//
//     e_i = R_i t + p_i - q_g          (mm, world frame),
//
// a reference-tool pose gives e_j = R_j t_ref + p_j - q_g, and with a
// measured pin q the pin is a constant. Under isotropic Gaussian touch errors
// minimising sum rho(|e_i|^2) is maximum likelihood for rho(s) = s; robust
// losses survive mis-touches. The paper's pairwise form (A_j - A_i) r = 0 is
// the difference of two such equations of one group.
//
// Threads: Solve() may run on any number of threads at once, on different
// problems. It shares one thing between calls: the outlier thresholds for
// sigma estimated from few degrees of freedom are computed once per
// (threshold, degrees of freedom) and kept in a process-wide cache behind a
// mutex, with each thread's last answer in a thread-local copy
// (solver/internal/statistics.cc). A cached value is the one the
// computation gives, so results do not depend on which threads ran before.
#ifndef TCPCAL_SOLVER_CALIBRATION_H_
#define TCPCAL_SOLVER_CALIBRATION_H_

#include <Eigen/Core>
#include <atomic>
#include <optional>
#include <string>
#include <vector>

namespace tcpcal {

// What a pose teaches (datasets/FORMAT.md, "Tool orientation"). The
// orientation roles add the tool rotation R (flange -> tool) to the unknowns:
//
//   kTool       the TCP touches the group's pin
//   kReference  the reference tool's TCP touches it (base-tool method)
//   kOrigin     the TCP touches it, and the group's jogs start here (FANUC)
//   kAxis       a point s R k on the tool's half-axis k (s > 0) touches it
//   kPlane      a point in a tool plane, on its named side, touches it
//   kJog        the robot moved from the group's origin pose along the tool's
//               half-axis k, orientation unchanged (positioning noise only)
enum class PoseRole { kTool, kReference, kOrigin, kAxis, kPlane, kJog };

// A jog row keeps its origin's orientation; one further off than this
// (degrees) was not recorded as a jog and is refused.
inline constexpr double kJogOrientationToleranceDeg = 0.1;

// One recorded approach.
struct FlangePose {
  // world_from_flange rotation (validated: orthonormal, det +1).
  Eigen::Matrix3d world_from_flange_rotation = Eigen::Matrix3d::Identity();
  // Flange origin in the world frame, mm.
  Eigen::Vector3d flange_in_world = Eigen::Vector3d::Zero();
  // Approach group: all poses of a group touch the same pin.
  int group = 0;
  PoseRole role = PoseRole::kTool;
  // kAxis, kJog: the tool axis (0 x, 1 y, 2 z) and its side (+1 or -1).
  // kPlane: the named side's axis and sign, and the axis normal to the plane
  // (`xy+y`: tool_axis 1, axis_sign +1, plane_normal_axis 2).
  int tool_axis = 2;
  int axis_sign = 1;
  int plane_normal_axis = -1;
};

enum class Method {
  kMultiApproach,  // TCP and one pin per group estimated from the poses.
  kBaseTool,       // Reference poses with a known TCP fix the pins.
  kDirectCad,      // The TCP is given; nothing to estimate.
  kDirectMeasured  // The pin's world position is known: t = A^-1 q, averaged.
};

enum class LossType { kNone, kHuber, kCauchy, kSoftL1, kTukey };
enum class Formulation { kPivot, kPairwise };

// A TCP with an optional uncertainty.
struct TcpPrior {
  Eigen::Vector3d tcp_in_flange = Eigen::Vector3d::Zero();
  // Covariance, mm^2. Zero: no uncertainty given (a CAD value taken as is).
  Eigen::Matrix3d covariance_mm2 = Eigen::Matrix3d::Zero();
};

// A tool rotation (flange -> tool) with an optional uncertainty: the
// orientation counterpart of TcpPrior.
struct FramePrior {
  Eigen::Matrix3d tool_rotation = Eigen::Matrix3d::Identity();
  // Standard deviation per axis of the rotation error about the tool's own
  // axes, radians. 0: no uncertainty given (taken as is by kDirectCad, not a
  // prior for the other methods).
  double sigma_rad = 0.0;
};

struct Problem {
  std::vector<FlangePose> poses;
  Method method = Method::kMultiApproach;
  // kBaseTool: the reference tool's TCP, with optional covariance (zero =
  // exact).
  std::optional<TcpPrior> reference_tcp;
  // kDirectMeasured: the pin tip's measured world position, mm.
  std::optional<Eigen::Vector3d> pin_in_world;
  // kDirectCad: the given TCP. Other methods: a prior on the TCP when its
  // covariance is non-zero (ignored otherwise).
  std::optional<TcpPrior> cad_tcp;
  // The tool frame's CAD rotation: kDirectCad takes it as given, the other
  // methods use it as a prior when sigma_rad > 0.
  std::optional<FramePrior> cad_frame;
  // The tool is 5D on purpose (a torch, a nozzle): the spin about its one
  // taught axis is left to the convention without making the frame
  // UNDERDETERMINED.
  bool free_spin = false;
};

struct SolveOptions {
  Formulation formulation = Formulation::kPivot;
  // Robust loss on each pose's squared tip miss. Cauchy by default: it
  // down-weights mis-touches of any size and costs ~3% efficiency on clean
  // data.
  LossType loss = LossType::kCauchy;
  // Residual norm (mm) where the loss starts to down-weight. 0: from the
  // data, LossScaleSigmas(loss) * sigma (sigma given, or estimated robustly
  // from the initial residuals as median(|e_i|) / 1.5382, the median of a 3D
  // Gaussian miss distance being 1.5382 sigma).
  double loss_scale_mm = 0.0;
  // Touch noise per axis, mm. 0: estimated from the inlier residuals,
  // sigma^2 = sum |e_i|^2 / (3 m - n) (m inlier poses, n unknowns).
  double sigma_mm = 0.0;
  // A pose is an outlier when |e_i| > outlier_threshold_sigma * sigma for
  // sigma given. 4.03 is sqrt of the 3-dof chi-square 99.9% point: about
  // one clean pose in a thousand is flagged. With sigma estimated from d
  // degrees of freedom (3 m - n) the threshold is the one with the same
  // false-alarm probability for |e| / sigma-hat (|e|^2 / 3 sigma-hat^2
  // taken as F(3, d)): 5.69 at d = 12 (6 poses, one pin), 4.19 at d = 100,
  // 4.03 for large d.
  double outlier_threshold_sigma = 4.03;
  // A direction of the TCP is unobservable when its singular value is below
  // rank_tolerance times the largest.
  double rank_tolerance = 1e-4;
  // Warn when the largest angle between approach orientations is below this.
  double min_orientation_spread_deg = 15.0;
  // Positioning noise of jog rows per axis, mm (the robot's repeatability):
  // a jog's position miss is weighed with it, not with the touch noise.
  double jog_sigma_mm = 0.03;
  // A rotation about a tool axis whose standard deviation exceeds this is
  // not determined (near-parallel taught axes, levers too short), degrees.
  double max_rotation_stddev_deg = 1.0;
  int max_iterations = 100;
  // Stop the Ceres refinement (SOLVER_ABORT) after this many seconds; 0: no
  // limit. Lets a service honour deadlines.
  double max_solver_time_s = 0.0;
  // When set, the refinement stops as soon as *cancel becomes true and the
  // result is kFailed with message "cancelled". Not owned.
  const std::atomic<bool>* cancel = nullptr;

  // Returns false and fills *error when an option is out of range.
  bool IsValid(std::string* error) const;
};

// The default scale of a robust loss in units of sigma: 3 (Huber, Cauchy,
// soft-L1), 4.685 for Tukey's biweight (its usual tuning; it rejects what
// lies beyond, so it needs the wider scale not to cut clean touches).
double LossScaleSigmas(LossType loss);

enum class SolveStatus {
  kNotSolved,        // Solve() was not run.
  kOk,               // tcp_in_flange and its covariance are valid.
  kUnderdetermined,  // See unobservable_directions_in_flange and message.
  kInvalidInput,     // The problem is malformed; message says why.
  kFailed            // Determined, but the solver did not converge.
};

struct PinResult {
  int group = 0;
  Eigen::Vector3d pin_in_world = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance_mm2 = Eigen::Matrix3d::Zero();
};

struct GroupResult {
  int group = 0;
  int pose_count = 0;
  bool observable = false;
  Eigen::Vector3d tcp_in_flange = Eigen::Vector3d::Zero();
};

// The tool frame's orientation (stage 2), present when the problem has
// orientation rows or a CAD frame.
struct ToolFrameResult {
  // kOk: tool_rotation and its covariance are valid. kUnderdetermined: the
  // rotation about unobservable_axes_in_tool is fixed by the convention (the
  // rotation closest to the flange's: the minimal one taking the flange's
  // axis onto the taught one), the rest is estimated. Other values: see
  // message; tool_rotation is not valid.
  SolveStatus status = SolveStatus::kNotSolved;
  std::string message = "Solve was not called";
  // flange -> tool: its columns are the tool axes in the flange frame.
  Eigen::Matrix3d tool_rotation = Eigen::Matrix3d::Identity();
  // Covariance of the rotation error d (R_est = R_true Exp(d), d about the
  // tool's own axes), rad^2; and of (TCP, d) together (mm, rad).
  Eigen::Matrix3d rotation_covariance_rad2 = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  bool has_covariance = false;
  // sqrt of rotation_covariance_rad2's diagonal, degrees.
  Eigen::Vector3d rotation_stddev_deg = Eigen::Vector3d::Zero();
  // Unit vectors in the tool frame about which the rotation is not
  // determined (one taught axis: the spin about it).
  std::vector<Eigen::Vector3d> unobservable_axes_in_tool;
  // Positioning noise the jog rows were weighed with, mm (0: no jog rows).
  double jog_sigma_mm = 0.0;
};

struct SolveResult {
  SolveStatus status = SolveStatus::kNotSolved;
  std::string message = "Solve was not called";
  std::vector<std::string> warnings;
  Method method = Method::kMultiApproach;
  Formulation formulation = Formulation::kPivot;

  // Valid when status is kOk.
  Eigen::Vector3d tcp_in_flange = Eigen::Vector3d::Zero();
  // Covariance of tcp_in_flange, mm^2; has_covariance is false when it
  // cannot be scaled (no redundancy and no sigma given).
  Eigen::Matrix3d tcp_covariance_mm2 = Eigen::Matrix3d::Zero();
  bool has_covariance = false;
  std::vector<PinResult> pins;

  // Unit vectors in the flange frame along which the TCP is not determined.
  std::vector<Eigen::Vector3d> unobservable_directions_in_flange;
  // Singular values of the TCP information, largest first, in sqrt(poses)
  // units (a pure rotation spread; independent of sigma), and their ratio.
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();
  double condition_number = 0.0;
  double max_orientation_spread_deg = 0.0;

  // Per pose, in input order: the 3D tip miss |e_i| (mm; a jog row's
  // position miss |f_j|) and outlier flag.
  std::vector<double> residual_mm;
  std::vector<bool> is_outlier;
  std::vector<int> outliers;
  // Over the inlier touches (jog rows left out): sqrt(mean |e_i|^2), mean
  // |e_i| and max |e_i|, mm.
  double rms_residual_mm = 0.0;
  double mean_residual_mm = 0.0;
  double max_residual_mm = 0.0;
  int inlier_count = 0;

  // Touch noise per axis behind the covariance and the outlier rule, mm.
  double sigma_mm = 0.0;
  bool sigma_estimated = false;
  LossType loss = LossType::kNone;
  double loss_scale_mm = 0.0;
  int iterations = 0;

  // Stage 2, when the problem has orientation rows or a CAD frame.
  std::optional<ToolFrameResult> tool_frame;

  // Each group solved alone (only when there are several groups).
  std::vector<GroupResult> group_results;
  // RMS distance of the observable groups' TCPs from their mean, mm.
  double group_spread_mm = 0.0;
};

// Solves one problem. Never throws; bad input is reported in the result.
SolveResult Solve(const Problem& problem, const SolveOptions& options);

const char* ToString(SolveStatus status);
const char* ToString(LossType loss);
const char* ToString(Method method);
const char* ToString(Formulation formulation);
// The role as the approach log writes it ("tool", "axis-x", "xy+y", ...).
std::string RoleName(const FlangePose& pose);

}  // namespace tcpcal

#endif  // TCPCAL_SOLVER_CALIBRATION_H_
