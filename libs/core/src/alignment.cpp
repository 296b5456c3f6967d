#include "fingertrack/core/alignment.h"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>

#include "fingertrack/core/error.h"

namespace fingertrack {

const char* to_string(AlignStatus status) {
  switch (status) {
    case AlignStatus::kOk: return "ok";
    case AlignStatus::kTooFewPoints: return "fewer than 3 points to align on";
    case AlignStatus::kDegenerate: return "the points to align on are collinear or coincident";
    case AlignStatus::kNonFinite: return "a point to align on has a NaN or infinite coordinate";
  }
  return "unknown";
}

AlignStatus align_points(const double* src_xyz, const double* dst_xyz, const double* weights,
                         int n, const AlignOptions& options, Alignment* out) {
  FT_ASSERT(out != nullptr, "align_points needs an output");
  double wsum = 0.0;
  int used = 0;
  Eigen::Vector3d cs = Eigen::Vector3d::Zero(), cd = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w > 0.0)) continue;
    const Eigen::Map<const Eigen::Vector3d> a(src_xyz + 3 * i), b(dst_xyz + 3 * i);
    // One NaN would turn R and t into NaN with status kOk; an infinite weight likewise.
    if (!std::isfinite(w) || !a.allFinite() || !b.allFinite()) return AlignStatus::kNonFinite;
    ++used;
    wsum += w;
    cs += w * a;
    cd += w * b;
  }
  if (used < 3) return AlignStatus::kTooFewPoints;
  cs /= wsum;
  cd /= wsum;

  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  // cross-covariance src -> dst
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();  // scatter of src, for the degeneracy test
  double var_src = 0.0;
  for (int i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w > 0.0)) continue;
    const Eigen::Vector3d a = Eigen::Map<const Eigen::Vector3d>(src_xyz + 3 * i) - cs;
    const Eigen::Vector3d b = Eigen::Map<const Eigen::Vector3d>(dst_xyz + 3 * i) - cd;
    H += w * a * b.transpose();
    S += w * a * a.transpose();
    var_src += w * a.squaredNorm();
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S, Eigen::EigenvaluesOnly);
  const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
  const double tol = options.collinear_tolerance;
  if (!(lambda[2] > 0.0) || lambda[1] <= tol * tol * lambda[2]) return AlignStatus::kDegenerate;

  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Vector3d d(1.0, 1.0, 1.0);
  if ((V * U.transpose()).determinant() < 0.0) d[2] = -1.0;
  Alignment res;
  res.reflection_corrected = d[2] < 0.0;
  res.R = V * d.asDiagonal() * U.transpose();
  res.scale = options.with_scale ? svd.singularValues().dot(d) / var_src : 1.0;
  res.t = cd - res.scale * res.R * cs;

  double err = 0.0;
  for (int i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w > 0.0)) continue;
    const Eigen::Vector3d r = res.apply(Eigen::Map<const Eigen::Vector3d>(src_xyz + 3 * i)) -
                              Eigen::Map<const Eigen::Vector3d>(dst_xyz + 3 * i);
    err += w * r.squaredNorm();
  }
  res.rms = std::sqrt(err / wsum);
  // Finite but huge coordinates (~1e154 and beyond) overflow the squared sums.
  if (!res.R.allFinite() || !res.t.allFinite() || !std::isfinite(res.scale) ||
      !std::isfinite(res.rms))
    return AlignStatus::kNonFinite;
  *out = res;
  return AlignStatus::kOk;
}

Alignment align_points(const Eigen::Matrix3Xd& src, const Eigen::Matrix3Xd& dst,
                       const Eigen::VectorXd* weights, const AlignOptions& options,
                       const std::string& where) {
  FT_ASSERT(src.cols() == dst.cols(), "point sets differ in size: ", src.cols(), " vs ", dst.cols());
  FT_ASSERT(!weights || weights->size() == src.cols(), "weights have the wrong size");
  Alignment out;
  const AlignStatus st = align_points(src.data(), dst.data(), weights ? weights->data() : nullptr,
                                      int(src.cols()), options, &out);
  if (st != AlignStatus::kOk) throw InputError(where, to_string(st));
  return out;
}

}  // namespace fingertrack
