#include "fingertrack/runtime/classical_estimate.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"

namespace fingertrack::runtime {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite3(const double* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}

// S^+ for a symmetric positive semi-definite 3 x 3 S, factored once for several right-hand
// sides; eigenvalues below a relative tolerance count as zero (directions the points do not
// span).
struct Pinv3 {
  Eigen::Matrix3d V;
  Eigen::Vector3d inv_lambda;
  Pinv3(const Eigen::Matrix3d& V_, const Eigen::Vector3d& inv_lambda_)
      : V(V_), inv_lambda(inv_lambda_) {}
  explicit Pinv3(const Eigen::Matrix3d& S) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S);
    const Eigen::Vector3d lambda = eig.eigenvalues();
    const double tol = 1e-12 * std::max(lambda.cwiseAbs().maxCoeff(), 1e-300);
    V = eig.eigenvectors();
    for (int i = 0; i < 3; ++i) inv_lambda[i] = lambda[i] > tol ? 1.0 / lambda[i] : 0.0;
  }
  Eigen::Vector3d solve(const Eigen::Vector3d& r) const {
    Eigen::Vector3d c = V.transpose() * r;
    for (int i = 0; i < 3; ++i) c[i] *= inv_lambda[i];
    return V * c;
  }
};

// Centroid and scatter matrix of the source points.
void scatter(const Eigen::Ref<const Eigen::Matrix3Xd>& X, Eigen::Vector3d* c, Eigen::Matrix3d* S) {
  *c = X.rowwise().mean();
  S->setZero();
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    const Eigen::Vector3d d = X.col(j) - *c;
    *S += d * d.transpose();
  }
}

void weights_from(const Eigen::Ref<const Eigen::Matrix3Xd>& X, const Eigen::Vector3d& c,
                  const Pinv3& P, const Eigen::Vector3d& y, double* w) {
  const Eigen::Index N = X.cols();
  const Eigen::Vector3d z = P.solve(y - c);
  for (Eigen::Index j = 0; j < N; ++j) w[j] = 1.0 / double(N) + (X.col(j) - c).dot(z);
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
  FT_ASSERT(X.cols() > 0, "affine weights need at least one source point");
  Eigen::Vector3d c;
  Eigen::Matrix3d S;
  scatter(X, &c, &S);
  weights_from(X, c, Pinv3(S), y, w);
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
    // One factorization for every hidden target (the same sources).
    Eigen::Vector3d c;
    Eigen::Matrix3d S;
    scatter(sources_.leftCols(N), &c, &S);
    const Pinv3 P(S);
    // predict()'s deformation fit has the same sources, centroid and scatter every frame
    // until the next refit: its factorization is this one.
    fit_c_ = c;
    fit_V_ = P.V;
    fit_inv_lambda_ = P.inv_lambda;
    for (int o = 0; o < M_; ++o) {
      if (vis[o]) continue;
      weights_from(sources_.leftCols(N), c, P,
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
      // The sources' centroid and the pseudo-inverse of their scatter from the refit.
      const Eigen::Vector3d& cs = fit_c_;
      const Eigen::Vector3d cy = Y.rowwise().mean();
      Eigen::Matrix3d YS = Eigen::Matrix3d::Zero();
      for (int i = 0; i < N; ++i) YS += (Y.col(i) - cy) * (S.col(i) - cs).transpose();
      const Pinv3 P(fit_V_, fit_inv_lambda_);
      Eigen::Matrix3d B;
      for (int r = 0; r < 3; ++r) B.row(r) = P.solve(YS.row(r).transpose()).transpose();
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

}  // namespace fingertrack::runtime
