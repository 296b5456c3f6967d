#pragma once
// Deterministic random numbers for the simulator. The engine is std::mt19937_64, whose
// output sequence the C++ standard fixes; the distributions are written here (the
// standard library's distributions, std::normal_distribution in particular, differ between
// libstdc++ and libc++). Results are bit-identical for a seed on one toolchain; across
// toolchains they may differ in the last bits of std::log / std::sqrt / std::cos only.
#include <cmath>
#include <cstdint>
#include <random>

// Sub-stream seeds (session i, stream k) come from mix_seeds, so results never depend on
// how sessions are spread over threads.
#include "fingertrack/core/hash.h"

namespace fingertrack::sim {

class Rng {
 public:
  explicit Rng(uint64_t seed = 1) : engine_(seed) {}

  uint64_t next_u64() { return engine_(); }
  // Uniform in [0, 1) with 53 random bits.
  double uniform() { return double(engine_() >> 11) * (1.0 / 9007199254740992.0); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [0, n), n > 0 (Lemire's multiply-shift; bias < n / 2^64).
  int uniform_int(int n) {
    return int((unsigned __int128)(engine_()) * (unsigned __int128)(uint64_t(n)) >> 64);
  }
  bool bernoulli(double p) { return uniform() < p; }
  // Standard normal by Marsaglia's polar method (pairs; the second value is cached).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u, v, s;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double f = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * f;
    has_spare_ = true;
    return u * f;
  }
  double normal(double mean, double stddev) { return mean + stddev * normal(); }
  // Exponential with the given mean.
  double exponential(double mean) { return -mean * std::log(1.0 - uniform()); }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

// Minimum-jerk profile s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 for tau in [0, 1]
// (zero velocity and acceleration at both ends, Flash & Hogan 1985).
inline double min_jerk(double tau) {
  if (tau <= 0.0) return 0.0;
  if (tau >= 1.0) return 1.0;
  const double t3 = tau * tau * tau;
  return t3 * (10.0 + tau * (-15.0 + 6.0 * tau));
}

}  // namespace fingertrack::sim
