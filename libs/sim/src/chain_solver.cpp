#include "chain_solver.h"

#include <Eigen/Dense>
#include <algorithm>

#include "fingertrack/core/rotation.h"

namespace fingertrack::sim::detail {
namespace {

// Regularization of every chain DoF toward 0 (radians): decides only DoFs the geometry
// leaves free (a straight finger's twist); biases the others by ~1e-6 relative.
constexpr double kRegularization = 1e-3;

Eigen::Matrix3d dof_rotation(const hand::HandModel& m, const hand::BoneSpec& b, const double* q) {
  Eigen::Matrix3d R = b.R_PB_rest.toRotationMatrix();
  for (int i = 0; i < b.num_dofs; ++i) R = R * core::axis_rotation(m.dofs()[size_t(b.first_dof + i)].axis, q[i]);
  return R;
}

// Residuals: model segment direction minus source segment direction, then regularization.
void residuals(const hand::HandModel& m, const Chain& c, const double* q, const std::vector<Eigen::Vector3d>& target,
               std::vector<Eigen::Vector3d>* scratch, Eigen::VectorXd* r) {
  chain_positions(m, c, q, scratch);
  const size_t S = c.segments.size(), n = c.dofs.size();
  r->resize(Eigen::Index(3 * S + n));
  for (size_t s = 0; s < S; ++s) {
    const auto [a, b] = c.segments[s];
    const Eigen::Vector3d d = ((*scratch)[size_t(b)] - (*scratch)[size_t(a)]).normalized();
    r->segment<3>(Eigen::Index(3 * s)) = d - target[s];
  }
  for (size_t i = 0; i < n; ++i) (*r)[Eigen::Index(3 * S + i)] = kRegularization * q[i];
}

}  // namespace

void chain_positions(const hand::HandModel& m, const Chain& c, const double* q, std::vector<Eigen::Vector3d>* p) {
  Eigen::Isometry3d X = c.X_H_base;
  int k = 0;
  p->resize(c.bones.size());
  for (size_t i = 0; i < c.bones.size(); ++i) {
    const hand::BoneSpec& b = m.bones()[size_t(c.bones[i])];
    X.translate(b.offset_P);
    (*p)[i] = X.translation();
    X.linear() = X.linear() * dof_rotation(m, b, q + k);
    k += b.num_dofs;
  }
}

// Few DoFs: a dense numeric Jacobian is enough.
void solve_chain(const hand::HandModel& m, const Chain& c, const std::vector<Eigen::Vector3d>& target, double* q) {
  const int n = int(c.dofs.size());
  std::vector<Eigen::Vector3d> scratch;
  Eigen::VectorXd r, r1;
  residuals(m, c, q, target, &scratch, &r);
  double cost = r.squaredNorm(), mu = 1e-4;
  Eigen::MatrixXd Jm(r.size(), n);
  std::vector<double> qt(q, q + n);
  for (int it = 0; it < 50; ++it) {
    constexpr double h = 1e-7;
    for (int i = 0; i < n; ++i) {
      qt.assign(q, q + n);
      qt[size_t(i)] += h;
      residuals(m, c, qt.data(), target, &scratch, &r1);
      Jm.col(i) = (r1 - r) / h;
    }
    const Eigen::MatrixXd A = Jm.transpose() * Jm;
    const Eigen::VectorXd g = Jm.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 10 && !improved; ++tries) {
      Eigen::MatrixXd Ad = A;
      Ad.diagonal().array() += mu * (1.0 + A.diagonal().array());
      const Eigen::VectorXd step = -Ad.ldlt().solve(g);
      for (int i = 0; i < n; ++i) qt[size_t(i)] = q[i] + step[i];
      residuals(m, c, qt.data(), target, &scratch, &r1);
      const double c1 = r1.squaredNorm();
      if (c1 < cost) {
        improved = true;
        std::copy(qt.begin(), qt.end(), q);
        const bool done = step.norm() < 1e-10 || cost - c1 < 1e-20;
        cost = c1;
        r = r1;
        mu = std::max(mu * 0.3, 1e-9);
        if (done) return;
      } else {
        mu *= 10.0;
      }
    }
    if (!improved) return;
  }
}

}  // namespace fingertrack::sim::detail
