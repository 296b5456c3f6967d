#pragma once
// sin and cos of one double together, without libm: glibc's sincos saves and restores the
// rounding mode on every call, which was 2/3 of its cost in the finger post-processing (perf,
// bench_runtime's frames; ~100 calls per frame). fdlibm's kernels on [-pi/4, pi/4] after a
// two-term Cody-Waite reduction by pi/2: within 1-2 ulp of libm (tests/runtime/
// test_fast_trig.cpp). Beyond |x| = 1e5 (or NaN / infinite) it calls libm. Private to the
// runtime.
#include <Eigen/Core>
#include <cmath>

namespace fingertrack::runtime::detail {

inline void sin_cos(double x, double* s, double* c) {
  if (!(std::abs(x) < 1e5)) {
    *s = std::sin(x);
    *c = std::cos(x);
    return;
  }
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Hi = 1.57079632673412561417e+00;  // first 33 bits of pi/2
  constexpr double kPio2Lo = 6.07710050650619224932e-11;  // pi/2 - kPio2Hi
  const double k = std::nearbyint(x * kTwoOverPi);
  const double r = (x - k * kPio2Hi) - k * kPio2Lo;
  const double z = r * r;
  const double sr =
      r + z * r *
              (-1.66666666666666324348e-01 +
               z * (8.33333333332248946124e-03 +
                    z * (-1.98412698298579493134e-04 +
                         z * (2.75573137070700676789e-06 +
                              z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const double cr_poly =
      z * z *
      (4.16666666666666019037e-02 +
       z * (-1.38888888888741095749e-03 +
            z * (2.48015872894767294178e-05 +
                 z * (-2.75573143513906633035e-07 +
                      z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
  const double cr = 1.0 - (0.5 * z - cr_poly);
  switch (static_cast<long>(k) & 3) {
    case 0: *s = sr; *c = cr; break;
    case 1: *s = cr; *c = -sr; break;
    case 2: *s = -sr; *c = -cr; break;
    default: *s = -cr; *c = sr; break;
  }
}

// core's axis_rotation<double> with sin_cos.
inline Eigen::Matrix3d axis_rotation_fast(int axis, double angle) {
  double s, c;
  sin_cos(angle, &s, &c);
  Eigen::Matrix3d R;
  switch (axis) {
    case 0: R << 1, 0, 0, 0, c, -s, 0, s, c; break;
    case 1: R << c, 0, s, 0, 1, 0, -s, 0, c; break;
    default: R << c, -s, 0, s, c, 0, 0, 0, 1; break;
  }
  return R;
}

}  // namespace fingertrack::runtime::detail
