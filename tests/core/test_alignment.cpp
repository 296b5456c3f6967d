// Rigid / similarity alignment (Kabsch / Umeyama) on known transforms.
#include <gmock/gmock.h>

#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>
#include <random>

#include "fingertrack/core/alignment.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"

namespace fingertrack::core {
namespace {

struct Truth {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
  double scale = 1.0;
};

Truth random_transform(std::mt19937& rng, double scale = 1.0) {
  std::normal_distribution<double> n(0, 1);
  Truth tr;
  tr.R = exp_so3(Eigen::Vector3d(n(rng), n(rng), n(rng)));
  tr.t = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.3;
  tr.scale = scale;
  return tr;
}

Eigen::Matrix3Xd random_points(std::mt19937& rng, int n, double spread = 0.1) {
  std::uniform_real_distribution<double> u(-spread, spread);
  Eigen::Matrix3Xd p(3, n);
  for (int i = 0; i < n; ++i) p.col(i) = Eigen::Vector3d(u(rng), u(rng), u(rng));
  return p;
}

Eigen::Matrix3Xd apply(const Truth& tr, const Eigen::Matrix3Xd& p) {
  return ((tr.scale * tr.R * p).colwise() + tr.t).eval();
}

double angle_between(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return rotation_angle_between(Eigen::Quaterniond(A), Eigen::Quaterniond(B));
}

TEST(Alignment, ExactTransformIsRecovered) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const Truth tr = random_transform(rng);
    const Eigen::Matrix3Xd src = random_points(rng, 9);
    const Alignment a = align_points(src, apply(tr, src));
    // (Not angle_between: its acos reads one rounding of the quaternions' dot product as
    // 3e-8 rad.)
    EXPECT_LT((a.R - tr.R).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((a.t - tr.t).norm(), 1e-10);
    EXPECT_EQ(a.scale, 1.0);
    EXPECT_LT(a.rms, 1e-10);
    EXPECT_FALSE(a.reflection_corrected);
    EXPECT_NEAR(a.R.determinant(), 1.0, 1e-12);
  }
}

TEST(Alignment, NoisyPointsGiveNoiseSizedErrors) {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 0.001);  // 1 mm on a 10 cm hand
  const Truth tr = random_transform(rng);
  const Eigen::Matrix3Xd src = random_points(rng, 200);
  Eigen::Matrix3Xd dst = apply(tr, src);
  for (int i = 0; i < dst.cols(); ++i) dst.col(i) += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  const Alignment a = align_points(src, dst);
  EXPECT_LT(angle_between(a.R, tr.R), 0.003);
  EXPECT_LT((a.t - tr.t).norm(), 0.001);
  // The residual RMS is the 3-D noise level sqrt(3) * 1 mm, a little less for the fit.
  EXPECT_NEAR(a.rms, std::sqrt(3.0) * 0.001, 0.0003);
}

TEST(Alignment, WeightsIgnoreZeroWeightOutliers) {
  std::mt19937 rng(3);
  const Truth tr = random_transform(rng);
  const Eigen::Matrix3Xd src = random_points(rng, 6);
  Eigen::Matrix3Xd dst = apply(tr, src);
  dst.col(4) += Eigen::Vector3d(0.5, -0.3, 0.2);  // a grossly wrong marker
  Eigen::VectorXd w = Eigen::VectorXd::Ones(6);
  EXPECT_GT(align_points(src, dst, &w).rms, 0.05);
  w[4] = 0.0;
  const Alignment a = align_points(src, dst, &w);
  EXPECT_LT(angle_between(a.R, tr.R), 1e-9);
  EXPECT_LT(a.rms, 1e-10);
  // Uniform weights equal no weights; a heavier point pulls the fit towards itself.
  w.setConstant(3.0);
  w[4] = 3.0;
  const Alignment u = align_points(src, dst, &w);
  const Alignment none = align_points(src, dst);
  EXPECT_TRUE(u.R.isApprox(none.R, 1e-12));
  EXPECT_NEAR(u.rms, none.rms, 1e-12);
  w[4] = 30.0;
  const Alignment heavy = align_points(src, dst, &w);
  const double r_heavy = (heavy.apply(src.col(4)) - dst.col(4)).norm();
  const double r_none = (none.apply(src.col(4)) - dst.col(4)).norm();
  EXPECT_LT(r_heavy, r_none);
}

TEST(Alignment, ReflectionIsCorrectedToAProperRotation) {
  std::mt19937 rng(4);
  const Eigen::Matrix3Xd src = random_points(rng, 8);
  Eigen::Matrix3Xd dst = src;
  dst.row(2) *= -1.0;  // a mirror image: the best orthogonal map is a reflection
  const Alignment a = align_points(src, dst);
  EXPECT_TRUE(a.reflection_corrected);
  EXPECT_NEAR(a.R.determinant(), 1.0, 1e-12);
  EXPECT_TRUE((a.R * a.R.transpose()).isIdentity(1e-12));
  EXPECT_GT(a.rms, 0.0);
}

TEST(Alignment, WithScaleRecoversTheScale) {
  std::mt19937 rng(5);
  for (double scale : {0.5, 1.0, 1.7}) {
    const Truth tr = random_transform(rng, scale);
    const Eigen::Matrix3Xd src = random_points(rng, 10);
    AlignOptions opt;
    opt.with_scale = true;
    const Alignment a = align_points(src, apply(tr, src), nullptr, opt);
    EXPECT_NEAR(a.scale, scale, 1e-10);
    EXPECT_LT(angle_between(a.R, tr.R), 1e-9);
    EXPECT_LT((a.t - tr.t).norm(), 1e-10);
    EXPECT_LT(a.rms, 1e-10);
    // Rigid fit of the same data leaves a residual when the scale is not 1.
    const Alignment rigid = align_points(src, apply(tr, src));
    if (scale != 1.0) {
      EXPECT_GT(rigid.rms, 1e-3);
    }
  }
}

TEST(Alignment, TooFewPoints) {
  std::mt19937 rng(6);
  const Eigen::Matrix3Xd src = random_points(rng, 4);
  Alignment out;
  EXPECT_EQ(align_points(src.data(), src.data(), nullptr, 2, {}, &out), AlignStatus::kTooFewPoints);
  const double w[4] = {1, 0, 1, 0};  // only two positive weights
  EXPECT_EQ(align_points(src.data(), src.data(), w, 4, {}, &out), AlignStatus::kTooFewPoints);
  const double wn[4] = {1, -1, 1, std::nan("")};  // negative and NaN weights do not count
  EXPECT_EQ(align_points(src.data(), src.data(), wn, 4, {}, &out), AlignStatus::kTooFewPoints);
  try {
    align_points(src.leftCols(2), src.leftCols(2), nullptr, {}, "frame 12");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("frame 12"));
    EXPECT_THAT(e.what(), ::testing::HasSubstr("fewer than 3"));
  }
}

TEST(Alignment, CollinearAndCoincidentAreDegenerate) {
  Eigen::Matrix3Xd line(3, 5);
  for (int i = 0; i < 5; ++i) line.col(i) = Eigen::Vector3d(0.1, 0.2, 0.3) * i + Eigen::Vector3d(1, 0, 0);
  Alignment out;
  EXPECT_EQ(align_points(line.data(), line.data(), nullptr, 5, {}, &out), AlignStatus::kDegenerate);
  // Nearly collinear (1e-7 relative off-line spread) is still degenerate at the default tolerance.
  Eigen::Matrix3Xd nearly = line;
  nearly(2, 2) += 1e-8;
  EXPECT_EQ(align_points(nearly.data(), nearly.data(), nullptr, 5, {}, &out), AlignStatus::kDegenerate);
  const Eigen::Matrix3Xd same = Eigen::Vector3d(0.3, 0.1, 0.2).replicate(1, 4);
  EXPECT_EQ(align_points(same.data(), same.data(), nullptr, 4, {}, &out), AlignStatus::kDegenerate);
  EXPECT_THROW(align_points(same, same), InputError);
  // Three points in a triangle are enough.
  Eigen::Matrix3Xd tri(3, 3);
  tri << 0, 1, 0, 0, 0, 1, 0, 0, 0;
  EXPECT_EQ(align_points(tri.data(), tri.data(), nullptr, 3, {}, &out), AlignStatus::kOk);
  EXPECT_TRUE(out.R.isIdentity(1e-12));
}

TEST(Alignment, NonFinitePointsAreRefusedNotTurnedIntoNaN) {
  std::mt19937 rng(7);
  const Truth tr = random_transform(rng);
  const Eigen::Matrix3Xd src = random_points(rng, 5);
  Eigen::Matrix3Xd dst = apply(tr, src);
  Alignment out;
  out.rms = -1.0;  // sentinel: a failed call must not write
  for (double bad : {std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    Eigen::Matrix3Xd d = dst, s = src;
    d(1, 3) = bad;
    EXPECT_EQ(align_points(src.data(), d.data(), nullptr, 5, {}, &out), AlignStatus::kNonFinite);
    s(2, 0) = bad;
    EXPECT_EQ(align_points(s.data(), dst.data(), nullptr, 5, {}, &out), AlignStatus::kNonFinite);
    const double w[5] = {1, 1, 1, bad, 1};
    EXPECT_EQ(align_points(src.data(), dst.data(), w, 5, {}, &out),
              std::isnan(bad) || bad < 0 ? AlignStatus::kOk : AlignStatus::kNonFinite);
    out.rms = -1.0;
  }
  // A zero weight ignores the point, NaN coordinates included.
  Eigen::Matrix3Xd d = dst;
  d(0, 2) = std::nan("");
  const double w[5] = {1, 1, 0, 1, 1};
  ASSERT_EQ(align_points(src.data(), d.data(), w, 5, {}, &out), AlignStatus::kOk);
  EXPECT_TRUE(out.R.isApprox(tr.R, 1e-9));
  // Finite coordinates so large that the sums overflow.
  Eigen::Matrix3Xd huge = src * 1e200;
  out.rms = -1.0;
  EXPECT_NE(align_points(huge.data(), huge.data(), nullptr, 5, {}, &out), AlignStatus::kOk);
  EXPECT_EQ(out.rms, -1.0);
  try {
    align_points(src, Eigen::Matrix3Xd(d), nullptr, {}, "frame 3");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("frame 3: a point to align on has a NaN"));
  }
}

// The default solver (Horn's quaternion, Newton on the characteristic polynomial, the cheap
// collinearity test) against the reference (Kabsch's SVD, the eigensolver's collinearity
// test) on exact, noisy, weighted, scaled, mirrored and coplanar sets of 3 to 12 points; with
// Newton's default start and with AlignOptions::tight_start (every other trial).
TEST(Alignment, QuaternionSolverAgreesWithSvd) {
  std::mt19937 rng(8);
  std::normal_distribution<double> n01(0, 1);
  std::uniform_real_distribution<double> u01(0, 1);
  AlignOptions fast, ref;
  ref.solver = AlignSolver::kSvd;
  int compared = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 3 + trial % 10;
    const double noise = std::array<double, 4>{0.0, 1e-4, 3e-3, 0.05}[(trial / 10) % 4];
    const Truth tr = random_transform(rng, (trial / 40) % 3 == 2 ? 1.3 : 1.0);
    Eigen::Matrix3Xd src = random_points(rng, n);
    if ((trial / 120) % 4 == 1) src.row(2).setZero();  // coplanar: H has rank 2
    Eigen::Matrix3Xd dst = apply(tr, src);
    for (int i = 0; i < n; ++i) dst.col(i) += noise * Eigen::Vector3d(n01(rng), n01(rng), n01(rng));
    if ((trial / 120) % 4 == 2) dst.row(0) *= -1.0;  // mirror image: the optimum is a reflection
    Eigen::VectorXd w = Eigen::VectorXd::Ones(n);
    if (trial % 3 == 1)
      for (int i = 0; i < n; ++i) w[i] = 0.2 + u01(rng);
    fast.with_scale = ref.with_scale = trial % 5 == 4;
    fast.tight_start = trial % 2 == 1;
    Alignment a, b;
    const AlignStatus sa = align_points(src.data(), dst.data(), w.data(), n, fast, &a);
    const AlignStatus sb = align_points(src.data(), dst.data(), w.data(), n, ref, &b);
    ASSERT_EQ(sa, sb) << "trial " << trial;
    if (sa != AlignStatus::kOk) continue;
    ++compared;
    EXPECT_LT((a.R - b.R).cwiseAbs().maxCoeff(), 1e-10) << "trial " << trial;
    EXPECT_LT((a.t - b.t).norm(), 1e-10) << "trial " << trial;
    EXPECT_NEAR(a.scale, b.scale, 1e-10) << "trial " << trial;
    EXPECT_NEAR(a.rms, b.rms, 1e-12 + 1e-9 * b.rms) << "trial " << trial;
    EXPECT_NEAR(a.R.determinant(), 1.0, 1e-12);
    // Kabsch's reflection flag is decided by rounding for a singular H (coplanar sets, and
    // every set of 3).
    if ((trial / 120) % 4 != 1 && n > 3) {
      EXPECT_EQ(a.reflection_corrected, b.reflection_corrected) << "trial " << trial;
    }
  }
  EXPECT_EQ(compared, 3000);
}

// The collinearity verdict is the reference's on both sides of the tolerance, and a nearly
// ambiguous fit (two singular values of H nearly equal, mirrored) falls back to the SVD.
TEST(Alignment, QuaternionSolverKeepsTheDegeneracyVerdict) {
  AlignOptions fast, ref;
  ref.solver = AlignSolver::kSvd;
  for (double off : {0.0, 1e-9, 1e-6, 5e-5, 1e-4, 2e-4, 1e-3, 1e-2}) {
    Eigen::Matrix3Xd line(3, 5);
    for (int i = 0; i < 5; ++i) line.col(i) = Eigen::Vector3d(0.1, 0.2, 0.3) * (i - 2);
    line(0, 1) += off;
    line(2, 3) -= off;
    Alignment a, b;
    EXPECT_EQ(align_points(line.data(), line.data(), nullptr, 5, fast, &a),
              align_points(line.data(), line.data(), nullptr, 5, ref, &b))
        << "off-line " << off;
  }
  // A regular tetrahedron against its mirror image: H's singular values are equal, the best
  // rotation is not unique (each solver returns one of them, at the same residual).
  Eigen::Matrix3Xd tet(3, 4);
  tet << 1, 1, -1, -1, 1, -1, 1, -1, 1, -1, -1, 1;
  Eigen::Matrix3Xd mirror = tet;
  mirror.row(1) *= -1.0;
  Alignment a, b;
  ASSERT_EQ(align_points(tet.data(), mirror.data(), nullptr, 4, fast, &a), AlignStatus::kOk);
  ASSERT_EQ(align_points(tet.data(), mirror.data(), nullptr, 4, ref, &b), AlignStatus::kOk);
  EXPECT_NEAR(a.rms, b.rms, 1e-12);
  EXPECT_NEAR(a.R.determinant(), 1.0, 1e-12);
}

// AlignCache: align_points's result and status bit for bit, whether the source side is kept
// (same src, weights, options; another dst) or computed again (any of them changed, also in
// place in the same buffer).
TEST(Alignment, CacheGivesAlignPointsResultBitForBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto same_bits = [](const Alignment& a, const Alignment& b) {
    return std::memcmp(a.R.data(), b.R.data(), sizeof(double) * 9) == 0 &&
           std::memcmp(a.t.data(), b.t.data(), sizeof(double) * 3) == 0 &&
           std::memcmp(&a.scale, &b.scale, sizeof(double)) == 0 &&
           std::memcmp(&a.rms, &b.rms, sizeof(double)) == 0 &&
           a.reflection_corrected == b.reflection_corrected;
  };
  AlignCache cache;
  std::vector<double> src, w;
  int n = 0;
  AlignOptions options;
  int kept = 0, statuses[4] = {};
  for (int trial = 0; trial < 3000; ++trial) {
    const double r = u(rng);
    if (trial == 0 || r < 0.2) {  // a new source set (sometimes collinear, NaN, too few)
      n = 1 + int(u(rng) * 10);
      const Eigen::Matrix3Xd p = random_points(rng, n);
      src.assign(p.data(), p.data() + 3 * n);
      if (u(rng) < 0.1)
        for (int i = 0; i < n; ++i) src[3 * i + 1] = src[3 * i + 2] = 2.0 * src[3 * i];
      if (u(rng) < 0.05) src[3 * int(u(rng) * n)] = std::nan("");
      w.assign(n, 1.0);
      for (double& x : w) x = u(rng) < 0.2 ? 0.0 : u(rng);
    } else if (r < 0.3) {
      src[3 * int(u(rng) * n) + 1] += 1e-3;  // in place: the cache must see it
    } else if (r < 0.4) {
      w[int(u(rng) * n)] = u(rng) < 0.5 ? 0.0 : 1.0;
    } else if (r < 0.45) {
      options.with_scale = !options.with_scale;
    } else if (r < 0.47) {
      options.tight_start = !options.tight_start;
    } else if (r < 0.5) {
      options.solver = options.solver == AlignSolver::kSvd ? AlignSolver::kQuaternion : AlignSolver::kSvd;
    } else {
      ++kept;
    }
    const bool unweighted = u(rng) < 0.2;
    const Truth tr = random_transform(rng);
    Eigen::Matrix3Xd dst = apply(tr, Eigen::Map<const Eigen::Matrix3Xd>(src.data(), 3, n));
    dst += 1e-3 * random_points(rng, n);
    if (u(rng) < 0.03) dst(2, int(u(rng) * n)) = std::numeric_limits<double>::infinity();
    Alignment a, b;
    const double* wp = unweighted ? nullptr : w.data();
    const AlignStatus sa = align_points(src.data(), dst.data(), wp, n, options, &a);
    const AlignStatus sb = cache.align(src.data(), dst.data(), wp, n, options, &b);
    ASSERT_EQ(sa, sb) << "trial " << trial;
    ASSERT_TRUE(same_bits(a, b)) << "trial " << trial;
    ++statuses[int(sa)];
  }
  EXPECT_GT(kept, 1000);
  for (int s : statuses) EXPECT_GT(s, 10);  // every status was exercised
}

TEST(Alignment, StatusStrings) {
  EXPECT_STREQ(to_string(AlignStatus::kOk), "ok");
  EXPECT_THAT(to_string(AlignStatus::kDegenerate), ::testing::HasSubstr("collinear"));
}

}  // namespace
}  // namespace fingertrack::core
