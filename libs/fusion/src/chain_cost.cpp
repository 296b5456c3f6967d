#include "chain_cost.h"

namespace fingertrack::fusion::detail {

int add_angle_blocks(Chain* chain, int first, std::vector<int32_t>* sizes, int* dofs) {
  int idx = first, n = 0;
  for (ChainLink& l : chain->links) {
    l.scale_block = -1;
    n += l.num_dofs;
    if (l.num_dofs > 0) {
      l.angle_block = idx++;
      sizes->push_back(l.num_dofs);
    }
  }
  if (dofs) *dofs = n;
  return idx;
}

std::unique_ptr<ceres::LossFunction> make_loss(LossType type, double scale) {
  switch (type) {
    case LossType::kHuber: return std::make_unique<ceres::HuberLoss>(scale);
    case LossType::kCauchy: return std::make_unique<ceres::CauchyLoss>(scale);
    case LossType::kNone: break;
  }
  return nullptr;
}

Chain make_chain(const hand::HandModel& model, const HandGeometry& g, int bone) {
  FT_ASSERT(bone >= 0 && bone < model.num_bones(), "bone ", bone, " out of range");
  std::vector<int> path;
  for (int b = bone; b >= 0 && model.bones()[size_t(b)].parent >= 0; b = model.bones()[size_t(b)].parent)
    path.push_back(b);
  Chain c;
  for (auto it = path.rbegin(); it != path.rend(); ++it) {
    const hand::BoneSpec& spec = model.bones()[size_t(*it)];
    ChainLink l;
    l.bone = *it;
    l.palm = model.bones()[size_t(spec.parent)].parent < 0;
    l.offset = g.offset_P[size_t(*it)];
    const Eigen::Quaterniond q = spec.R_PB_rest.normalized();
    l.rest_identity = q.angularDistance(Eigen::Quaterniond::Identity()) < 1e-15;
    l.R_rest = q.toRotationMatrix();
    l.num_dofs = spec.num_dofs;
    FT_ASSERT(spec.num_dofs <= 3, "bone ", spec.name, " has more than 3 degrees of freedom");
    for (int d = 0; d < spec.num_dofs; ++d)
      l.axes[size_t(d)] = model.dofs()[size_t(spec.first_dof + d)].axis;
    l.first_dof = spec.first_dof;
    c.links.push_back(l);
  }
  return c;
}

MarkerCost::MarkerCost(Chain chain, const Eigen::Vector3d& p_BM, bool on_root,
                       const PalmAxes& axes, bool with_palm, int num_scale_blocks,
                       bool with_offset, const double* observed, const uint8_t* visible,
                       double inv_sigma)
    : chain_(std::move(chain)), p_BM_(p_BM), on_root_(on_root), axes_(axes),
      observed_(observed), visible_(visible), inv_sigma_(inv_sigma) {
  auto* sizes = mutable_parameter_block_sizes();
  sizes->push_back(3);
  sizes->push_back(4);
  int idx = 2;
  for (ChainLink& l : chain_.links) {
    if (l.num_dofs > 0) {
      l.angle_block = idx++;
      sizes->push_back(l.num_dofs);
    }
  }
  if (with_palm) {
    palm_block_ = idx++;
    sizes->push_back(2);
  }
  first_scale_block_ = idx;
  for (int s = 0; s < num_scale_blocks; ++s) sizes->push_back(1);
  idx += num_scale_blocks;
  for (ChainLink& l : chain_.links) {
    if (l.scale_block >= 0) {
      FT_ASSERT(l.scale_block < num_scale_blocks, "scale group out of range");
      l.scale_block += first_scale_block_;
    }
  }
  if (with_offset) {
    offset_block_ = idx++;
    sizes->push_back(3);
  }
  set_num_residuals(3);
  finish_layout();
}

SensorCost::SensorCost(Chain chain, const Eigen::Quaterniond& R_BS, int num_heading_blocks,
                       bool with_mount, int up_axis, const double* observed_wxyz,
                       double inv_sigma)
    : chain_(std::move(chain)), R_BS_(R_BS.normalized().toRotationMatrix()),
      num_heading_blocks_(num_heading_blocks), up_axis_(up_axis), observed_(observed_wxyz),
      inv_sigma_(inv_sigma) {
  FT_ASSERT(num_heading_blocks >= 1, "a sensor residual needs a heading block");
  auto* sizes = mutable_parameter_block_sizes();
  sizes->push_back(4);
  int idx = add_angle_blocks(&chain_, 1, sizes);
  first_heading_block_ = idx;
  for (int h = 0; h < num_heading_blocks; ++h) sizes->push_back(1);
  idx += num_heading_blocks;
  if (with_mount) {
    mount_block_ = idx++;
    sizes->push_back(3);
  }
  set_num_residuals(3);
  finish_layout();
  refresh();
}

DiagonalPrior::DiagonalPrior(int n, const double* target, const double* weights)
    : n_(n), target_(target), weights_(weights) {
  set_num_residuals(n);
  mutable_parameter_block_sizes()->push_back(n);
}

DiagonalPrior::DiagonalPrior(const std::vector<int>& block_sizes, const double* target,
                             const double* weights)
    : n_(0), target_(target), weights_(weights) {
  for (int b : block_sizes) {
    mutable_parameter_block_sizes()->push_back(b);
    n_ += b;
  }
  set_num_residuals(n_);
}

bool DiagonalPrior::Evaluate(double const* const* p, double* r, double** J) const {
  const auto& sizes = parameter_block_sizes();
  int k = 0;
  for (size_t b = 0; b < sizes.size(); ++b) {
    const int nb = sizes[b];
    for (int i = 0; i < nb; ++i) r[k + i] = weights_[k + i] * (p[b][i] - target_[k + i]);
    if (J && J[b]) {
      // Rows of the whole residual vector, columns of this block.
      std::fill(J[b], J[b] + n_ * nb, 0.0);
      for (int i = 0; i < nb; ++i) J[b][(k + i) * nb + i] = weights_[k + i];
    }
    k += nb;
  }
  return true;
}

}  // namespace fingertrack::fusion::detail
