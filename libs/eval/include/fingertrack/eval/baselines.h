#pragma once
// Classical gap fillers, run as the runtime would run a marker predictor: streaming, causal,
// one frame at a time, preallocated (no allocation per frame once constructed).
//
// Every filler copies visible markers through unchanged and writes a position for each
// occluded marker it can predict; one it cannot (no history yet) is written as NaN, which the
// evaluation counts as "unpredicted" instead of scoring it.
#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/runtime/classical_estimate.h"

namespace fingertrack::eval {

class MarkerFiller {
 public:
  virtual ~MarkerFiller() = default;
  virtual std::string name() const = 0;
  virtual int num_markers() const = 0;
  // Start of a new stream (a new session): forget all history.
  virtual void reset() = 0;
  // One frame at time t (seconds). p_W: 3M metres (values of invisible markers are ignored);
  // visible: M flags; out_p_W: 3M, visible markers copied, occluded ones predicted or NaN.
  virtual void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W) = 0;
};

// Holds each occluded marker at its last observed position.
class LastKnownPosition final : public MarkerFiller {
 public:
  explicit LastKnownPosition(int num_markers);
  std::string name() const override { return "last-known-position"; }
  int num_markers() const override { return M_; }
  void reset() override;
  void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W) override;

 private:
  int M_;
  std::vector<double> last_;  // 3M, NaN until first seen
};

// The reference demo's moving-average predictor: each marker keeps the velocities of its last
// `window` visible frames (finite differences against the previous frame's output, so a
// marker that reappears continues from its prediction); an occluded marker moves on from its
// previous output by the mean velocity times the frame interval. Exact on constant velocity.
class MovingAverageVelocity final : public MarkerFiller {
 public:
  MovingAverageVelocity(int num_markers, int window = 20);
  std::string name() const override { return "moving-average-velocity"; }
  int num_markers() const override { return M_; }
  void reset() override;
  void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W) override;

 private:
  int M_, window_;
  bool has_prev_ = false;
  double prev_t_ = 0.0;
  std::vector<double> prev_;      // 3M previous output (NaN when unknown)
  std::vector<double> ring_;      // M x window x 3 velocities (m/s)
  std::vector<int> ring_count_, ring_head_;
};

// Affine-combination filler (the reference demo's LinearOcclusionPredictor): the runtime's
// AffineFiller (fingertrack/runtime/classical_estimate.h, which documents the rule) on the
// world positions. Until every marker has been known once: NaN.
class AffineCombination final : public MarkerFiller {
 public:
  explicit AffineCombination(int num_markers);
  std::string name() const override { return "affine-combination"; }
  int num_markers() const override { return filler_.num_markers(); }
  void reset() override { filler_.reset(); }
  void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W) override;

  // Weights of one target as an affine combination of N source points (3 x N): w (N) sums to
  // 1 exactly. Exposed for tests.
  static Eigen::VectorXd affine_weights(const Eigen::Matrix3Xd& sources, const Eigen::Vector3d& target);

 private:
  runtime::AffineFiller filler_;
  std::vector<uint8_t> vis_;  // M, visible with finite coordinates
};

}  // namespace fingertrack::eval
