#include "solver/internal/pivot_model.h"

#include <ceres/problem.h>

#include "solver/internal/axis_row.h"
#include "solver/internal/base_tool.h"
#include "solver/internal/direct_input.h"
#include "solver/internal/jog_row.h"
#include "solver/internal/plane_row.h"

namespace tcpcal::internal {
namespace {

double WeightAt(const std::vector<double>& weights, size_t i) {
  return weights.empty() ? 1.0 : weights[i];
}

}  // namespace

void PivotModel::TermNorms(const Eigen::Vector3d& /*tcp*/,
                           const std::vector<double>& row_norms,
                           std::vector<double>* norms) const {
  *norms = row_norms;
}

void PivotModel::ExcludedTerms(const std::vector<bool>& excluded_rows,
                               std::vector<bool>* excluded_terms) const {
  *excluded_terms = excluded_rows;
}

void PivotModel::BuildReducedSystem(const std::vector<double>& weights,
                                    ReducedSystem* out) const {
  const ModelData& d = data();
  ReducedSystem& system = *out;
  system.information.setZero();
  system.rhs.setZero();
  const int pins = d.pin_count;
  system.pin_weight.assign(pins, 0.0);
  system.pin_rotation_sum.assign(pins, Eigen::Matrix3d::Zero());
  system.pin_offset_sum.assign(pins, Eigen::Vector3d::Zero());
  system.pin_reference_rotation_sum.assign(pins, Eigen::Matrix3d::Zero());
  double tcp_weight = 0.0;
  for (size_t i = 0; i < d.rows.size(); ++i) {
    const ModelRow& row = d.rows[i];
    const double w = WeightAt(weights, i);
    switch (row.kind) {
      case RowKind::kTool:
        AddToolRow(row, w, &tcp_weight, &system);
        break;
      case RowKind::kReference:
        AddReferenceRow(row, w, d.reference_tcp, &system);
        break;
      case RowKind::kKnownPin:
        AddKnownPinRow(row, w, d.known_pin_in_world, &tcp_weight, &system);
        break;
      case RowKind::kAxis:
      case RowKind::kPlane:
      case RowKind::kJog:
        break;  // Not in the closed form (TouchRowsModel).
    }
  }
  // Eliminate the pins: the Schur complement.
  system.information = tcp_weight * Eigen::Matrix3d::Identity();
  for (int g = 0; g < pins; ++g) {
    const double w = system.pin_weight[g];
    if (w <= 0.0) continue;
    const Eigen::Matrix3d& s = system.pin_rotation_sum[g];
    system.information.noalias() -= s.transpose() * s / w;
    system.rhs.noalias() += s.transpose() * system.pin_offset_sum[g] / w;
  }
  // Symmetrise against rounding.
  system.information =
      0.5 * (system.information + system.information.transpose()).eval();
}

// Every row that involves t counts once.
double PivotModel::InformationScale(const std::vector<double>& weights) const {
  const std::vector<ModelRow>& rows = data().rows;
  double total = 0.0;
  for (size_t i = 0; i < rows.size(); ++i) {
    if (rows[i].kind != RowKind::kReference &&
        !IsOrientationRow(rows[i].kind)) {
      total += weights.empty() ? 1.0 : weights[i];
    }
  }
  return total;
}

void PivotModel::PinsAt(const ReducedSystem& system, const Eigen::Vector3d& tcp,
                        std::vector<Eigen::Vector3d>* out) const {
  const int pin_count = data().pin_count;
  std::vector<Eigen::Vector3d>& pins = *out;
  pins.assign(pin_count, Eigen::Vector3d::Zero());
  for (int g = 0; g < pin_count; ++g) {
    const double w = system.pin_weight[g];
    if (w > 0.0) {
      pins[g] =
          (system.pin_rotation_sum[g] * tcp + system.pin_offset_sum[g]) / w;
    }
  }
}

bool PivotModel::PinsFromInliers(const Eigen::Vector3d& /*tcp*/,
                                 const std::vector<bool>& /*outlier*/,
                                 std::vector<Eigen::Vector3d>* /*pins*/) const {
  return false;  // The pins are the fit's.
}

void PivotModel::AddResidualBlocks(const std::vector<bool>& excluded_rows,
                                   ceres::LossFunction* loss,
                                   const ParameterBlocks& parameters,
                                   ceres::Problem* problem) const {
  const ModelData& d = data();
  double* t = parameters.tcp_in_flange;
  std::vector<std::array<double, 3>>& q = *parameters.pins_in_world;
  for (size_t i = 0; i < d.rows.size(); ++i) {
    if (excluded_rows[i]) continue;
    const ModelRow& row = d.rows[i];
    switch (row.kind) {
      case RowKind::kTool:
        problem->AddResidualBlock(
            PivotResidual::Create(row.rotation, row.position), loss, t,
            q[row.pin].data());
        break;
      case RowKind::kReference:
        problem->AddResidualBlock(
            ReferencePoseResidual::Create(row.rotation, row.position,
                                          d.reference_tcp),
            loss, q[row.pin].data());
        break;
      case RowKind::kKnownPin:
        problem->AddResidualBlock(
            KnownPinResidual::Create(row.rotation, row.position,
                                     d.known_pin_in_world),
            loss, t);
        break;
      case RowKind::kAxis:
        problem->AddResidualBlock(
            AxisResidual::Create(row.rotation, row.position,
                                 SignedAxis(row.tool_axis, row.axis_sign)),
            loss, t, q[row.pin].data(), parameters.tool_rotation,
            parameters.offsets + row.offset);
        break;
      case RowKind::kPlane:
        problem->AddResidualBlock(
            PlaneResidual::Create(row.rotation, row.position,
                                  SignedAxis(row.tool_axis, row.axis_sign),
                                  SignedAxis(row.other_axis, 1)),
            loss, t, q[row.pin].data(), parameters.tool_rotation,
            parameters.offsets + row.offset);
        break;
      case RowKind::kJog: {
        const ModelRow& origin = d.rows[row.origin_row];
        problem->AddResidualBlock(
            JogResidual::Create(origin.rotation, origin.position, row.position,
                                SignedAxis(row.tool_axis, row.axis_sign),
                                parameters.jog_weight),
            loss, parameters.tool_rotation, parameters.offsets + row.offset);
        break;
      }
    }
  }
}

Eigen::Matrix3d PivotModel::TcpCovariance(const ReducedSystem& system,
                                          const std::vector<double>& weights,
                                          double sigma_mm,
                                          double sigma_prior_mm) const {
  const ModelData& d = data();
  const Eigen::Matrix3d h_inverse =
      InverseTotalInformation(d, system, sigma_prior_mm);
  // B = sum_i w_i^2 K_i^T K_i.
  Eigen::Matrix3d b = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Matrix3d> mean_rotation(d.pin_count,
                                             Eigen::Matrix3d::Zero());
  for (int g = 0; g < d.pin_count; ++g) {
    if (system.pin_weight[g] > 0.0) {
      mean_rotation[g] = system.pin_rotation_sum[g] / system.pin_weight[g];
    }
  }
  for (size_t i = 0; i < d.rows.size(); ++i) {
    const ModelRow& row = d.rows[i];
    const double w = WeightAt(weights, i);
    if (w == 0.0) continue;
    Eigen::Matrix3d k = Eigen::Matrix3d::Zero();
    switch (row.kind) {
      case RowKind::kTool:
        k = row.rotation - mean_rotation[row.pin];
        break;
      case RowKind::kReference:
        k = ReferenceRowSensitivity(mean_rotation[row.pin]);
        break;
      case RowKind::kKnownPin:
        k = KnownPinRowSensitivity(row);
        break;
      case RowKind::kAxis:
      case RowKind::kPlane:
      case RowKind::kJog:
        break;  // Not in the closed form (TouchRowsModel).
    }
    b.noalias() += w * w * k.transpose() * k;
  }
  Eigen::Matrix3d covariance =
      SandwichCovariance(d, h_inverse, b, sigma_mm, sigma_prior_mm);
  if (!d.reference_covariance.isZero(0.0)) {
    AddReferenceTcpCovariance(d, system, h_inverse, &covariance);
  }
  return 0.5 * (covariance + covariance.transpose());
}

Eigen::Matrix3d PivotModel::PinCovariance(const ReducedSystem& system, int pin,
                                          const Eigen::Matrix3d& tcp_covariance,
                                          double sigma_mm) const {
  if (pin >= static_cast<int>(system.pin_weight.size()) ||
      system.pin_weight[pin] <= 0.0) {
    return Eigen::Matrix3d::Zero();
  }
  const double w = system.pin_weight[pin];
  const Eigen::Matrix3d a = system.pin_rotation_sum[pin] / w;
  return sigma_mm * sigma_mm / w * Eigen::Matrix3d::Identity() +
         a * tcp_covariance * a.transpose();
}

// The group's tool and reference rows that are inliers, with its pin; the
// reference TCP's value but not its covariance, no prior.
std::unique_ptr<Model> PivotModel::GroupAlone(
    int pin, const std::vector<bool>& outlier) const {
  const ModelData& d = data();
  ModelData group;
  group.reference_tcp = d.reference_tcp;
  group.pin_count = 1;
  group.pin_group = {d.pin_group[pin]};
  for (size_t i = 0; i < d.rows.size(); ++i) {
    if (d.rows[i].pin == pin && !outlier[i]) {
      ModelRow row = d.rows[i];
      row.pin = 0;
      group.rows.push_back(row);
    }
  }
  return std::make_unique<PivotModel>(std::move(group));
}

}  // namespace tcpcal::internal
