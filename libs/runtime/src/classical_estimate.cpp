#include "fingertrack/runtime/classical_estimate.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"

namespace fingertrack {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite3(const double* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

// z = S^+ r for a symmetric positive semi-definite 3 x 3 S; eigenvalues below a relative
// tolerance count as zero (directions the points do not span).
Eigen::Vector3d pinv_solve(const Eigen::Matrix3d& S, const Eigen::Vector3d& r) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S);
  const Eigen::Vector3d lambda = eig.eigenvalues();
  const double tol = 1e-12 * std::max(lambda.cwiseAbs().maxCoeff(), 1e-300);
  const Eigen::Matrix3d V = eig.eigenvectors();
  Eigen::Vector3d c = V.transpose() * r;
  for (int i = 0; i < 3; ++i) c[i] = lambda[i] > tol ? c[i] / lambda[i] : 0.0;
  return V * c;
}

}  // namespace

// ---------------------------------------------------------------- AffineFiller

AffineFiller::AffineFiller(int num_markers) : M_(num_markers) {
  FT_ASSERT(num_markers > 0, "AffineFiller needs markers");
  weights_.setZero(M_, M_);
  sources_.setZero(3, M_);
  current_.setZero(3, M_);
  w_.assign(size_t(M_), 0.0);
  p_.assign(3 * size_t(M_), 0.0);
  out_.assign(3 * size_t(M_), 0.0);
  reset();
}

void AffineFiller::reset() {
  has_reference_ = weights_valid_ = false;
  reference_.assign(3 * size_t(M_), kNaN);
  fitted_set_.assign(size_t(M_), 0);
}

void AffineFiller::affine_weights(const Eigen::Ref<const Eigen::Matrix3Xd>& X,
                                  const Eigen::Vector3d& y, double* w) {
  const int N = int(X.cols());
  FT_ASSERT(N > 0, "affine weights need at least one source point");
  const Eigen::Vector3d c = X.rowwise().mean();
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  for (int j = 0; j < N; ++j) {
    const Eigen::Vector3d d = X.col(j) - c;
    S += d * d.transpose();
  }
  const Eigen::Vector3d z = pinv_solve(S, y - c);
  for (int j = 0; j < N; ++j) w[j] = 1.0 / N + (X.col(j) - c).dot(z);
}

void AffineFiller::refit(const uint8_t* vis) {
  int N = 0;
  for (int m = 0; m < M_; ++m) {
    if (!vis[m]) continue;
    sources_.col(N++) = Eigen::Map<const Eigen::Vector3d>(reference_.data() + 3 * m);
  }
  weights_.setZero();
  weights_valid_ = N > 0;
  n_sources_ = N;
  if (N > 0) {
    for (int o = 0; o < M_; ++o) {
      if (vis[o]) continue;
      affine_weights(sources_.leftCols(N),
                     Eigen::Map<const Eigen::Vector3d>(reference_.data() + 3 * o), w_.data());
      int j = 0;
      for (int m = 0; m < M_; ++m)
        if (vis[m]) weights_(o, m) = w_[size_t(j++)];
    }
  }
  for (int m = 0; m < M_; ++m) fitted_set_[size_t(m)] = vis[m] ? 1 : 0;
}

void AffineFiller::predict(const double* p, const uint8_t* vis, double* out) {
  bool same_set = weights_valid_;
  for (int m = 0; m < M_; ++m) same_set = same_set && (vis[m] ? 1 : 0) == fitted_set_[size_t(m)];
  // Refit when the visible set changes, on the previous output (every marker known there:
  // observed or predicted), as the reference demo does.
  if (has_reference_ && !same_set) refit(vis);
  deformation_m_ = kNaN;
  bool any_hidden = false;
  for (int m = 0; m < M_; ++m) any_hidden = any_hidden || !vis[m];
  if (any_hidden && has_reference_ && weights_valid_) {
    const int N = n_sources_;
    int j = 0;
    for (int m = 0; m < M_; ++m)
      if (vis[m]) current_.col(j++) = Eigen::Map<const Eigen::Vector3d>(p + 3 * m);
    // 4 or fewer visible markers fit any affine map: nothing to measure, and a fit from so
    // few extrapolates; counted as deformed beyond any edge.
    deformation_m_ = std::numeric_limits<double>::infinity();
    if (N > 4) {
      // Centred least squares: current - c_y ~ B (reference - c_s).
      const auto S = sources_.leftCols(N);
      const auto Y = current_.leftCols(N);
      const Eigen::Vector3d cs = S.rowwise().mean(), cy = Y.rowwise().mean();
      Eigen::Matrix3d SS = Eigen::Matrix3d::Zero(), YS = Eigen::Matrix3d::Zero();
      for (int i = 0; i < N; ++i) {
        const Eigen::Vector3d ds = S.col(i) - cs;
        SS += ds * ds.transpose();
        YS += (Y.col(i) - cy) * ds.transpose();
      }
      Eigen::Matrix3d B;
      for (int r = 0; r < 3; ++r) B.row(r) = pinv_solve(SS, YS.row(r).transpose()).transpose();
      double se = 0.0;
      for (int i = 0; i < N; ++i) se += ((Y.col(i) - cy) - B * (S.col(i) - cs)).squaredNorm();
      deformation_m_ = std::sqrt(se / N);
    }
  }
  for (int m = 0; m < M_; ++m) {
    double* o = out + 3 * m;
    if (vis[m]) {
      for (int k = 0; k < 3; ++k) o[k] = p[3 * m + k];
      continue;
    }
    if (!has_reference_ || !weights_valid_) {
      for (int k = 0; k < 3; ++k) o[k] = kNaN;
      continue;
    }
    Eigen::Vector3d y = Eigen::Vector3d::Zero();
    for (int j = 0; j < M_; ++j)
      if (vis[j]) y += weights_(m, j) * Eigen::Map<const Eigen::Vector3d>(p + 3 * j);
    for (int k = 0; k < 3; ++k) o[k] = y[k];
  }
}

void AffineFiller::commit(const double* out) {
  // Each marker's latest known output; the reference exists once every marker has one.
  bool all_known = true;
  for (int m = 0; m < M_; ++m) {
    if (finite3(out + 3 * m))
      for (int k = 0; k < 3; ++k) reference_[size_t(3 * m + k)] = out[3 * m + k];
    all_known = all_known && finite3(reference_.data() + 3 * m);
  }
  if (all_known && !has_reference_) weights_valid_ = false;  // fit at the next hidden frame
  has_reference_ = all_known;
}

void AffineFiller::predict(const float* p, const uint8_t* vis, float* out) {
  for (int i = 0; i < 3 * M_; ++i) p_[size_t(i)] = double(p[i]);
  predict(p_.data(), vis, out_.data());
  for (int i = 0; i < 3 * M_; ++i) out[i] = float(out_[size_t(i)]);
}

void AffineFiller::commit(const float* out) {
  for (int i = 0; i < 3 * M_; ++i) out_[size_t(i)] = double(out[i]);
  commit(out_.data());
}

}  // namespace fingertrack
