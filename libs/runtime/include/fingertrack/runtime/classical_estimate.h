#pragma once
// The classical estimate of hidden markers, streaming, one frame at a time, no allocation per
// frame after construction. One implementation for the Tracker's classical blend
// (ClassicalBlend in model_bundle.h, world space, float frames) and evaluate's
// affine-combination baseline (eval, world space, double): with a blend weight of 0 the
// tracker reports what the baseline does.
//
// AffineFiller (the reference demo's LinearOcclusionPredictor): when the visible set changes,
// each hidden marker is expressed as an affine combination of the visible ones on the
// reference frame, y = sum_j w_j x_j with sum_j w_j = 1, and those weights are applied to the
// visible markers of the following frames. The reference frame is the filler's own previous
// output (observed or predicted; a marker without one keeps its latest), which is the last
// complete frame when the occlusion begins after one. Predictions thus feed later fits: exact
// chains stay exact, errors propagate (reference behaviour). The weights are the
// least-squares, minimum-norm solution: w = 1/N + D^+ (y - c), with c the centroid and D the
// centred 3 x N matrix of the visible markers (D's rows are orthogonal to the all-ones
// vector, so the sum constraint holds exactly). Exact under any affine (so any rigid) motion
// when >= 4 visible markers are not coplanar; with 3 it keeps the in-plane part. Until every
// marker has been known once: NaN. The weights are invariant under a rigid motion of the
// reference and sum to 1, so a complete reference gives the same estimate (rigidly moved)
// whether the filler is fed world positions or each frame's object space; a reference
// gathered from several frames (markers last known at different times) does not, so the
// tracker feeds it world positions, as evaluate's baseline.
//
// The fit and the sums run in double whatever the input type (a 3 x 3 pseudo-inverse of
// nearly coplanar markers is ill-conditioned in float).
#include <Eigen/Core>
#include <cstdint>
#include <vector>


namespace fingertrack::runtime {

class AffineFiller {
 public:
  AffineFiller() = default;
  explicit AffineFiller(int num_markers);  // allocates everything the frames need
  int num_markers() const { return M_; }
  // Forgets the reference and the weights (a new stream).
  void reset();
  // One frame. p: 3M positions (those of hidden markers are ignored); visible: M flags, the
  // visible ones with finite positions; out: 3M, visible markers copied, hidden ones predicted
  // or NaN (no reference yet). Refits the weights when the visible set differs from the one
  // they were fitted for. predict() leaves the reference unchanged: commit(out) makes this
  // frame the next reference (step = predict + commit).
  void predict(const double* p, const uint8_t* visible, double* out);
  void predict(const float* p, const uint8_t* visible, float* out);
  void commit(const double* out);
  void commit(const float* out);
  void step(const double* p, const uint8_t* visible, double* out) {
    predict(p, visible, out);
    commit(out);
  }
  // Weights of one target as an affine combination of N source points (3 x N) into w (N
  // values): they sum to 1 exactly.
  static void affine_weights(const Eigen::Ref<const Eigen::Matrix3Xd>& sources,
                             const Eigen::Vector3d& target, double* w);
  // After predict() of a frame with a hidden marker and an estimate: the RMS distance (m) of
  // the visible markers from the best affine map of their positions in the fit's reference
  // frame, i.e. how far the visible part of the hand has deformed non-affinely since the
  // weights were fitted (the affine estimate's own error grows with it; +inf with 4 or fewer
  // visible markers, which any affine map fits: no evidence, and an extrapolating fit). NaN
  // otherwise.
  double deformation_m() const { return deformation_m_; }

 private:
  void refit(const uint8_t* visible);
  int M_ = 0;
  bool has_reference_ = false, weights_valid_ = false;
  std::vector<double> reference_;     // 3M, each marker's latest known output
  std::vector<uint8_t> fitted_set_;   // visible set the weights were fitted for
  Eigen::MatrixXd weights_;           // M x M: row = hidden marker, column = visible marker
  Eigen::Matrix3Xd sources_;          // scratch 3 x M
  std::vector<double> w_;             // scratch M
  std::vector<double> p_, out_;       // scratch 3M (float frames)
  int n_sources_ = 0;                 // visible markers of the fit (columns of sources_)
  double deformation_m_ = 0.0;
  Eigen::Matrix3Xd current_;          // scratch 3 x M: the visible markers of this frame
  // The fit's sources: centroid and the eigenvectors and inverted eigenvalues of their
  // scatter (refit), reused by every predict() until the next refit.
  Eigen::Vector3d fit_c_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d fit_V_ = Eigen::Matrix3d::Zero();
  Eigen::Vector3d fit_inv_lambda_ = Eigen::Vector3d::Zero();
};

}  // namespace fingertrack::runtime
