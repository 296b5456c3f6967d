#include "fingertrack/fusion/glove_angles.h"

#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"

namespace fingertrack::fusion {

GloveAngleSolver::GloveAngleSolver(const hand::HandModel& model, std::vector<Eigen::Quaterniond> R_BS)
    : model_(model), R_BS_(std::move(R_BS)) {
  FT_ASSERT(int(R_BS_.size()) == model.num_sensors(), "one mounting per sensor expected");
  std::vector<int> bone_sensor(size_t(model.num_bones()), -1);
  for (int s = model.num_sensors() - 1; s >= 0; --s) bone_sensor[size_t(model.sensors()[size_t(s)].bone)] = s;
  for (int b = 0; b < model.num_bones(); ++b) {
    const hand::BoneSpec& bone = model.bones()[size_t(b)];
    if (bone.num_dofs == 0 || bone_sensor[size_t(b)] < 0) continue;
    Item it;
    it.bone = b;
    it.first_dof = bone.first_dof;
    it.num_dofs = bone.num_dofs;
    for (int d = 0; d < bone.num_dofs; ++d) it.axes[d] = model.dofs()[size_t(bone.first_dof + d)].axis;
    it.sensor = bone_sensor[size_t(b)];
    // Rest rotations from the sensored ancestor down to this bone (intermediate bones
    // without sensors are taken at rest).
    Eigen::Matrix3d R = bone.R_PB_rest.normalized().toRotationMatrix();
    int a = bone.parent;
    while (a >= 0 && bone_sensor[size_t(a)] < 0) {
      R = model.bones()[size_t(a)].R_PB_rest.normalized().toRotationMatrix() * R;
      a = model.bones()[size_t(a)].parent;
    }
    if (a < 0) continue;
    it.ancestor_sensor = bone_sensor[size_t(a)];
    it.R_rest_chain = R;
    items_.push_back(it);
  }
}

void GloveAngleSolver::decompose(const Eigen::Matrix3d& R, const int* axes, int n, double* q) {
  if (n == 1) {
    const Eigen::Quaterniond qr(R);
    double a = 2.0 * std::atan2(qr.vec()[axes[0]], qr.w());
    if (a > core::kPi) a -= 2 * core::kPi;
    if (a <= -core::kPi) a += 2 * core::kPi;
    q[0] = a;
    return;
  }
  int third = 3 - axes[0] - axes[1];
  if (n == 3) third = axes[2];
  if (axes[0] != axes[1] && axes[0] != third && axes[1] != third) {
    const Eigen::Vector3d e = core::matrix_to_euler(R, core::euler_order_from_axes(axes[0], axes[1], third));
    for (int i = 0; i < n; ++i) q[i] = e[i];
    return;
  }
  // Repeated axes (unusual configs): Gauss-Newton on log(R(q)^T R), from zero.
  for (int i = 0; i < n; ++i) q[i] = 0.0;
  for (int iter = 0; iter < 20; ++iter) {
    Eigen::Matrix3d Rq = Eigen::Matrix3d::Identity();
    Eigen::Matrix<double, 3, 3> Jm = Eigen::Matrix3d::Zero();
    for (int i = 0; i < n; ++i) {
      Jm.col(i) = Rq.col(axes[i]);  // world axis of dof i (in the bone's parent frame)
      Rq = Rq * core::axis_rotation(axes[i], q[i]);
    }
    const Eigen::Vector3d err = core::log_so3(R * Rq.transpose());
    const Eigen::MatrixXd J = Jm.leftCols(n);
    const Eigen::VectorXd dq = (J.transpose() * J + 1e-9 * Eigen::MatrixXd::Identity(n, n))
                                   .ldlt().solve(J.transpose() * err);
    for (int i = 0; i < n; ++i) q[i] += dq[i];
    if (dq.norm() < 1e-12) break;
  }
}

void GloveAngleSolver::solve(const double* q_WS, double* angles) const {
  for (int k = 0; k < model_.num_dofs(); ++k) angles[k] = 0.0;
  for (const Item& it : items_) {
    const Eigen::Quaterniond R_Wa =
        core::quat_from_wxyz(q_WS + 4 * it.ancestor_sensor).normalized() * R_BS_[size_t(it.ancestor_sensor)].conjugate();
    const Eigen::Quaterniond R_Wb =
        core::quat_from_wxyz(q_WS + 4 * it.sensor).normalized() * R_BS_[size_t(it.sensor)].conjugate();
    const Eigen::Matrix3d R_dofs =
        it.R_rest_chain.transpose() * (R_Wa.conjugate() * R_Wb).toRotationMatrix();
    decompose(R_dofs, it.axes, it.num_dofs, angles + it.first_dof);
  }
}

}  // namespace fingertrack::fusion
