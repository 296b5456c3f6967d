#pragma once
// Weighted rigid (optionally similarity) alignment of corresponding point sets
// (Kabsch / Umeyama), without heap allocation so the runtime can call it per frame.
#include <Eigen/Core>
#include <string>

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

// Convenience overload; throws InputError(where, ...) on a degenerate set.
Alignment align_points(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                       const Eigen::VectorXd* weights = nullptr,
                       const AlignOptions& options = {}, const std::string& where = "alignment");

}  // namespace fingertrack::core
