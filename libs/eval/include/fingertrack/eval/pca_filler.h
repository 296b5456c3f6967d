#pragma once
// Low-rank (PCA) gap filler, fitted on the training split's complete frames in object space.
//
// Fit: frames are rigidly aligned (generalized Procrustes, a few rounds) to their mean shape
// on the alignment markers; the aligned 3M-vectors give a mean mu and the leading principal
// directions U (r of them, enough to keep `variance_kept` of the variance).
// Fill (per frame, causal, no history): align the visible markers to mu (on the visible
// alignment markers, or on all visible markers when fewer than 3 of those are visible), then
// take the probabilistic-PCA conditional mean of the shape coefficients given the visible
// coordinates, z = (U_V^T U_V + s2 L^-1)^-1 U_V^T (o_V - mu_V) with L the kept eigenvalues and
// s2 the mean discarded eigenvalue (floored at `min_noise_variance`), and map mu + U z of the
// occluded markers back to world. On data lying in an r-dimensional subspace the fill is exact
// (up to the noise floor).
#include <Eigen/Core>
#include <Eigen/Cholesky>
#include <vector>

#include "fingertrack/eval/baselines.h"

namespace fingertrack::eval {

struct PcaOptions {
  double variance_kept = 0.999;     // fraction of the aligned-shape variance kept, (0, 1]
  int max_rank = 0;                 // cap on r; 0 = no cap
  double min_noise_variance = 1e-12;  // m^2 floor of s2 (keeps the solve well posed)
  int64_t max_fit_frames = 50000;   // evenly subsampled above this
  int procrustes_rounds = 3;
  // Indices of the markers to align on (the hand's rigid back-of-hand markers); empty = all.
  std::vector<int> alignment_markers;
  // Throws InputError("pca options", ...) naming the field, its value and the rule.
  void validate(int num_markers) const;
};

struct PcaFitSummary {
  int64_t frames_used = 0;
  int rank = 0;
  double variance_kept = 0.0;      // actually kept
  double noise_variance = 0.0;     // s2, m^2
};

class PcaGapFiller final : public MarkerFiller {
 public:
  // frames: N x 3M world positions (row per frame, complete frames only), N >= 2.
  // Throws InputError("pca baseline", ...) when there are too few frames or they are degenerate.
  static PcaGapFiller fit(const std::vector<double>& frames, int num_markers,
                          const PcaOptions& options, PcaFitSummary* summary = nullptr);

  std::string name() const override { return "pca-gap-filler"; }
  int num_markers() const override { return M_; }
  void reset() override {}
  void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W) override;

  const Eigen::VectorXd& mean() const { return mu_; }
  const Eigen::MatrixXd& components() const { return U_; }
  int rank() const { return int(U_.cols()); }

 private:
  PcaGapFiller() = default;
  int M_ = 0;
  std::vector<uint8_t> is_alignment_;  // [M]
  Eigen::VectorXd mu_;                 // 3M object-space mean shape
  Eigen::MatrixXd U_;                  // 3M x r
  Eigen::VectorXd prior_;              // r: s2 / lambda_i
  // Per-frame scratch.
  Eigen::MatrixXd A_;
  Eigen::VectorXd b_, z_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  std::vector<double> weights_;
};

}  // namespace fingertrack::eval
