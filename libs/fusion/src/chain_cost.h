#pragma once
// Cost functions of the fusion problems (internal). Each marker or sensor residual depends
// only on the root pose and the bones on its own chain (root -> its bone), so it is built
// as one residual block over exactly those parameter blocks: a fingertip marker sees about
// 12 scalars instead of the whole hand's 40+. The number of blocks and their sizes depend
// on the hand config, so the cost functions are runtime-sized ceres::CostFunctions that
// differentiate with a fixed-size ceres::Jet chosen from the scalar count (8, 16, 24, 32
// or 48): autodiff cost, no dynamic allocation, no wasted derivative lanes to speak of.
#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <memory>
#include <vector>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/fusion/geometry.h"
#include "fingertrack/fusion/options.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/hand/kinematics.h"

namespace fingertrack::fusion::detail {

constexpr int kMaxBlocks = 32;
constexpr int kMaxResiduals = 3;

template <typename T>
using Mat3 = Eigen::Matrix<T, 3, 3>;
template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// One bone of a chain, with where its unknowns sit among the cost's parameter blocks.
struct ChainLink {
  int bone = -1;
  bool palm = false;  // child of the root: its offset scales along the palm's length / width
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R_rest = Eigen::Matrix3d::Identity();
  bool rest_identity = true;
  int num_dofs = 0;
  std::array<int, 3> axes{0, 0, 0};
  int first_dof = 0;
  int angle_block = -1;  // block holding this bone's num_dofs angles
  int scale_block = -1;  // block holding a length scale of this offset (non-palm links)
};

struct Chain {
  std::vector<ChainLink> links;  // from the root's child down to the bone itself
};

// The robust loss of a residual (nullptr for LossType::kNone), scale in sigma units.
std::unique_ptr<ceres::LossFunction> make_loss(LossType type, double scale);

// Chain from the root to `bone` (the root itself has no link). Blocks are left unassigned.
Chain make_chain(const hand::HandModel& model, const HandGeometry& g, int bone);

// Gives each link with DoFs the next parameter block (its angles) from block `first` on and
// appends the blocks' sizes; no scale blocks. Returns the next free block; the chain's DoF
// count in *dofs when given.
int add_angle_blocks(Chain* chain, int first, std::vector<int32_t>* sizes, int* dofs = nullptr);

// Palm scaling (HandShape rule): the components of a palm offset along the length and
// width axes are multiplied by the two palm scales; the thickness component is kept.
struct PalmAxes {
  Eigen::Vector3d length = -Eigen::Vector3d::UnitY();
  Eigen::Vector3d width = Eigen::Vector3d::UnitZ();
};

template <typename T>
Vec3<T> palm_scaled(const Eigen::Vector3d& o, const PalmAxes& ax, const T& s_len, const T& s_wid) {
  const double ol = o.dot(ax.length), ow = o.dot(ax.width);
  Vec3<T> out;
  for (int r = 0; r < 3; ++r)
    out(r) = T(o(r) - ol * ax.length(r) - ow * ax.width(r)) + s_len * (ol * ax.length(r)) +
             s_wid * (ow * ax.width(r));
  return out;
}

// rotate_columns and mul_const: the hand kinematics' own (fingertrack/hand/kinematics.h).

template <typename T>
Vec3<T> mul_vec(const Mat3<T>& A, const Vec3<T>& v) {
  Vec3<T> out;
  for (int r = 0; r < 3; ++r) out(r) = A(r, 0) * v(0) + A(r, 1) * v(1) + A(r, 2) * v(2);
  return out;
}

template <typename T>
Vec3<T> mul_vec_const(const Mat3<T>& A, const Eigen::Vector3d& v) {
  Vec3<T> out;
  for (int r = 0; r < 3; ++r) out(r) = A(r, 0) * v(0) + A(r, 1) * v(1) + A(r, 2) * v(2);
  return out;
}

// Rotation (w, x, y, z) to matrix, normalizing (the quaternion manifold keeps it unit, but
// the normalization keeps the derivative tangent).
template <typename T>
Mat3<T> quat_matrix(const T* q) {
  Mat3<T> R;
  ceres::QuaternionToRotation(q, ceres::ColumnMajorAdapter3x3(R.data()));
  return R;
}

// Walks a chain. p: root position (nullptr = rotations only). palm_block: block with
// (length, width) palm scales or -1.
template <typename T>
void walk_chain(const Chain& c, const Mat3<T>& R_WH, const Vec3<T>* p_WH, T const* const* blocks,
                int palm_block, const PalmAxes& axes, Mat3<T>* R_out, Vec3<T>* p_out) {
  Mat3<T> R = R_WH;
  Vec3<T> p = p_WH ? *p_WH : Vec3<T>(T(0.0), T(0.0), T(0.0));
  for (const ChainLink& l : c.links) {
    if (p_WH) {
      Vec3<T> o;
      if (l.palm && palm_block >= 0) {
        o = palm_scaled(l.offset, axes, blocks[palm_block][0], blocks[palm_block][1]);
      } else if (l.scale_block >= 0) {
        const T s = blocks[l.scale_block][0];
        for (int r = 0; r < 3; ++r) o(r) = s * l.offset(r);
      } else {
        for (int r = 0; r < 3; ++r) o(r) = T(l.offset(r));
      }
      p = p + mul_vec(R, o);
    }
    if (!l.rest_identity) R = hand::mul_const(R, l.R_rest);
    for (int d = 0; d < l.num_dofs; ++d) hand::rotate_columns(R, l.axes[size_t(d)], blocks[l.angle_block][d]);
  }
  *R_out = R;
  if (p_WH) *p_out = p;
}

// CRTP base: Derived provides `template <typename T> bool residual(T const* const* blocks,
// T* r) const` and `bool active() const` (an inactive residual is 0 with 0 Jacobian,
// e.g. an occluded marker: the residual block stays in the problem across frames).
template <class Derived>
class JetCost : public ceres::CostFunction {
 public:
  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const final {
    const Derived& d = static_cast<const Derived&>(*this);
    const int nr = num_residuals();
    const auto& sizes = parameter_block_sizes();
    if (!d.active()) {
      for (int i = 0; i < nr; ++i) residuals[i] = 0.0;
      if (jacobians) {
        for (size_t b = 0; b < sizes.size(); ++b)
          if (jacobians[b])
            for (int k = 0; k < nr * sizes[b]; ++k) jacobians[b][k] = 0.0;
      }
      return true;
    }
    if (!jacobians) return d.template residual<double>(parameters, residuals);
    // Jet lanes are paid for whether used or not: exact sizes for the common counts.
    switch (total_) {
      case 6: return eval<6>(parameters, residuals, jacobians);
      case 7: return eval<7>(parameters, residuals, jacobians);
      case 8: return eval<8>(parameters, residuals, jacobians);
      case 9: return eval<9>(parameters, residuals, jacobians);
      case 10: return eval<10>(parameters, residuals, jacobians);
      case 11: return eval<11>(parameters, residuals, jacobians);
      case 12: return eval<12>(parameters, residuals, jacobians);
      case 13: return eval<13>(parameters, residuals, jacobians);
      case 14: return eval<14>(parameters, residuals, jacobians);
      default: break;
    }
    if (total_ <= 6) return eval<6>(parameters, residuals, jacobians);
    if (total_ <= 16) return eval<16>(parameters, residuals, jacobians);
    if (total_ <= 20) return eval<20>(parameters, residuals, jacobians);
    if (total_ <= 24) return eval<24>(parameters, residuals, jacobians);
    if (total_ <= 32) return eval<32>(parameters, residuals, jacobians);
    return eval<48>(parameters, residuals, jacobians);
  }

 protected:
  // Call after the block sizes are set.
  void finish_layout() {
    total_ = 0;
    for (int s : parameter_block_sizes()) total_ += s;
    FT_ASSERT(total_ <= 48, "a fusion residual depends on ", total_, " scalars, at most 48");
    FT_ASSERT(int(parameter_block_sizes().size()) <= kMaxBlocks, "too many parameter blocks");
    FT_ASSERT(num_residuals() <= kMaxResiduals, "too many residuals");
  }

 private:
  template <int N>
  bool eval(double const* const* p, double* residuals, double** jacobians) const {
    using J = ceres::Jet<double, N>;
    const auto& sizes = parameter_block_sizes();
    J x[N];
    const J* blocks[kMaxBlocks];
    int k = 0;
    for (size_t b = 0; b < sizes.size(); ++b) {
      blocks[b] = x + k;
      for (int j = 0; j < sizes[b]; ++j, ++k) x[k] = J(p[b][j], k);
    }
    J r[kMaxResiduals];
    if (!static_cast<const Derived&>(*this).template residual<J>(blocks, r)) return false;
    const int nr = num_residuals();
    for (int i = 0; i < nr; ++i) residuals[i] = r[i].a;
    k = 0;
    for (size_t b = 0; b < sizes.size(); ++b) {
      if (jacobians[b]) {
        for (int i = 0; i < nr; ++i)
          for (int j = 0; j < sizes[b]; ++j) jacobians[b][i * sizes[b] + j] = r[i].v[k + j];
      }
      k += sizes[b];
    }
    return true;
  }
  int total_ = 0;
};

// Marker position residual: (p_WM(model) - p_WM(observed)) / sigma.
// Blocks: 0 = root position (3), 1 = root quaternion (4), then the chain's angle blocks,
// then optionally the palm scales (2), the chain's length scales (1 each) and the
// marker's offset on its bone (3).
class MarkerCost : public JetCost<MarkerCost> {
 public:
  // chain: links' scale_block hold an index in [0, num_scale_blocks) or -1 (turned into
  // block indices here). observed: 3 values read at every evaluation; visible: nullptr =
  // always active.
  MarkerCost(Chain chain, const Eigen::Vector3d& p_BM, bool on_root, const PalmAxes& axes,
             bool with_palm, int num_scale_blocks, bool with_offset, const double* observed,
             const uint8_t* visible, double inv_sigma);

  bool active() const { return visible_ == nullptr || *visible_ != 0; }
  template <typename T>
  bool residual(T const* const* b, T* r) const {
    const Mat3<T> R_WH = quat_matrix(b[1]);
    const Vec3<T> p_WH(b[0][0], b[0][1], b[0][2]);
    Mat3<T> R;
    Vec3<T> p;
    walk_chain(chain_, R_WH, &p_WH, b, palm_block_, axes_, &R, &p);
    Vec3<T> o;
    if (on_root_ && palm_block_ >= 0) {
      o = palm_scaled(p_BM_, axes_, b[palm_block_][0], b[palm_block_][1]);
    } else {
      for (int i = 0; i < 3; ++i) o(i) = T(p_BM_(i));
    }
    if (offset_block_ >= 0)
      for (int i = 0; i < 3; ++i) o(i) = o(i) + b[offset_block_][i];
    const Vec3<T> m = p + mul_vec(R, o);
    for (int i = 0; i < 3; ++i) r[i] = (m(i) - observed_[i]) * inv_sigma_;
    return true;
  }
  const Chain& chain() const { return chain_; }
  int palm_block() const { return palm_block_; }
  int offset_block() const { return offset_block_; }
  int first_scale_block() const { return first_scale_block_; }

 private:
  Chain chain_;
  Eigen::Vector3d p_BM_;
  bool on_root_;
  PalmAxes axes_;
  int palm_block_ = -1, first_scale_block_ = -1, offset_block_ = -1;
  const double* observed_;
  const uint8_t* visible_;
  double inv_sigma_;
};

// Glove sensor residual. The observed sensor orientation R_obs and the model's
// Rup(heading) * R_WB * R_BS * exp(mount) should agree; the residual is the rotation
// between them, conjugated into the bone frame (E = R_BS R_obs^T Rup(h) R_WB without a
// mounting correction: no per-evaluation product with R_BS), as the vee of its
// antisymmetric part, sin(angle) * axis / sigma: within 2 % of the angle up to 20 degrees,
// smooth, and cheap. The heading is the sum of a shared and a
// per-sensor bias about world up.
// Blocks: 0 = root quaternion (4), then the chain's angle blocks, then the heading biases
// (1 or 2 blocks of size 1) and optionally the mounting correction (3, sensor frame).
class SensorCost : public JetCost<SensorCost> {
 public:
  SensorCost(Chain chain, const Eigen::Quaterniond& R_BS, int num_heading_blocks,
             bool with_mount, int up_axis, const double* observed_wxyz, double inv_sigma);
  bool active() const { return true; }
  template <typename T>
  bool residual(T const* const* b, T* r) const {
    const Mat3<T> R_WH = quat_matrix(b[0]);
    Mat3<T> R;
    walk_chain<T>(chain_, R_WH, nullptr, b, -1, PalmAxes{}, &R, nullptr);
    T heading = b[first_heading_block_][0];
    for (int h = 1; h < num_heading_blocks_; ++h) heading = heading + b[first_heading_block_ + h][0];
    // H = Rup(h) R_WB: Rup mixes only the two horizontal rows.
    using std::cos;
    using std::sin;
    const T c = cos(heading), s = sin(heading);
    const int i = (up_axis_ + 1) % 3, j = (up_axis_ + 2) % 3;
    Mat3<T> H = R;
    for (int col = 0; col < 3; ++col) {
      H(i, col) = c * R(i, col) - s * R(j, col);
      H(j, col) = s * R(i, col) + c * R(j, col);
    }
    // E = Q H with Q = R_BS R_obs^T (constant within the frame), or with the mounting
    // correction C = exp(mount): E = (R_BS C) R_obs^T H.
    Mat3<T> E;
    if (mount_block_ >= 0) {
      Mat3<T> C;
      ceres::AngleAxisToRotationMatrix(b[mount_block_], ceres::ColumnMajorAdapter3x3(C.data()));
      E = mount_product(C, H);
    } else {
      E = mul_left_const(Q_, H);
    }
    r[0] = (E(2, 1) - E(1, 2)) * (0.5 * inv_sigma_);
    r[1] = (E(0, 2) - E(2, 0)) * (0.5 * inv_sigma_);
    r[2] = (E(1, 0) - E(0, 1)) * (0.5 * inv_sigma_);
    return true;
  }
  // Re-reads the observed quaternion (call after the buffer changed).
  void refresh() {
    R_obs_T_ = core::quat_from_wxyz(observed_).normalized().toRotationMatrix().transpose();
    Q_ = R_BS_ * R_obs_T_;
  }
  int first_heading_block() const { return first_heading_block_; }
  int mount_block() const { return mount_block_; }

 private:
  template <typename T>
  static Mat3<T> mul_left_const(const Eigen::Matrix3d& A, const Mat3<T>& B) {
    Mat3<T> out;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) out(r, c) = B(0, c) * A(r, 0) + B(1, c) * A(r, 1) + B(2, c) * A(r, 2);
    return out;
  }
  // With a mounting correction C (sensor frame) the model is R_WS = H R_BS C. The rotation
  // from the observed to the model sensor, in the sensor frame, is R_obs^T H R_BS C;
  // conjugated by (R_BS C) it becomes (R_BS C) R_obs^T H, the same angle.
  template <typename T>
  Mat3<T> mount_product(const Mat3<T>& C, const Mat3<T>& H) const {
    Mat3<T> BC;  // R_BS0 * C
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        BC(r, c) = C(0, c) * R_BS_(r, 0) + C(1, c) * R_BS_(r, 1) + C(2, c) * R_BS_(r, 2);
    Mat3<T> ObsH = mul_left_const(R_obs_T_, H);
    Mat3<T> out;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        out(r, c) = BC(r, 0) * ObsH(0, c) + BC(r, 1) * ObsH(1, c) + BC(r, 2) * ObsH(2, c);
    return out;
  }

  Chain chain_;
  Eigen::Matrix3d R_BS_;
  int num_heading_blocks_;
  int first_heading_block_ = -1, mount_block_ = -1;
  int up_axis_;
  const double* observed_;
  Eigen::Matrix3d R_obs_T_ = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d Q_ = Eigen::Matrix3d::Identity();
  double inv_sigma_;
};

// r_i = w_i (x_i - target_i) over one or more parameter blocks (their scalars numbered
// consecutively); targets and weights are read at every evaluation. One residual block
// for many priors keeps Ceres' per-block overhead down.
class DiagonalPrior : public ceres::CostFunction {
 public:
  DiagonalPrior(int n, const double* target, const double* weights);
  DiagonalPrior(const std::vector<int>& block_sizes, const double* target, const double* weights);
  bool Evaluate(double const* const* p, double* r, double** J) const override;

 private:
  int n_;
  const double* target_;
  const double* weights_;
};

// r = w (x1 - x0) for two scalar blocks (random walks between frames).
class DifferencePrior : public ceres::SizedCostFunction<1, 1, 1> {
 public:
  explicit DifferencePrior(double weight) : w_(weight) {}
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    r[0] = w_ * (p[1][0] - p[0][0]);
    if (J) {
      if (J[0]) J[0][0] = -w_;
      if (J[1]) J[1][0] = w_;
    }
    return true;
  }

 private:
  double w_;
};

// Root rotation prior: w * log(q_target^-1 * q), target read at every evaluation.
struct RotationPrior {
  const double* target_wxyz;
  const double* weight;
  template <typename T>
  bool operator()(const T* q, T* r) const {
    const T tc[4] = {T(target_wxyz[0]), T(-target_wxyz[1]), T(-target_wxyz[2]), T(-target_wxyz[3])};
    T e[4];
    ceres::QuaternionProduct(tc, q, e);
    if (e[0] < T(0))
      for (T& v : e) v = -v;
    T aa[3];
    ceres::QuaternionToAngleAxis(e, aa);
    for (int i = 0; i < 3; ++i) r[i] = aa[i] * (*weight);
    return true;
  }
};

}  // namespace fingertrack::fusion::detail
