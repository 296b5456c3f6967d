#include "fast_cost.h"

#include <cmath>

namespace fingertrack::fusion::detail {
namespace {

constexpr int kMaxDofs = 3 * 12;  // a chain of at most 12 bones with 3 DoFs each

Eigen::Matrix3d quat_to_matrix(const double* q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return Eigen::Quaterniond(q[0] / n, q[1] / n, q[2] / n, q[3] / n).toRotationMatrix();
}

// d(world angular velocity) / d(q ambient) for a unit quaternion (w, u): 3 x 4.
Eigen::Matrix<double, 3, 4> omega_jacobian(const double* q) {
  const double n = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  const double w = q[0] / n;
  const Eigen::Vector3d u(q[1] / n, q[2] / n, q[3] / n);
  Eigen::Matrix<double, 3, 4> W;
  W.col(0) = -2.0 * u;
  Eigen::Matrix3d S;
  S << 0, -u.z(), u.y(), u.z(), 0, -u.x(), -u.y(), u.x(), 0;
  W.rightCols<3>() = 2.0 * (w * Eigen::Matrix3d::Identity() + S);
  return W;
}

// World axes and origins of every DoF on the chain, and the end frame.
struct ChainWalk {
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  Eigen::Vector3d axis[kMaxDofs];
  Eigen::Vector3d origin[kMaxDofs];
  int n = 0;
};

void walk(const Chain& c, const Eigen::Matrix3d& R_WH, const Eigen::Vector3d& p_WH,
          double const* const* blocks, ChainWalk* w) {
  Eigen::Matrix3d R = R_WH;
  Eigen::Vector3d p = p_WH;
  w->n = 0;
  for (const ChainLink& l : c.links) {
    p += R * l.offset;
    if (!l.rest_identity) R = R * l.R_rest;
    for (int d = 0; d < l.num_dofs; ++d) {
      const int a = l.axes[size_t(d)];
      w->axis[w->n] = R.col(a);
      w->origin[w->n] = p;
      ++w->n;
      const double q = blocks[l.angle_block][d];
      const double cq = std::cos(q), sq = std::sin(q);
      const int i = (a + 1) % 3, j = (a + 2) % 3;
      const Eigen::Vector3d ci = R.col(i), cj = R.col(j);
      R.col(i) = cq * ci + sq * cj;
      R.col(j) = cq * cj - sq * ci;
    }
  }
  w->R = R;
  w->p = p;
}

}  // namespace

FastMarkerCost::FastMarkerCost(Chain chain, const Eigen::Vector3d& p_BM, const double* observed,
                               const uint8_t* visible, double inv_sigma)
    : chain_(std::move(chain)), p_BM_(p_BM), observed_(observed), visible_(visible),
      inv_sigma_(inv_sigma) {
  auto* sizes = mutable_parameter_block_sizes();
  sizes->push_back(3);
  sizes->push_back(4);
  int dofs = 0;
  add_angle_blocks(&chain_, 2, sizes, &dofs);
  FT_ASSERT(dofs <= kMaxDofs, "chain with ", dofs, " DoFs exceeds ", kMaxDofs);
  set_num_residuals(3);
}

bool FastMarkerCost::Evaluate(double const* const* p, double* r, double** J) const {
  const auto& sizes = parameter_block_sizes();
  if (visible_ && !*visible_) {
    r[0] = r[1] = r[2] = 0.0;
    if (J)
      for (size_t b = 0; b < sizes.size(); ++b)
        if (J[b]) std::fill(J[b], J[b] + 3 * sizes[b], 0.0);
    return true;
  }
  const Eigen::Matrix3d R_WH = quat_to_matrix(p[1]);
  const Eigen::Vector3d t(p[0][0], p[0][1], p[0][2]);
  ChainWalk w;
  walk(chain_, R_WH, t, p, &w);
  const Eigen::Vector3d m = w.p + w.R * p_BM_;
  for (int i = 0; i < 3; ++i) r[i] = (m[i] - observed_[i]) * inv_sigma_;
  if (!J) return true;
  const double s = inv_sigma_;
  if (J[0]) {
    Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Jt(J[0]);
    Jt = s * Eigen::Matrix3d::Identity();
  }
  if (J[1]) {
    // dm = omega x (m - t) = -[m - t]x omega.
    const Eigen::Vector3d d = m - t;
    Eigen::Matrix3d Sx;
    Sx << 0, d.z(), -d.y(), -d.z(), 0, d.x(), d.y(), -d.x(), 0;  // -[d]x
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> Jq(J[1]);
    Jq = s * Sx * omega_jacobian(p[1]);
  }
  int k = 0;
  for (const ChainLink& l : chain_.links) {
    if (l.num_dofs == 0) continue;
    double* Jb = J[l.angle_block];
    for (int d = 0; d < l.num_dofs; ++d, ++k) {
      if (!Jb) continue;
      const Eigen::Vector3d col = s * w.axis[k].cross(m - w.origin[k]);
      for (int i = 0; i < 3; ++i) Jb[i * l.num_dofs + d] = col[i];
    }
  }
  return true;
}

FastSensorCost::FastSensorCost(Chain chain, const Eigen::Quaterniond& R_BS, int up_axis,
                               const double* observed_wxyz, double inv_sigma)
    : chain_(std::move(chain)), R_BS_(R_BS.normalized().toRotationMatrix()), up_axis_(up_axis),
      observed_(observed_wxyz), inv_sigma_(inv_sigma) {
  auto* sizes = mutable_parameter_block_sizes();
  sizes->push_back(4);
  int dofs = 0;
  int idx = add_angle_blocks(&chain_, 1, sizes, &dofs);
  FT_ASSERT(dofs <= kMaxDofs, "chain with ", dofs, " DoFs exceeds ", kMaxDofs);
  first_heading_block_ = idx;
  sizes->push_back(1);
  sizes->push_back(1);
  set_num_residuals(3);
  refresh();
}

void FastSensorCost::refresh() {
  Q_ = R_BS_ * core::quat_from_wxyz(observed_).normalized().toRotationMatrix().transpose();
}

bool FastSensorCost::Evaluate(double const* const* p, double* r, double** J) const {
  const Eigen::Matrix3d R_WH = quat_to_matrix(p[0]);
  ChainWalk w;
  walk(chain_, R_WH, Eigen::Vector3d::Zero(), p, &w);
  const double h = p[first_heading_block_][0] + p[first_heading_block_ + 1][0];
  const Eigen::Matrix3d A = Q_ * core::axis_rotation(up_axis_, h);
  const Eigen::Matrix3d E = A * w.R;
  const double s = 0.5 * inv_sigma_;
  r[0] = (E(2, 1) - E(1, 2)) * s;
  r[1] = (E(0, 2) - E(2, 0)) * s;
  r[2] = (E(1, 0) - E(0, 1)) * s;
  if (!J) return true;
  // L: d r / d(world rotation of the bone), L(:, k) = vee_asym(A [e_k]x B) / sigma.
  Eigen::Matrix3d L;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
    Eigen::Matrix3d eB;  // [e_k]x B
    for (int c = 0; c < 3; ++c) eB.col(c) = e.cross(w.R.col(c));
    const Eigen::Matrix3d D = A * eB;
    L(0, k) = (D(2, 1) - D(1, 2)) * s;
    L(1, k) = (D(0, 2) - D(2, 0)) * s;
    L(2, k) = (D(1, 0) - D(0, 1)) * s;
  }
  if (J[0]) {
    Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> Jq(J[0]);
    Jq = L * omega_jacobian(p[0]);
  }
  int k = 0;
  for (const ChainLink& l : chain_.links) {
    if (l.num_dofs == 0) continue;
    double* Jb = J[l.angle_block];
    for (int d = 0; d < l.num_dofs; ++d, ++k) {
      if (!Jb) continue;
      const Eigen::Vector3d col = L * w.axis[k];
      for (int i = 0; i < 3; ++i) Jb[i * l.num_dofs + d] = col[i];
    }
  }
  const Eigen::Vector3d col_h = L.col(up_axis_);  // L * e_up
  for (int b = 0; b < 2; ++b) {
    double* Jh = J[first_heading_block_ + b];
    if (Jh)
      for (int i = 0; i < 3; ++i) Jh[i] = col_h[i];
  }
  return true;
}

}  // namespace fingertrack::fusion::detail
