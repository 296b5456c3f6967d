#include "fingertrack/eval/baselines.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"

namespace fingertrack::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

bool finite3(const double* p) {
  return std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]);
}
bool is_visible(const double* p_W, const uint8_t* visible, int m) {
  return visible[m] && finite3(p_W + 3 * m);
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

// w (N, preallocated) with sum 1, minimum norm, least squares: see AffineCombination.
void affine_weights_into(const Eigen::Ref<const Eigen::Matrix3Xd>& X, const Eigen::Vector3d& y,
                         double* w) {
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
}  // namespace

// ---------------------------------------------------------------- LastKnownPosition

LastKnownPosition::LastKnownPosition(int num_markers) : M_(num_markers) {
  FT_ASSERT(num_markers > 0, "LastKnownPosition needs markers");
  reset();
}

void LastKnownPosition::reset() { last_.assign(3 * M_, kNaN); }

void LastKnownPosition::step(double, const double* p_W, const uint8_t* visible, double* out) {
  for (int m = 0; m < M_; ++m) {
    if (is_visible(p_W, visible, m)) {
      for (int k = 0; k < 3; ++k) last_[3 * m + k] = p_W[3 * m + k];
    }
    for (int k = 0; k < 3; ++k) out[3 * m + k] = last_[3 * m + k];
  }
}

// ---------------------------------------------------------------- MovingAverageVelocity

MovingAverageVelocity::MovingAverageVelocity(int num_markers, int window)
    : M_(num_markers), window_(window) {
  FT_CHECK_INPUT(num_markers > 0, "moving-average baseline", "needs at least one marker");
  FT_CHECK_INPUT(window >= 1, "moving-average baseline", "window = ", window, ": must be >= 1");
  ring_.assign(size_t(M_) * window_ * 3, 0.0);
  reset();
}

void MovingAverageVelocity::reset() {
  has_prev_ = false;
  prev_t_ = 0.0;
  prev_.assign(3 * M_, kNaN);
  ring_count_.assign(M_, 0);
  ring_head_.assign(M_, 0);
}

void MovingAverageVelocity::step(double t, const double* p_W, const uint8_t* visible, double* out) {
  const double dt = has_prev_ ? t - prev_t_ : 0.0;
  for (int m = 0; m < M_; ++m) {
    double* o = out + 3 * m;
    const double* prev = prev_.data() + 3 * m;
    if (is_visible(p_W, visible, m)) {
      for (int k = 0; k < 3; ++k) o[k] = p_W[3 * m + k];
      if (has_prev_ && dt > 0 && finite3(prev)) {
        double* slot = ring_.data() + (size_t(m) * window_ + ring_head_[m]) * 3;
        for (int k = 0; k < 3; ++k) slot[k] = (o[k] - prev[k]) / dt;
        ring_head_[m] = (ring_head_[m] + 1) % window_;
        if (ring_count_[m] < window_) ++ring_count_[m];
      }
      continue;
    }
    if (!finite3(prev)) {
      for (int k = 0; k < 3; ++k) o[k] = kNaN;
      continue;
    }
    double v[3] = {0.0, 0.0, 0.0};
    const int n = ring_count_[m];
    for (int i = 0; i < n; ++i) {
      const double* slot = ring_.data() + (size_t(m) * window_ + i) * 3;
      for (int k = 0; k < 3; ++k) v[k] += slot[k] / n;
    }
    for (int k = 0; k < 3; ++k) o[k] = prev[k] + v[k] * dt;
  }
  for (int i = 0; i < 3 * M_; ++i) prev_[i] = out[i];
  prev_t_ = t;
  has_prev_ = true;
}

// ---------------------------------------------------------------- AffineCombination

AffineCombination::AffineCombination(int num_markers) : M_(num_markers) {
  FT_ASSERT(num_markers > 0, "AffineCombination needs markers");
  weights_.setZero(M_, M_);
  sources_.setZero(3, M_);
  reset();
}

void AffineCombination::reset() {
  has_reference_ = weights_valid_ = false;
  reference_.assign(3 * M_, kNaN);
  fitted_set_.assign(M_, 0);
}

Eigen::VectorXd AffineCombination::affine_weights(const Eigen::Matrix3Xd& sources,
                                                  const Eigen::Vector3d& target) {
  Eigen::VectorXd w(sources.cols());
  affine_weights_into(sources, target, w.data());
  return w;
}

void AffineCombination::refit(const uint8_t* vis) {
  int N = 0;
  for (int m = 0; m < M_; ++m) {
    if (!vis[m]) continue;
    sources_.col(N++) = Eigen::Map<const Eigen::Vector3d>(reference_.data() + 3 * m);
  }
  weights_.setZero();
  weights_valid_ = N > 0;
  if (N > 0) {
    double w[512];
    FT_ASSERT(N <= 512, "too many markers for the affine baseline: ", N);
    for (int o = 0; o < M_; ++o) {
      if (vis[o]) continue;
      affine_weights_into(sources_.leftCols(N),
                          Eigen::Map<const Eigen::Vector3d>(reference_.data() + 3 * o), w);
      int j = 0;
      for (int m = 0; m < M_; ++m)
        if (vis[m]) weights_(o, m) = w[j++];
    }
  }
  for (int m = 0; m < M_; ++m) fitted_set_[m] = vis[m];
}

void AffineCombination::step(double, const double* p_W, const uint8_t* visible, double* out) {
  bool same_set = weights_valid_;
  uint8_t vis[512];
  FT_ASSERT(M_ <= 512, "too many markers for the affine baseline: ", M_);
  for (int m = 0; m < M_; ++m) {
    vis[m] = is_visible(p_W, visible, m) ? 1 : 0;
    same_set = same_set && vis[m] == fitted_set_[m];
  }
  // Refit when the visible set changes, on the previous frame's output (every marker known
  // there: observed or predicted), as the reference demo does.
  if (has_reference_ && !same_set) refit(vis);
  for (int m = 0; m < M_; ++m) {
    double* o = out + 3 * m;
    if (vis[m]) {
      for (int k = 0; k < 3; ++k) o[k] = p_W[3 * m + k];
      continue;
    }
    if (!has_reference_ || !weights_valid_) {
      for (int k = 0; k < 3; ++k) o[k] = kNaN;
      continue;
    }
    Eigen::Vector3d y = Eigen::Vector3d::Zero();
    for (int j = 0; j < M_; ++j)
      if (vis[j]) y += weights_(m, j) * Eigen::Map<const Eigen::Vector3d>(p_W + 3 * j);
    for (int k = 0; k < 3; ++k) o[k] = y[k];
  }
  // Each marker's latest known output; the reference exists once every marker has one.
  bool all_known = true;
  for (int m = 0; m < M_; ++m) {
    if (finite3(out + 3 * m))
      for (int k = 0; k < 3; ++k) reference_[3 * m + k] = out[3 * m + k];
    all_known = all_known && finite3(reference_.data() + 3 * m);
  }
  if (all_known && !has_reference_) weights_valid_ = false;  // fit at the next hidden frame
  has_reference_ = all_known;
}

}  // namespace fingertrack::eval
