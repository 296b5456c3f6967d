#include "fingertrack/fusion/stream_alignment.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/core/alignment.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"

namespace fingertrack::fusion {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void validate_time(const std::vector<double>& t, const std::string& where) {
  FT_CHECK_INPUT(!t.empty(), where, "the stream has no samples");
  for (size_t i = 0; i < t.size(); ++i) {
    FT_CHECK_INPUT(std::isfinite(t[i]), where, "time of sample ", i, " is not finite (", t[i], ")");
    if (i > 0) {
      FT_CHECK_INPUT(t[i] > t[i - 1], where, "time is not strictly increasing at sample ", i, " (",
                     t[i - 1], " then ", t[i], " s)");
    }
  }
}

// Index i with t[i] <= x < t[i + 1], clamped to [0, n - 2]; `hint` makes sequential
// queries O(1).
size_t bracket(const std::vector<double>& t, double x, size_t hint) {
  const size_t n = t.size();
  if (n < 2) return 0;
  size_t i = std::min(hint, n - 2);
  if (t[i] <= x && x < t[i + 1]) return i;
  if (i + 2 < n && t[i + 1] <= x && x < t[i + 2]) return i + 1;
  const auto it = std::upper_bound(t.begin(), t.end(), x);
  if (it == t.begin()) return 0;
  return std::min(size_t(it - t.begin()) - 1, n - 2);
}

Eigen::Quaterniond quat_at(const OrientationStream& s, int64_t i, int sensor) {
  return core::quat_from_wxyz(&s.q_WS[(size_t(i) * s.num_sensors + sensor) * 4]).normalized();
}

double linear_at(const TimeSignal& sig, double x, size_t* hint) {
  const auto& t = sig.time;
  if (t.empty() || x < t.front() || x > t.back()) return kNaN;
  if (t.size() == 1) return sig.value[0];
  const size_t i = bracket(t, x, *hint);
  *hint = i;
  const double a = (x - t[i]) / (t[i + 1] - t[i]);
  return (1.0 - a) * sig.value[i] + a * sig.value[i + 1];
}

// Pearson correlation of a(k + lag) and b(k) over indices where both are finite.
double correlation_at(const std::vector<double>& a, const std::vector<double>& b, int lag,
                      int64_t* count) {
  double sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
  int64_t n = 0;
  const int64_t nb = int64_t(b.size()), na = int64_t(a.size());
  for (int64_t k = std::max<int64_t>(0, -lag); k < nb && k + lag < na; ++k) {
    const double x = a[size_t(k + lag)], y = b[size_t(k)];
    if (!std::isfinite(x) || !std::isfinite(y)) continue;
    sa += x; sb += y; saa += x * x; sbb += y * y; sab += x * y;
    ++n;
  }
  *count = n;
  if (n < 3) return kNaN;
  const double cov = sab - sa * sb / double(n);
  const double va = saa - sa * sa / double(n), vb = sbb - sb * sb / double(n);
  if (!(va > 0) || !(vb > 0)) return kNaN;
  return cov / std::sqrt(va * vb);
}

}  // namespace

void validate_stream(const MarkerStream& s, const std::string& where) {
  validate_time(s.time, where);
  FT_CHECK_INPUT(s.num_markers > 0, where, "the marker stream has no markers");
  const size_t n = s.time.size(), m = size_t(s.num_markers);
  FT_CHECK_INPUT(s.p_W.size() == n * m * 3, where, "marker positions hold ", s.p_W.size(),
                 " values, expected ", n * m * 3, " (", n, " samples x ", m, " markers x 3)");
  FT_CHECK_INPUT(s.visible.size() == n * m, where, "visibility holds ", s.visible.size(),
                 " values, expected ", n * m);
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < m; ++j) {
      if (!s.visible[i * m + j]) continue;
      const double* p = &s.p_W[(i * m + j) * 3];
      FT_CHECK_INPUT(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]), where,
                     "marker ", j, " at sample ", i, " is marked visible but its position is not finite");
    }
  }
}

void validate_stream(const OrientationStream& s, const std::string& where) {
  validate_time(s.time, where);
  FT_CHECK_INPUT(s.num_sensors > 0, where, "the orientation stream has no sensors");
  const size_t n = s.time.size(), m = size_t(s.num_sensors);
  FT_CHECK_INPUT(s.q_WS.size() == n * m * 4, where, "orientations hold ", s.q_WS.size(),
                 " values, expected ", n * m * 4, " (", n, " samples x ", m, " sensors x 4)");
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = 0; j < m; ++j) {
      const double* q = &s.q_WS[(i * m + j) * 4];
      const double norm2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
      FT_CHECK_INPUT(std::isfinite(norm2) && norm2 > 1e-12, where, "sensor ", j, " at sample ", i,
                     " has a quaternion that is not finite or zero");
    }
  }
}

double mean_rate_hz(const std::vector<double>& time) {
  if (time.size() < 2 || !(time.back() > time.front())) return 0.0;
  return double(time.size() - 1) / (time.back() - time.front());
}

MarkerStream resample_markers(const MarkerStream& s, const std::vector<double>& t_out,
                              double shift_s) {
  const int m = s.num_markers;
  MarkerStream out;
  out.num_markers = m;
  out.time = t_out;
  out.p_W.assign(t_out.size() * size_t(m) * 3, kNaN);
  out.visible.assign(t_out.size() * size_t(m), 0);
  const size_t n = s.time.size();
  if (n == 0) return out;
  size_t hint = 0;
  for (size_t k = 0; k < t_out.size(); ++k) {
    const double x = t_out[k] - shift_s;  // on the stream's clock
    const size_t i = bracket(s.time, x, hint);
    hint = i;
    const double t0 = s.time[i];
    const double t1 = n > 1 ? s.time[i + 1] : t0;
    const double tol = 1e-6 * (n > 1 ? (t1 - t0) : 1.0);
    // Which source samples feed this output time, with which weights.
    size_t ia = i, ib = i;
    double a = 0.0;
    if (std::abs(x - t0) <= tol) {
      ia = ib = i;
    } else if (n > 1 && std::abs(x - t1) <= tol) {
      ia = ib = i + 1;
    } else if (n > 1 && x > t0 && x < t1) {
      ib = i + 1;
      a = (x - t0) / (t1 - t0);
    } else {
      continue;  // outside the stream
    }
    for (int j = 0; j < m; ++j) {
      if (!s.visible[ia * m + j] || !s.visible[ib * m + j]) continue;
      const double* pa = &s.p_W[(ia * m + j) * 3];
      const double* pb = &s.p_W[(ib * m + j) * 3];
      double* po = &out.p_W[(k * m + j) * 3];
      for (int c = 0; c < 3; ++c) po[c] = (1.0 - a) * pa[c] + a * pb[c];
      out.visible[k * m + j] = 1;
    }
  }
  return out;
}

ResampledOrientations resample_orientations(const OrientationStream& s,
                                            const std::vector<double>& t_out, double shift_s) {
  const int m = s.num_sensors;
  ResampledOrientations r;
  r.stream.num_sensors = m;
  r.stream.time = t_out;
  r.stream.q_WS.assign(t_out.size() * size_t(m) * 4, 0.0);
  r.covered.assign(t_out.size(), 0);
  for (size_t k = 0; k < t_out.size(); ++k)
    for (int j = 0; j < m; ++j) r.stream.q_WS[(k * m + j) * 4] = 1.0;
  const size_t n = s.time.size();
  if (n == 0) return r;
  size_t hint = 0;
  for (size_t k = 0; k < t_out.size(); ++k) {
    const double x = t_out[k] - shift_s;
    const double span = n > 1 ? s.time[1] - s.time[0] : 1.0;
    if (x < s.time.front() - 1e-6 * span || x > s.time.back() + 1e-6 * span) continue;
    const size_t i = bracket(s.time, x, hint);
    hint = i;
    double a = 0.0;
    if (n > 1) a = std::clamp((x - s.time[i]) / (s.time[i + 1] - s.time[i]), 0.0, 1.0);
    for (int j = 0; j < m; ++j) {
      const Eigen::Quaterniond qa = quat_at(s, int64_t(i), j);
      const Eigen::Quaterniond qb = n > 1 ? quat_at(s, int64_t(i + 1), j) : qa;
      // Eigen's slerp takes the short way round (it flips the sign of qb when needed).
      Eigen::Quaterniond q = qa.slerp(a, qb).normalized();
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      core::quat_to_wxyz(q, &r.stream.q_WS[(k * m + j) * 4]);
    }
    r.covered[k] = 1;
  }
  return r;
}

namespace {

int span_half_samples(const std::vector<double>& t, double span_s) {
  const double rate = mean_rate_hz(t);
  if (!(rate > 0)) return 1;
  return std::max(1, int(std::lround(span_s * rate / 2.0)));
}

// Angular speed from a per-sample orientation list (invalid entries flagged).
TimeSignal speed_from_orientations(const std::vector<double>& t,
                                   const std::vector<Eigen::Quaterniond>& q,
                                   const std::vector<uint8_t>& ok, int k) {
  TimeSignal sig;
  sig.time = t;
  sig.value.assign(t.size(), kNaN);
  const int64_t n = int64_t(t.size());
  for (int64_t i = k; i + k < n; ++i) {
    if (!ok[size_t(i - k)] || !ok[size_t(i + k)]) continue;
    const double dt = t[size_t(i + k)] - t[size_t(i - k)];
    sig.value[size_t(i)] = core::rotation_angle_between(q[size_t(i - k)], q[size_t(i + k)]) / dt;
  }
  return sig;
}

}  // namespace

TimeSignal marker_angular_speed(const MarkerStream& s, const std::vector<int>& marker_indices,
                                double span_s) {
  FT_ASSERT(marker_indices.size() >= 3, "the rigid body needs at least 3 markers");
  const int64_t n = s.num_samples();
  const int m = s.num_markers;
  const int nb = int(marker_indices.size());
  std::vector<Eigen::Quaterniond> q(size_t(n), Eigen::Quaterniond::Identity());
  std::vector<uint8_t> ok(size_t(n), 0);
  std::vector<double> ref, cur(size_t(nb) * 3);
  core::AlignOptions align_options;
  for (int64_t i = 0; i < n; ++i) {
    bool all = true;
    for (int b = 0; b < nb; ++b) {
      const int j = marker_indices[size_t(b)];
      FT_ASSERT(j >= 0 && j < m, "marker index ", j, " out of range");
      if (!s.visible[size_t(i) * m + j]) { all = false; break; }
      for (int c = 0; c < 3; ++c) cur[size_t(b) * 3 + c] = s.p_W[(size_t(i) * m + j) * 3 + c];
    }
    if (!all) continue;
    if (ref.empty()) ref = cur;
    core::Alignment al;
    if (core::align_points(ref.data(), cur.data(), nullptr, nb, align_options, &al) != core::AlignStatus::kOk)
      continue;
    q[size_t(i)] = Eigen::Quaterniond(al.R);
    ok[size_t(i)] = 1;
  }
  return speed_from_orientations(s.time, q, ok, span_half_samples(s.time, span_s));
}

TimeSignal sensor_angular_speed(const OrientationStream& s, int sensor, double span_s) {
  FT_ASSERT(sensor >= 0 && sensor < s.num_sensors, "sensor ", sensor, " out of range");
  const int64_t n = s.num_samples();
  std::vector<Eigen::Quaterniond> q(static_cast<size_t>(n));
  std::vector<uint8_t> ok(size_t(n), 1);
  for (int64_t i = 0; i < n; ++i) q[size_t(i)] = quat_at(s, i, sensor);
  return speed_from_orientations(s.time, q, ok, span_half_samples(s.time, span_s));
}

void OffsetOptions::validate() const {
  const std::string where = "offset options";
  FT_CHECK_INPUT(max_offset_s > 0 && std::isfinite(max_offset_s), where,
                 "max_offset_s = ", max_offset_s, ": must be a positive number of seconds");
  FT_CHECK_INPUT(grid_step_s >= 0 && std::isfinite(grid_step_s), where,
                 "grid_step_s = ", grid_step_s, ": must be >= 0 (0 = automatic)");
  FT_CHECK_INPUT(speed_span_s >= 0 && std::isfinite(speed_span_s), where,
                 "speed_span_s = ", speed_span_s, ": must be >= 0");
  FT_CHECK_INPUT(min_overlap_samples >= 3, where, "min_overlap_samples = ", min_overlap_samples,
                 ": must be >= 3");
  FT_CHECK_INPUT(min_correlation >= -1 && min_correlation <= 1, where,
                 "min_correlation = ", min_correlation, ": must lie in [-1, 1]");
}

OffsetEstimate estimate_time_offset(const TimeSignal& marker_speed, const TimeSignal& glove_speed,
                                    const OffsetOptions& options) {
  options.validate();
  OffsetEstimate est;
  if (marker_speed.time.size() < 3 || glove_speed.time.size() < 3) {
    est.message = "too few samples to correlate";
    return est;
  }
  double step = options.grid_step_s;
  if (step <= 0) {
    const double dm = 1.0 / mean_rate_hz(marker_speed.time);
    const double dg = 1.0 / mean_rate_hz(glove_speed.time);
    step = std::min(dm, dg) / 4.0;
  }
  // Glove on its own grid; markers on the same grid extended by the search range, so that
  // lag L (in steps) compares marker(tg + L * step) with glove(tg).
  const double g0 = glove_speed.time.front(), g1 = glove_speed.time.back();
  const int64_t ng = int64_t(std::floor((g1 - g0) / step)) + 1;
  const int max_lag = int(std::ceil(options.max_offset_s / step));
  std::vector<double> gv(static_cast<size_t>(ng)), mv(static_cast<size_t>(ng + 2 * max_lag));
  size_t hint = 0;
  for (int64_t k = 0; k < ng; ++k) gv[size_t(k)] = linear_at(glove_speed, g0 + double(k) * step, &hint);
  hint = 0;
  for (int64_t k = 0; k < int64_t(mv.size()); ++k)
    mv[size_t(k)] = linear_at(marker_speed, g0 + double(k - max_lag) * step, &hint);

  std::vector<double> corr(size_t(2 * max_lag + 1), kNaN);
  std::vector<int64_t> counts(corr.size(), 0);
  int best = -1;
  for (int l = -max_lag; l <= max_lag; ++l) {
    int64_t cnt = 0;
    const double c = correlation_at(mv, gv, l + max_lag, &cnt);
    corr[size_t(l + max_lag)] = c;
    counts[size_t(l + max_lag)] = cnt;
    if (cnt < options.min_overlap_samples || !std::isfinite(c)) continue;
    if (best < 0 || c > corr[size_t(best)]) best = l + max_lag;
  }
  if (best < 0) {
    est.message = "the streams overlap too little (fewer than " +
                  std::to_string(options.min_overlap_samples) +
                  " samples with both angular speeds known at every offset)";
    return est;
  }
  double frac = 0.0;  // parabolic refinement around the peak
  if (best > 0 && best < int(corr.size()) - 1 && std::isfinite(corr[size_t(best - 1)]) &&
      std::isfinite(corr[size_t(best + 1)])) {
    const double cm = corr[size_t(best - 1)], c0 = corr[size_t(best)], cp = corr[size_t(best + 1)];
    const double den = cm - 2.0 * c0 + cp;
    if (den < 0) frac = std::clamp(0.5 * (cm - cp) / den, -0.5, 0.5);
  }
  est.offset_s = (double(best - max_lag) + frac) * step;
  est.correlation = corr[size_t(best)];
  est.overlap_samples = counts[size_t(best)];
  const bool at_edge = best == 0 || best == int(corr.size()) - 1;
  if (at_edge) {
    est.message = "the correlation peaks at the edge of the search range (+/- " +
                  std::to_string(options.max_offset_s) + " s): the offset may be larger";
  } else if (est.correlation < options.min_correlation) {
    est.message = "the angular speeds correlate weakly (peak " + std::to_string(est.correlation) +
                  " < " + std::to_string(options.min_correlation) + ")";
  } else {
    est.ok = true;
    est.message = "peak correlation " + std::to_string(est.correlation);
  }
  return est;
}

OffsetEstimate estimate_time_offset(const MarkerStream& markers,
                                    const std::vector<int>& alignment_markers,
                                    const OrientationStream& glove, int hand_sensor,
                                    const OffsetOptions& options) {
  options.validate();
  const TimeSignal ms = marker_angular_speed(markers, alignment_markers, options.speed_span_s);
  const TimeSignal gs = sensor_angular_speed(glove, hand_sensor, options.speed_span_s);
  return estimate_time_offset(ms, gs, options);
}

std::vector<double> overlap_timeline(const std::vector<double>& marker_time,
                                     const std::vector<double>& glove_time, double offset_s,
                                     double fps, const std::string& where) {
  FT_CHECK_INPUT(fps > 0 && std::isfinite(fps), where, "session rate ", fps, " Hz must be positive");
  FT_CHECK_INPUT(!marker_time.empty(), where, "the marker stream is empty");
  double t0 = marker_time.front(), t1 = marker_time.back();
  if (!glove_time.empty()) {
    const double g0 = glove_time.front() + offset_s, g1 = glove_time.back() + offset_s;
    FT_CHECK_INPUT(g0 < t1 && g1 > t0, where, "the marker stream (", t0, " to ", t1,
                   " s) and the glove stream (", g0, " to ", g1,
                   " s on the marker clock, offset ", offset_s, " s) do not overlap in time");
    t0 = std::max(t0, g0);
    t1 = std::min(t1, g1);
  }
  const int64_t n = int64_t(std::floor((t1 - t0) * fps + 1e-9)) + 1;
  FT_CHECK_INPUT(n >= 2, where, "the streams overlap for ", t1 - t0,
                 " s only, less than two frames at ", fps, " Hz");
  std::vector<double> t(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i) t[size_t(i)] = t0 + double(i) / fps;
  return t;
}

}  // namespace fingertrack::fusion
