#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "../../libs/runtime/src/fast_trig.h"
#include "fingertrack/core/rotation.h"

namespace fingertrack::runtime::detail {
namespace {

// Within 2 ulp of libm (of 1 for the result's magnitude near 0: an absolute 2.3e-16) over
// joint angles, line-search trials and the reduction's quadrant boundaries; libm beyond.
TEST(FastTrig, SinCosAgreesWithLibm) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> wide(-40.0, 40.0), narrow(-4.0, 4.0);
  double worst = 0.0;
  auto check = [&](double x) {
    double s, c;
    sin_cos(x, &s, &c);
    const double es = std::sin(x), ec = std::cos(x);
    const double tol_s = 2.0 * std::max(std::abs(es), 0.125) * std::numeric_limits<double>::epsilon();
    const double tol_c = 2.0 * std::max(std::abs(ec), 0.125) * std::numeric_limits<double>::epsilon();
    EXPECT_NEAR(s, es, tol_s) << "sin " << x;
    EXPECT_NEAR(c, ec, tol_c) << "cos " << x;
    worst = std::max({worst, std::abs(s - es), std::abs(c - ec)});
  };
  for (int i = 0; i < 200000; ++i) check(i % 2 ? wide(rng) : narrow(rng));
  for (int k = -8; k <= 8; ++k)
    for (double d : {-1e-9, -1e-15, 0.0, 1e-15, 1e-9}) {
      check(k * M_PI_4 + d);
      check(k * M_PI_2 + d);
    }
  for (double x : {0.0, -0.0, 1e-300, 5e-324, 99999.0, -99999.0}) check(x);
  std::printf("largest difference from libm: %.3g\n", worst);
  for (double x : {1e5, 1e300, std::numeric_limits<double>::infinity(), std::nan("")}) {
    double s, c;
    sin_cos(x, &s, &c);
    EXPECT_EQ(std::isnan(s), std::isnan(std::sin(x)));
    if (!std::isnan(s)) {
      EXPECT_EQ(s, std::sin(x));
      EXPECT_EQ(c, std::cos(x));
    }
  }
}

TEST(FastTrig, AxisRotationMatchesCore) {
  for (int axis = 0; axis < 3; ++axis)
    for (double a : {-3.0, -1.2, 0.0, 0.4, 1.5707963267948966, 2.9}) {
      EXPECT_LT((axis_rotation_fast(axis, a) - core::axis_rotation(axis, a)).cwiseAbs().maxCoeff(), 5e-16)
          << axis << " " << a;
    }
}

}  // namespace
}  // namespace fingertrack::runtime::detail
