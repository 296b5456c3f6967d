#pragma once
// Helpers for the cost-function tests: evaluate a ceres::CostFunction, differentiate it
// numerically, and project quaternion blocks onto the QuaternionManifold tangent space.
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <vector>

namespace fingertrack::fusion::testing_util {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Evaluation {
  Eigen::VectorXd r;
  std::vector<RowMatrix> J;  // per block, residuals x block size
};

inline Evaluation evaluate(const ceres::CostFunction& cost, const std::vector<std::vector<double>>& blocks,
                           bool jacobians = true) {
  Evaluation e;
  const int nr = cost.num_residuals();
  e.r.resize(nr);
  std::vector<const double*> p;
  std::vector<double*> jp;
  for (size_t b = 0; b < blocks.size(); ++b) {
    p.push_back(blocks[b].data());
    e.J.emplace_back(nr, int(blocks[b].size()));
  }
  for (auto& m : e.J) jp.push_back(m.data());
  cost.Evaluate(p.data(), e.r.data(), jacobians ? jp.data() : nullptr);
  return e;
}

inline std::vector<RowMatrix> numeric(const ceres::CostFunction& cost, std::vector<std::vector<double>> blocks,
                                      double h = 1e-6) {
  std::vector<RowMatrix> J;
  const int nr = cost.num_residuals();
  for (size_t b = 0; b < blocks.size(); ++b) {
    RowMatrix m(nr, int(blocks[b].size()));
    for (size_t k = 0; k < blocks[b].size(); ++k) {
      const double x = blocks[b][k];
      blocks[b][k] = x + h;
      const Eigen::VectorXd rp = evaluate(cost, blocks, false).r;
      blocks[b][k] = x - h;
      const Eigen::VectorXd rm = evaluate(cost, blocks, false).r;
      blocks[b][k] = x;
      m.col(int(k)) = (rp - rm) / (2 * h);
    }
    J.push_back(m);
  }
  return J;
}

// J (residuals x 4, ambient quaternion) times the manifold's plus Jacobian (4 x 3).
inline RowMatrix tangent(const RowMatrix& J, const std::vector<double>& q) {
  ceres::QuaternionManifold m;
  Eigen::Matrix<double, 4, 3, Eigen::RowMajor> P;
  m.PlusJacobian(q.data(), P.data());
  return J * P;
}

}  // namespace fingertrack::fusion::testing_util
