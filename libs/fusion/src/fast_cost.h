#pragma once
// Tracking residuals with analytic Jacobians (internal). The same residuals as MarkerCost
// and SensorCost (chain_cost.h) without calibration unknowns, differentiated by hand:
// a joint rotation about the world axis w_d through the joint o_d moves a marker by
// w_d x (m - o_d) and turns every bone below it by w_d; the root quaternion acts through
// its world angular velocity, W(q) = 2 [-u | w I + [u]x]. Autodiff of the same functions
// costs 5-10 times more at these sizes; the tests check both agree.
#include <ceres/ceres.h>

#include <Eigen/Core>

#include "chain_cost.h"

namespace fingertrack::fusion::detail {

// Blocks: 0 = root position (3), 1 = root quaternion (4), then the chain's angle blocks.
class FastMarkerCost : public ceres::CostFunction {
 public:
  FastMarkerCost(Chain chain, const Eigen::Vector3d& p_BM, const double* observed,
                 const uint8_t* visible, double inv_sigma);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  Chain chain_;
  Eigen::Vector3d p_BM_;
  const double* observed_;
  const uint8_t* visible_;
  double inv_sigma_;
};

// Blocks: 0 = root quaternion (4), then the chain's angle blocks, then the shared and the
// per-sensor heading (1 each). Residual as SensorCost.
class FastSensorCost : public ceres::CostFunction {
 public:
  FastSensorCost(Chain chain, const Eigen::Quaterniond& R_BS, int up_axis,
                 const double* observed_wxyz, double inv_sigma);
  bool Evaluate(double const* const* p, double* r, double** J) const override;
  void refresh();  // re-reads the observed quaternion

 private:
  Chain chain_;
  Eigen::Matrix3d R_BS_;
  int up_axis_;
  const double* observed_;
  Eigen::Matrix3d Q_ = Eigen::Matrix3d::Identity();  // R_BS R_obs^T
  double inv_sigma_;
  int first_heading_block_ = 0;
};

}  // namespace fingertrack::fusion::detail
