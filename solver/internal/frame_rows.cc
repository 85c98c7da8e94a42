#include "solver/internal/frame_rows.h"

#include "solver/internal/axis_row.h"
#include "solver/internal/jog_row.h"
#include "solver/internal/plane_row.h"

namespace tcpcal::internal {

void FrameRowJacobian(const ModelData& data, int i, const Estimate& estimate,
                      RowJacobian* out) {
  const ModelRow& row = data.rows[i];
  *out = RowJacobian();
  switch (row.kind) {
    case RowKind::kTool:
      out->residual = row.rotation * estimate.tcp_in_flange + row.position -
                      estimate.pins_in_world[row.pin];
      out->d_tcp = row.rotation;
      out->d_pin = -Eigen::Matrix3d::Identity();
      break;
    case RowKind::kReference:
      out->residual = row.rotation * data.reference_tcp + row.position -
                      estimate.pins_in_world[row.pin];
      out->d_pin = -Eigen::Matrix3d::Identity();
      break;
    case RowKind::kKnownPin:
      out->residual = row.rotation * estimate.tcp_in_flange + row.position -
                      data.known_pin_in_world;
      out->d_tcp = row.rotation;
      break;
    case RowKind::kAxis:
      AxisRowJacobian(row, estimate, out);
      break;
    case RowKind::kPlane:
      PlaneRowJacobian(row, estimate, out);
      break;
    case RowKind::kJog:
      JogRowJacobian(row, data.rows[row.origin_row], estimate, out);
      break;
  }
}

void FrameNorms(const ModelData& data, const Estimate& estimate,
                std::vector<double>* norms) {
  norms->resize(data.rows.size());
  RowJacobian rj;
  for (size_t i = 0; i < data.rows.size(); ++i) {
    FrameRowJacobian(data, static_cast<int>(i), estimate, &rj);
    (*norms)[i] = rj.residual.norm();
  }
}

void DenseRowJacobian(const ModelData& data, const FrameLayout& layout, int i,
                      const RowJacobian& rj, Eigen::MatrixXd* j) {
  const ModelRow& row = data.rows[i];
  j->setZero(3, layout.size());
  j->block<3, 3>(0, 0) = rj.d_tcp;
  if (row.pin >= 0) j->block<3, 3>(0, layout.pin(row.pin)) = rj.d_pin;
  j->block<3, 3>(0, layout.rotation()) = rj.d_rotation;
  for (int k = 0; k < rj.offset_count; ++k) {
    j->col(layout.offset(row.offset + k)) = rj.d_offsets.col(k);
  }
}

}  // namespace tcpcal::internal
