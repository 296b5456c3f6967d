#include "fingertrack/eval/baselines.h"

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

AffineCombination::AffineCombination(int num_markers) : filler_(num_markers) {
  vis_.assign(size_t(num_markers), 0);
}

Eigen::VectorXd AffineCombination::affine_weights(const Eigen::Matrix3Xd& sources,
                                                  const Eigen::Vector3d& target) {
  Eigen::VectorXd w(sources.cols());
  runtime::AffineFiller::affine_weights(sources, target, w.data());
  return w;
}

void AffineCombination::step(double, const double* p_W, const uint8_t* visible, double* out) {
  for (int m = 0; m < filler_.num_markers(); ++m) vis_[size_t(m)] = is_visible(p_W, visible, m) ? 1 : 0;
  filler_.step(p_W, vis_.data(), out);
}

}  // namespace fingertrack::eval
