#include "fingertrack/eval/pca_filler.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/core/alignment.h"
#include "fingertrack/core/error.h"

namespace fingertrack::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* kWhere = "pca baseline";

// Aligns one frame (3M) to the template (3M) on the weighted markers; returns false when the
// alignment fails. out: 3M object-space positions.
bool align_frame(const double* frame, const double* templ, const double* weights, int M,
                 double* out, core::Alignment* X) {
  core::Alignment a;
  if (core::align_points(frame, templ, weights, M, core::AlignOptions{}, &a) != core::AlignStatus::kOk) return false;
  for (int m = 0; m < M; ++m) {
    const Eigen::Vector3d o = a.apply(Eigen::Map<const Eigen::Vector3d>(frame + 3 * m));
    for (int k = 0; k < 3; ++k) out[3 * m + k] = o[k];
  }
  if (X) *X = a;
  return true;
}
}  // namespace

void PcaOptions::validate(int num_markers) const {
  const std::string w = "pca options";
  FT_CHECK_INPUT(variance_kept > 0 && variance_kept <= 1, w, "variance_kept = ", variance_kept,
                 ": must be in (0, 1]");
  FT_CHECK_INPUT(max_rank >= 0, w, "max_rank = ", max_rank, ": must be >= 0 (0 = no cap)");
  FT_CHECK_INPUT(min_noise_variance > 0, w, "min_noise_variance = ", min_noise_variance,
                 ": must be > 0");
  FT_CHECK_INPUT(max_fit_frames >= 2, w, "max_fit_frames = ", max_fit_frames, ": must be >= 2");
  FT_CHECK_INPUT(procrustes_rounds >= 1, w, "procrustes_rounds = ", procrustes_rounds,
                 ": must be >= 1");
  for (int i : alignment_markers)
    FT_CHECK_INPUT(i >= 0 && i < num_markers, w, "alignment marker index ", i,
                   " is outside 0..", num_markers - 1);
  FT_CHECK_INPUT(alignment_markers.empty() || alignment_markers.size() >= 3, w,
                 "alignment_markers has ", alignment_markers.size(), " entries: need >= 3 or none");
}

PcaGapFiller PcaGapFiller::fit(const std::vector<double>& frames, int num_markers,
                               const PcaOptions& options, PcaFitSummary* summary) {
  options.validate(num_markers);
  const int M = num_markers, D = 3 * M;
  FT_CHECK_INPUT(M >= 3, kWhere, "needs at least 3 markers, the layout has ", M);
  FT_CHECK_INPUT(frames.size() % size_t(D) == 0, kWhere, "frames have ", frames.size(),
                 " values, not a multiple of 3M = ", D);
  const int64_t available = int64_t(frames.size() / D);
  FT_CHECK_INPUT(available >= 2, kWhere, "needs at least 2 complete training frames, got ",
                 available);
  const int64_t N = std::min<int64_t>(available, options.max_fit_frames);

  PcaGapFiller f;
  f.M_ = M;
  f.is_alignment_.assign(M, options.alignment_markers.empty() ? 1 : 0);
  for (int i : options.alignment_markers) f.is_alignment_[i] = 1;
  std::vector<double> w(M);
  for (int m = 0; m < M; ++m) w[m] = f.is_alignment_[m] ? 1.0 : 0.0;

  // Evenly spaced subsample; generalized Procrustes to the mean shape.
  Eigen::MatrixXd Y(D, N);
  for (int64_t i = 0; i < N; ++i) {
    const int64_t src = N == available ? i : int64_t(double(i) * double(available) / double(N));
    for (int d = 0; d < D; ++d) Y(d, i) = frames[size_t(src) * D + d];
    for (int d = 0; d < D; ++d)
      FT_CHECK_INPUT(std::isfinite(Y(d, i)), kWhere, "training frame ", src,
                     " has a non-finite coordinate: complete frames only");
  }
  Eigen::VectorXd templ = Y.col(0);
  Eigen::MatrixXd aligned(D, N);
  for (int round = 0; round < options.procrustes_rounds; ++round) {
    for (int64_t i = 0; i < N; ++i) {
      FT_CHECK_INPUT(align_frame(Y.col(i).data(), templ.data(), w.data(), M, aligned.col(i).data(),
                                 nullptr),
                     kWhere, "training frame ", i, ": the alignment markers are degenerate");
    }
    templ = aligned.rowwise().mean();
  }
  f.mu_ = templ;
  const Eigen::MatrixXd centred = aligned.colwise() - f.mu_;
  const Eigen::MatrixXd C = centred * centred.transpose() / double(N);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(C);
  const Eigen::VectorXd lambda = eig.eigenvalues().reverse().cwiseMax(0.0);
  const Eigen::MatrixXd V = eig.eigenvectors().rowwise().reverse();
  const double total = lambda.sum();
  int r = 0;
  double kept = 0.0;
  if (total > 0) {
    while (r < D && kept < options.variance_kept * total) kept += lambda[r++];
  }
  if (options.max_rank > 0) r = std::min(r, options.max_rank);
  kept = lambda.head(r).sum();
  const double discarded = D - r > 0 ? (total - kept) / double(D - r) : 0.0;
  const double s2 = std::max(discarded, options.min_noise_variance);
  f.U_ = V.leftCols(r);
  f.prior_.resize(r);
  for (int i = 0; i < r; ++i) f.prior_[i] = s2 / std::max(lambda[i], 1e-300);
  f.A_.setZero(r, r);
  f.b_.setZero(r);
  f.z_.setZero(r);
  f.llt_ = Eigen::LLT<Eigen::MatrixXd>(r);
  f.weights_.assign(M, 0.0);
  if (summary) {
    summary->frames_used = N;
    summary->rank = r;
    summary->variance_kept = total > 0 ? kept / total : 1.0;
    summary->noise_variance = s2;
  }
  return f;
}

void PcaGapFiller::step(double, const double* p_W, const uint8_t* visible, double* out) {
  const int M = M_;
  int n_align = 0, n_visible = 0;
  for (int m = 0; m < M; ++m) {
    const bool vis = visible[m] && std::isfinite(p_W[3 * m]) && std::isfinite(p_W[3 * m + 1]) &&
                     std::isfinite(p_W[3 * m + 2]);
    weights_[m] = vis ? 1.0 : 0.0;
    n_visible += vis;
    if (vis && is_alignment_[m]) ++n_align;
    for (int k = 0; k < 3; ++k) out[3 * m + k] = vis ? p_W[3 * m + k] : kNaN;
  }
  if (n_visible == M) return;
  // Align on the visible alignment markers when there are enough, else on all visible.
  double wbuf[512];
  FT_ASSERT(M <= 512, "too many markers for the PCA baseline: ", M);
  for (int m = 0; m < M; ++m) wbuf[m] = weights_[m] * ((n_align >= 3 && !is_alignment_[m]) ? 0.0 : 1.0);
  core::Alignment X;
  // Invisible markers carry weight 0, so their NaN coordinates never enter the sums; copy
  // them out anyway because align_points reads every point.
  double frame[3 * 512];
  for (int i = 0; i < 3 * M; ++i) frame[i] = weights_[i / 3] > 0 ? p_W[i] : 0.0;
  if (core::align_points(frame, mu_.data(), wbuf, M, core::AlignOptions{}, &X) != core::AlignStatus::kOk) return;
  const int r = rank();
  A_.setZero();
  b_.setZero();
  for (int m = 0; m < M; ++m) {
    if (weights_[m] == 0.0) continue;
    const Eigen::Vector3d o = X.apply(Eigen::Map<const Eigen::Vector3d>(frame + 3 * m));
    for (int k = 0; k < 3; ++k) {
      const int d = 3 * m + k;
      A_.noalias() += U_.row(d).transpose() * U_.row(d);
      b_.noalias() += U_.row(d).transpose() * (o[k] - mu_[d]);
    }
  }
  for (int i = 0; i < r; ++i) A_(i, i) += prior_[i];
  if (r > 0) {
    llt_.compute(A_);
    z_ = llt_.solve(b_);
  }
  const Eigen::Matrix3d Rt = X.R.transpose();
  for (int m = 0; m < M; ++m) {
    if (weights_[m] > 0.0) continue;
    Eigen::Vector3d o;
    for (int k = 0; k < 3; ++k) {
      const int d = 3 * m + k;
      o[k] = mu_[d] + (r > 0 ? U_.row(d).dot(z_) : 0.0);
    }
    const Eigen::Vector3d p = Rt * (o - X.t);
    for (int k = 0; k < 3; ++k) out[3 * m + k] = p[k];
  }
}

}  // namespace fingertrack::eval
