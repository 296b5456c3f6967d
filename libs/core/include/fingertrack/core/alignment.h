#pragma once
// Weighted rigid (optionally similarity) alignment of corresponding point sets
// (Kabsch / Umeyama), without heap allocation so the runtime can call it per frame.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace fingertrack::core {

enum class AlignStatus {
  kOk,
  kTooFewPoints,  // fewer than 3 points with positive weight
  kDegenerate,    // the weighted points are collinear or coincident
  kNonFinite,     // a point with positive weight has a NaN / infinite coordinate
};
const char* to_string(AlignStatus status);

// How the rotation is solved. kQuaternion (default): Horn's quaternion, the largest eigenvalue
// of his 4 x 4 matrix by Newton's method on its characteristic polynomial (a few hundred
// flops, no iteration over matrices); it falls back to kSvd when that eigenvalue is nearly
// double (a nearly ambiguous fit) or the sums are not finite. kSvd: Kabsch's SVD, the
// reference. The two agree to ~1e-12 (tests/core/test_alignment.cpp).
enum class AlignSolver { kQuaternion, kSvd };

struct AlignOptions {
  // Estimate a uniform scale as well (Umeyama); default rigid.
  bool with_scale = false;
  AlignSolver solver = AlignSolver::kQuaternion;
  // Points whose spread perpendicular to their main direction is below this fraction of
  // the spread along it count as collinear.
  double collinear_tolerance = 1e-4;
  // kQuaternion: start Newton's method from the tighter bound sqrt(var_src var_dst) (~2
  // iterations instead of ~9 for a near-rigid fit of 3 points). The rotation moves within
  // rounding (~1e-16) of the default start's; off by default because a solver with local
  // minima downstream (evaluate's markers-only IK) can amplify that. The runtime's per-frame
  // fits set it (docs/results/runtime-speed.md, round 4).
  bool tight_start = false;
};

// dst ~= scale * R * src + t.
struct Alignment {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;
  double rms = 0.0;                 // weighted RMS of the residuals, in the units of dst
  bool reflection_corrected = false;  // the unconstrained optimum was a reflection
  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
};

// src, dst: n points each (column i of a 3 x n map, or contiguous x,y,z triples).
// weights: n values >= 0, or nullptr for all ones; a zero weight ignores the point (its
// coordinates are not read, NaN is fine). On any status but kOk, *out is left untouched.
AlignStatus align_points(const double* src_xyz, const double* dst_xyz, const double* weights,
                         int n, const AlignOptions& options, Alignment* out);

// align_points for many dst sets on one src set (the runtime's template per visible set): what
// depends only on src, the weights and the options (their centroid, scatter, degeneracy
// verdict, variance) is kept from the last call while they are the same bit for bit, and
// computed again when they differ. The same result and status as align_points, bit for bit.
// Allocates only when n grows beyond what it has held or was constructed for.
class AlignCache {
 public:
  AlignCache() = default;
  // Room for n points, so that no call up to n allocates (the runtime's per-frame path).
  explicit AlignCache(int n) {
    src_.reserve(3 * size_t(n));
    w_.reserve(size_t(n));
  }
  AlignStatus align(const double* src_xyz, const double* dst_xyz, const double* weights, int n,
                    const AlignOptions& options, Alignment* out);

  // The source side's sums (an implementation detail, public for alignment.cpp's helpers).
  struct Source {
    AlignStatus status = AlignStatus::kTooFewPoints;  // kOk, or what align_points returns
    double wsum = 0.0, var_src = 0.0;
    Eigen::Vector3d cs = Eigen::Vector3d::Zero();  // weighted centroid of src
  };

 private:
  std::vector<double> src_, w_;  // the last call's src and weights (w_ empty: nullptr)
  int n_ = -1;
  AlignOptions options_;
  Source source_;
};

// Convenience overload; throws InputError(where, ...) on a degenerate set.
Alignment align_points(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                       const Eigen::VectorXd* weights = nullptr,
                       const AlignOptions& options = {}, const std::string& where = "alignment");

}  // namespace fingertrack::core
