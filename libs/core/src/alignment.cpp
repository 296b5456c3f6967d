#include "fingertrack/core/alignment.h"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "fingertrack/core/error.h"

namespace fingertrack::core {

const char* to_string(AlignStatus status) {
  switch (status) {
    case AlignStatus::kOk: return "ok";
    case AlignStatus::kTooFewPoints: return "fewer than 3 points to align on";
    case AlignStatus::kDegenerate: return "the points to align on are collinear or coincident";
    case AlignStatus::kNonFinite: return "a point to align on has a NaN or infinite coordinate";
  }
  return "unknown";
}

namespace {

// Whether the scatter S (3 x 3, positive semi-definite) certainly passes the degeneracy test
// lambda_1 > tau lambda_2 (ascending eigenvalues), without an eigensolver: c1, the sum of the
// principal 2 x 2 minors, is lambda_0 lambda_1 + lambda_0 lambda_2 + lambda_1 lambda_2, at
// most 3 lambda_1 lambda_2, and lambda_2 <= trace, so lambda_1 / lambda_2 >= c1 / (3 trace^2).
// The factor 2 absorbs rounding (c1 is exact to ~1e-15 trace^2). False: not certain (the
// caller runs the eigensolver, whose verdict is the reference), also for NaN / overflow.
bool clearly_not_collinear(const Eigen::Matrix3d& S, double tau) {
  const double tr = S.trace();
  const double c1 = S(0, 0) * S(1, 1) - S(0, 1) * S(0, 1) + S(0, 0) * S(2, 2) -
                    S(0, 2) * S(0, 2) + S(1, 1) * S(2, 2) - S(1, 2) * S(1, 2);
  return tr > 0.0 && c1 > 6.0 * tau * tr * tr;
}

// Kabsch: H = U S V^T, R = V diag(1, 1, d) U^T with d = det(V U^T) (a proper rotation).
// *sd: trace(D Sigma), Umeyama's scale numerator.
void rotation_svd(const Eigen::Matrix3d& H, Eigen::Matrix3d* R, bool* reflected, double* sd) {
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d U = svd.matrixU(), V = svd.matrixV();
  Eigen::Vector3d d(1.0, 1.0, 1.0);
  if ((V * U.transpose()).determinant() < 0.0) d[2] = -1.0;
  *reflected = d[2] < 0.0;
  *R = V * d.asDiagonal() * U.transpose();
  *sd = svd.singularValues().dot(d);
}

// Determinant of the 3 x 3 matrix left of A when row r and column c are removed.
double minor3(const Eigen::Matrix4d& A, int r, int c) {
  int rows[3], cols[3];
  for (int i = 0, k = 0; i < 4; ++i) if (i != r) rows[k++] = i;
  for (int i = 0, k = 0; i < 4; ++i) if (i != c) cols[k++] = i;
  auto a = [&](int i, int j) { return A(rows[i], cols[j]); };
  return a(0, 0) * (a(1, 1) * a(2, 2) - a(1, 2) * a(2, 1)) -
         a(0, 1) * (a(1, 0) * a(2, 2) - a(1, 2) * a(2, 0)) +
         a(0, 2) * (a(1, 0) * a(2, 1) - a(1, 1) * a(2, 0));
}

// Horn (1987): R maximises sum b . R a = q^T N q over unit quaternions q, N (4 x 4, traceless,
// symmetric) built from H = sum a b^T; q is the eigenvector of N's largest eigenvalue
// lambda = s1 + s2 + d s3 (the singular values of H, d as in Kabsch). lambda: Newton's method
// on det(N - x I) = x^4 + c2 x^2 + c1 x + c0 from above (beyond its largest root a polynomial
// with real roots is increasing and convex, so the iterates decrease to it), from the lower
// of two upper bounds: sqrt(3) |H|_F, and (AlignOptions::tight_start) `bound` = sqrt(var_src
// var_dst) (Cauchy-Schwarz on sum w b . R a) times 1 + 1e-9 against rounding (NaN: unused).
// The second is lambda to rounding for a rigid fit: 2 iterations instead of ~9 from the first
// for 3 points (6.5 for 9), 3.6 with 1 mm of noise on 5 cm. q: the column of
// adj(N - lambda I) = prod_{i != max} (lambda_i - lambda) q q^T with the largest diagonal entry
// (|q_j| >= 1/2). False when that entry is small against |H|^3 (the two largest eigenvalues
// nearly equal: the SVD is no better conditioned, but it is the reference) or anything is
// not finite.
bool rotation_quaternion(const Eigen::Matrix3d& H, double bound, Eigen::Matrix3d* R,
                         bool* reflected) {
  const double xx = H(0, 0), xy = H(0, 1), xz = H(0, 2), yx = H(1, 0), yy = H(1, 1),
               yz = H(1, 2), zx = H(2, 0), zy = H(2, 1), zz = H(2, 2);
  Eigen::Matrix4d N;
  N << xx + yy + zz, yz - zy, zx - xz, xy - yx,
       yz - zy, xx - yy - zz, xy + yx, zx + xz,
       zx - xz, xy + yx, -xx + yy - zz, yz + zy,
       xy - yx, zx + xz, yz + zy, -xx - yy + zz;
  const double h2 = H.squaredNorm(), detH = H.determinant();
  const double c2 = -2.0 * h2, c1 = -8.0 * detH, c0 = N.determinant();
  const double scale = std::sqrt(h2);
  if (!(scale > 0.0) || !std::isfinite(scale) || !std::isfinite(c0)) return false;
  double lambda = std::sqrt(3.0) * scale;
  if (bound * (1.0 + 1e-9) < lambda) lambda = bound * (1.0 + 1e-9);  // false for NaN
  for (int it = 0; it < 60; ++it) {
    const double l2 = lambda * lambda;
    const double p = (l2 + c2) * l2 + c1 * lambda + c0;
    const double dp = (4.0 * l2 + 2.0 * c2) * lambda + c1;
    if (!(dp > 0.0)) break;  // at the root to rounding (or a double root)
    const double step = p / dp;
    lambda -= step;
    if (!(std::abs(step) > 1e-15 * scale)) break;
  }
  Eigen::Matrix4d A = N;
  A.diagonal().array() -= lambda;
  int j = 0;
  double best = 0.0;
  for (int k = 0; k < 4; ++k) {
    const double m = std::abs(minor3(A, k, k));
    if (m > best) {
      best = m;
      j = k;
    }
  }
  // |adj_jj| ~ gap * 4 s1^2 * q_j^2 (gap: the distance to the second eigenvalue): below
  // 1e-6 |H|^3 the rotation's error (~1e-16 |H| / gap) would exceed ~1e-10.
  if (!(best > 1e-6 * scale * scale * scale)) return false;
  Eigen::Vector4d q;
  for (int i = 0; i < 4; ++i) q[i] = ((i + j) % 2 ? -1.0 : 1.0) * minor3(A, j, i);
  q.normalize();
  if (!q.allFinite()) return false;
  *R = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
  // As Kabsch's d: det(V U^T) = sign(det H) (rounding decides for a singular H in both).
  *reflected = detH < 0.0;
  return true;
}

// What align_points needs of src and the weights alone: the centroid, the variance and the
// degeneracy verdict (status kOk, or the status align_points returns whatever dst is, except
// that a non-finite dst takes precedence over kTooFewPoints / kDegenerate).
AlignCache::Source source_sums(const double* src_xyz, const double* weights, int n,
                               const AlignOptions& options) {
  AlignCache::Source s;
  int used = 0;
  Eigen::Vector3d cs = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w > 0.0)) continue;
    const Eigen::Map<const Eigen::Vector3d> a(src_xyz + 3 * i);
    // One NaN would turn R and t into NaN with status kOk; an infinite weight likewise.
    if (!std::isfinite(w) || !a.allFinite()) {
      s.status = AlignStatus::kNonFinite;
      return s;
    }
    ++used;
    s.wsum += w;
    cs += w * a;
  }
  if (used < 3) {
    s.status = AlignStatus::kTooFewPoints;
    return s;
  }
  cs /= s.wsum;
  s.cs = cs;
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();  // scatter of src, for the degeneracy test
  for (int i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w > 0.0)) continue;
    const Eigen::Vector3d a = Eigen::Map<const Eigen::Vector3d>(src_xyz + 3 * i) - cs;
    S += w * a * a.transpose();
    s.var_src += w * a.squaredNorm();
  }
  s.status = AlignStatus::kOk;
  const double tol = options.collinear_tolerance;
  if (options.solver == AlignSolver::kSvd || !clearly_not_collinear(S, tol * tol)) {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(S, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d lambda = eig.eigenvalues();  // ascending
    if (!(lambda[2] > 0.0) || lambda[1] <= tol * tol * lambda[2])
      s.status = AlignStatus::kDegenerate;
  }
  return s;
}

// The rest of align_points, on src's sums.
AlignStatus align_on(const double* src_xyz, const double* dst_xyz, const double* weights, int n,
                     const AlignCache::Source& s, const AlignOptions& options, Alignment* out) {
  if (s.status == AlignStatus::kNonFinite) return s.status;
  Eigen::Vector3d cd = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w > 0.0)) continue;
    const Eigen::Map<const Eigen::Vector3d> b(dst_xyz + 3 * i);
    if (!b.allFinite()) return AlignStatus::kNonFinite;
    cd += w * b;
  }
  if (s.status != AlignStatus::kOk) return s.status;
  cd /= s.wsum;
  const Eigen::Vector3d& cs = s.cs;

  // Cross-covariance src -> dst, H(r, c) += (w a_r) b_c: Eigen's outer product term by term,
  // in scalars that stay in registers (the 3 x 3 accumulator went through the stack).
  double h[3][3] = {};
  double var_dst = 0.0;
  for (int i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w > 0.0)) continue;
    const Eigen::Vector3d a = Eigen::Map<const Eigen::Vector3d>(src_xyz + 3 * i) - cs;
    const Eigen::Vector3d b = Eigen::Map<const Eigen::Vector3d>(dst_xyz + 3 * i) - cd;
    for (int r = 0; r < 3; ++r) {
      const double wa = w * a[r];
      for (int c = 0; c < 3; ++c) h[r][c] += wa * b[c];
    }
    var_dst += w * b.squaredNorm();
  }
  Eigen::Matrix3d H;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) H(r, c) = h[r][c];

  Alignment res;
  // Umeyama's scale: trace(D Sigma) = trace(R H), the maximised correlation.
  double sd = 0.0;
  if (options.solver == AlignSolver::kQuaternion &&
      rotation_quaternion(H,
                          options.tight_start ? std::sqrt(s.var_src * var_dst)
                                              : std::numeric_limits<double>::quiet_NaN(),
                          &res.R, &res.reflection_corrected))
    sd = (res.R * H).trace();
  else
    rotation_svd(H, &res.R, &res.reflection_corrected, &sd);
  res.scale = options.with_scale ? sd / s.var_src : 1.0;
  res.t = cd - res.scale * res.R * cs;

  double err = 0.0;
  for (int i = 0; i < n; ++i) {
    const double w = weights ? weights[i] : 1.0;
    if (!(w > 0.0)) continue;
    const Eigen::Vector3d r = res.apply(Eigen::Map<const Eigen::Vector3d>(src_xyz + 3 * i)) -
                              Eigen::Map<const Eigen::Vector3d>(dst_xyz + 3 * i);
    err += w * r.squaredNorm();
  }
  res.rms = std::sqrt(err / s.wsum);
  // Finite but huge coordinates (~1e154 and beyond) overflow the squared sums.
  if (!res.R.allFinite() || !res.t.allFinite() || !std::isfinite(res.scale) ||
      !std::isfinite(res.rms))
    return AlignStatus::kNonFinite;
  *out = res;
  return AlignStatus::kOk;
}

bool same_options(const AlignOptions& a, const AlignOptions& b) {
  return a.with_scale == b.with_scale && a.solver == b.solver && a.tight_start == b.tight_start &&
         std::memcmp(&a.collinear_tolerance, &b.collinear_tolerance, sizeof(double)) == 0;
}

}  // namespace

AlignStatus align_points(const double* src_xyz, const double* dst_xyz, const double* weights,
                         int n, const AlignOptions& options, Alignment* out) {
  FT_ASSERT(out != nullptr, "align_points needs an output");
  return align_on(src_xyz, dst_xyz, weights, n, source_sums(src_xyz, weights, n, options),
                  options, out);
}

AlignStatus AlignCache::align(const double* src_xyz, const double* dst_xyz, const double* weights,
                              int n, const AlignOptions& options, Alignment* out) {
  FT_ASSERT(out != nullptr, "AlignCache::align needs an output");
  // Bitwise comparisons: a NaN source coordinate (weight 0, or the kNonFinite verdict) matches
  // itself.
  const size_t nd = size_t(std::max(n, 0));
  const bool same =
      n == n_ && same_options(options, options_) && (weights != nullptr) == !w_.empty() &&
      (nd == 0 || std::memcmp(src_xyz, src_.data(), 3 * nd * sizeof(double)) == 0) &&
      (!weights || nd == 0 || std::memcmp(weights, w_.data(), nd * sizeof(double)) == 0);
  if (!same) {
    src_.assign(src_xyz, src_xyz + 3 * nd);
    if (weights)
      w_.assign(weights, weights + nd);
    else
      w_.clear();
    n_ = n;
    options_ = options;
    source_ = source_sums(src_xyz, weights, n, options);
  }
  return align_on(src_xyz, dst_xyz, weights, n, source_, options, out);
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

}  // namespace fingertrack::core
