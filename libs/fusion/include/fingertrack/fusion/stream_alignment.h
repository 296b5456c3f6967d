#pragma once
// Bringing an optical marker stream and an inertial glove stream, each on its own clock and
// at its own rate, onto one session timeline:
//  - resampling (markers: linear interpolation only between two adjacent observed source
//    samples, i.e. inside gaps shorter than one source sample; orientations: slerp),
//  - estimating the constant time offset between the two clocks by cross-correlating the
//    hand's angular speed seen by both devices (rigid back-of-hand markers vs the glove's
//    hand sensor), with parabolic sub-sample refinement.
//
// Clock convention: `offset_s` is what must be added to a glove time stamp to get the marker
// time of the same instant (t_marker = t_glove + offset_s).
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::fusion {

// Markers on their own clock. Invisible samples: visible = 0 (positions ignored, NaN ok).
struct MarkerStream {
  std::vector<double> time;       // [N] seconds, strictly increasing
  int num_markers = 0;            // M
  std::vector<double> p_W;        // [N, M, 3] metres
  std::vector<uint8_t> visible;   // [N, M]
  int64_t num_samples() const { return int64_t(time.size()); }
};

// Sensor orientations on their own clock.
struct OrientationStream {
  std::vector<double> time;       // [N] seconds, strictly increasing
  int num_sensors = 0;            // S
  std::vector<double> q_WS;       // [N, S, 4] (w, x, y, z), unit
  int64_t num_samples() const { return int64_t(time.size()); }
};

// Checks sizes, strictly increasing finite time, finite visible positions and finite
// non-zero quaternions; throws InputError(where, ...) naming the sample and the rule.
void validate_stream(const MarkerStream& s, const std::string& where);
void validate_stream(const OrientationStream& s, const std::string& where);

// Mean sample rate (Hz) from the first and last time stamps.
double mean_rate_hz(const std::vector<double>& time);

// Resamples at `t_out` (session clock); the stream's clock is t_session = t_stream + shift_s.
// A marker is visible at t only when t coincides with an observed sample (within 1e-6 of
// the sample interval) or both samples around t are observed; otherwise NaN and 0.
MarkerStream resample_markers(const MarkerStream& s, const std::vector<double>& t_out,
                              double shift_s = 0.0);

struct ResampledOrientations {
  OrientationStream stream;        // at t_out; identity where not covered
  std::vector<uint8_t> covered;    // [T] 1 = t inside the source time range
};
ResampledOrientations resample_orientations(const OrientationStream& s,
                                            const std::vector<double>& t_out,
                                            double shift_s = 0.0);

// A scalar signal sampled at (not necessarily uniform) times; NaN = unknown.
struct TimeSignal {
  std::vector<double> time;
  std::vector<double> value;
};

// Angular speed (rad/s) of the rigid body formed by `marker_indices` (>= 3 markers): its
// orientation per sample is the Kabsch rotation onto the first sample where all are seen;
// the speed at sample i is the rotation angle between samples i - k and i + k divided by
// their time difference, k = max(1, round(span_s / 2 / dt)). NaN where a marker is missing.
TimeSignal marker_angular_speed(const MarkerStream& s, const std::vector<int>& marker_indices,
                                double span_s);
// Same for one sensor of an orientation stream.
TimeSignal sensor_angular_speed(const OrientationStream& s, int sensor, double span_s);

struct OffsetOptions {
  // Offsets searched: [-max_offset_s, max_offset_s].
  double max_offset_s = 0.5;
  // Grid step of the correlation; 0 = a quarter of the finer source interval.
  double grid_step_s = 0.0;
  // Span of the finite differences giving angular speed: smooths marker noise (0.5 mm on
  // an 8 cm triangle gives 0.2 rad/s of noise over 0.04 s; simulated wrist motion is slow
  // enough that 0.2 s still keeps its structure).
  double speed_span_s = 0.2;
  // Fewer overlapping valid grid samples than this at the best lag -> not estimated.
  int min_overlap_samples = 200;
  // Peak Pearson correlation below this -> reported as unreliable.
  double min_correlation = 0.5;

  void validate() const;  // throws InputError("offset options", ...)
};

struct OffsetEstimate {
  bool ok = false;             // a peak was found with enough overlap and correlation
  double offset_s = 0.0;       // t_marker = t_glove + offset_s
  double correlation = 0.0;    // Pearson correlation at the peak
  int64_t overlap_samples = 0; // valid grid samples at the best lag
  std::string message;         // why not ok, or a one-line description
};

// Finds d maximizing corr(marker(t + d), glove(t)) over the search range.
OffsetEstimate estimate_time_offset(const TimeSignal& marker_speed, const TimeSignal& glove_speed,
                                    const OffsetOptions& options = {});

// Both steps at once: angular speeds from the alignment markers and the hand sensor.
OffsetEstimate estimate_time_offset(const MarkerStream& markers,
                                    const std::vector<int>& alignment_markers,
                                    const OrientationStream& glove, int hand_sensor,
                                    const OffsetOptions& options = {});

// The uniform session timeline covering the overlap of the two streams once the glove is
// shifted by offset_s: t = t0 + i / fps. Throws InputError(where, ...) when the streams do
// not overlap (or overlap less than two session frames).
std::vector<double> overlap_timeline(const std::vector<double>& marker_time,
                                     const std::vector<double>& glove_time, double offset_s,
                                     double fps, const std::string& where);

}  // namespace fingertrack::fusion
