#pragma once
// One finger chain of a hand model and the least squares that points its segments along
// given directions (retargeting by geometry, see retarget.h): the hand kinematics' chain
// form (hand/kinematics.h) under Ceres' header-only TinySolver with autodiff, a small dense
// problem per chain and frame.
#include <Eigen/Geometry>
#include <utility>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::sim::detail {

// Most DoFs of one chain the solver takes (its Jacobian size is a template parameter);
// a finger of the shipped models has 5 or 6.
constexpr int kMaxChainDofs = 8;

// Regularization of every chain DoF toward 0 (residual weight per radian): decides only
// DoFs the geometry leaves free (a straight finger's twist); biases the others, by up to
// ~1e-4 rad on bent fingers (test_chain_solver).
constexpr double kChainRegularization = 1e-3;

struct Chain {
  std::vector<int> bones;        // model bones from the first joint (level 1) to the leaf
  std::vector<int> src;          // per chain bone: source joint index, -1 unmapped
  std::vector<int> dofs;         // model DoF indices of the chain, in order
  std::vector<std::pair<int, int>> segments;  // chain positions (a, c) of consecutive mapped joints
  Eigen::Isometry3d X_H_base = Eigen::Isometry3d::Identity();  // parent of the first bone, rest
};

// Joint positions in H of every chain bone for chain angles q.
void chain_positions(const hand::HandModel& m, const Chain& c, const double* q, std::vector<Eigen::Vector3d>* p);

// Levenberg-Marquardt on the chain angles q (warm start in, solution out) so that the
// segments point along `target` (unit vectors in H, one per segment). At most
// kMaxChainDofs chain DoFs.
void solve_chain(const hand::HandModel& m, const Chain& c, const std::vector<Eigen::Vector3d>& target, double* q);

}  // namespace fingertrack::sim::detail
