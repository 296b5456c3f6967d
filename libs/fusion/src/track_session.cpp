// Whole-session tracking: start frame, forward and backward passes, validity of frames.
#include <time.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/fusion/glove_angles.h"
#include "fingertrack/fusion/tracker.h"

namespace fingertrack::fusion {
namespace {

// CPU time of the calling thread: sessions run in parallel, and the machine may be busy.
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

InvalidReason judge(const FrameReport& r, const uint8_t* visible, const std::vector<int>& align,
                    bool glove, const ValidFrameRule& rule) {
  if (!r.usable) return InvalidReason::kSolverFailed;
  if (rule.require_alignment)
    for (int m : align)
      if (!visible[m]) return InvalidReason::kAlignmentMissing;
  if (r.visible < rule.min_visible_markers) return InvalidReason::kFewMarkers;
  if (r.marker_rms_m > rule.max_marker_rms_m) return InvalidReason::kMarkerResidual;
  if (glove && r.glove_rms_rad > rule.max_glove_rms_rad) return InvalidReason::kGloveResidual;
  return InvalidReason::kValid;
}

}  // namespace

TrackResult track_session(const FusionInput& in, const hand::HandModel& model,
                          const CalibrationResult& calibration, const FusionOptions& options,
                          bool use_glove, const ProgressFn& progress) {
  options.validate();
  use_glove = use_glove && in.has_glove();
  const int64_t T = in.num_frames;
  const int J = model.num_dofs(), S = use_glove ? in.num_sensors : 0;
  const HandGeometry& g = calibration.geometry;
  TrackResult res;
  res.num_frames = T;
  res.angles.assign(size_t(T) * size_t(J), 0.0f);
  res.X_WH.assign(size_t(T) * 7, 0.0f);
  res.valid.assign(size_t(T), 0);
  res.reason.assign(size_t(T), uint8_t(InvalidReason::kSolverFailed));
  res.residual.assign(size_t(T) * 2, 0.0f);
  if (S > 0) res.heading.assign(size_t(T) * size_t(1 + S), 0.0f);

  // Start: the first frame with a root pose from the alignment markers (the most markers
  // visible among the first such frames would be nicer, but the first keeps it simple).
  int64_t start = -1;
  Eigen::Isometry3d X0 = Eigen::Isometry3d::Identity();
  for (int64_t t = 0; t < T && start < 0; ++t)
    if (root_from_alignment(model, g, in.markers(t), in.visibility(t), &X0)) start = t;
  FT_CHECK_INPUT(start >= 0, "fusion", "no frame has 3 alignment markers visible: the hand's pose "
                 "cannot be found (alignment markers: ", model.alignment_markers().size(), ")");
  res.start_frame = start;

  TrackState init;
  init.X_WH = X0;
  init.angles.assign(size_t(J), 0.0);
  init.headings.assign(size_t(S), 0.0);
  if (S > 0) {
    GloveAngleSolver gs(model, g.R_BS);
    gs.solve(in.glove(start), init.angles.data());
    model.clamp_to_limits(init.angles.data());
    // Headings: from the nearest calibration frame when there is one, else from the glove.
    const CalibrationFrame* near = nullptr;
    for (const CalibrationFrame& f : calibration.frames)
      if (!near || std::abs(f.frame - start) < std::abs(near->frame - start)) near = &f;
    if (near && int(near->headings.size()) == S) {
      init.shared_heading = near->shared_heading;
      init.headings = near->headings;
    } else {
      estimate_headings(model, g, options.up_axis, X0, init.angles.data(), in.glove(start),
                        &init.shared_heading, init.headings.data());
    }
  }

  FrameSolver tracker(model, g, options, use_glove, in.fps);
  const std::vector<int> align = model.alignment_markers();
  double se_m = 0, se_g = 0;
  const auto clock0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_s();
  int64_t done = 0;
  auto run = [&](int64_t t) {
    const FrameReport r = tracker.solve(in.markers(t), in.visibility(t), in.glove(t));
    tracker.state_to_arrays(&res.angles[size_t(t) * size_t(J)], &res.X_WH[size_t(t) * 7]);
    const InvalidReason why = judge(r, in.visibility(t), align, S > 0, options.valid);
    res.reason[size_t(t)] = uint8_t(why);
    res.valid[size_t(t)] = why == InvalidReason::kValid;
    res.residual[size_t(t) * 2] = float(r.marker_rms_m);
    res.residual[size_t(t) * 2 + 1] = float(r.glove_rms_rad);
    if (S > 0) {
      const TrackState st = tracker.state();
      float* h = &res.heading[size_t(t) * size_t(1 + S)];
      h[0] = float(st.shared_heading);
      for (int s = 0; s < S; ++s) h[1 + s] = float(st.headings[size_t(s)]);
    }
    res.iterations += r.iterations;
    if (why == InvalidReason::kValid) {
      se_m += r.marker_rms_m * r.marker_rms_m;
      se_g += r.glove_rms_rad * r.glove_rms_rad;
      ++res.valid_frames;
    }
    ++res.reason_counts[size_t(why)];
    if (progress && (++done % 256 == 0)) progress(256);
  };
  tracker.reset(init);
  for (int64_t t = start; t < T; ++t) run(t);
  if (start > 0) {
    // Backward from the start: a fresh track from the start frame's solution.
    TrackState back = init;
    {
      FrameSolver probe(model, g, options, use_glove, in.fps);
      probe.reset(init);
      probe.solve(in.markers(start), in.visibility(start), in.glove(start));
      back = probe.state();
    }
    tracker.reset(back);
    for (int64_t t = start - 1; t >= 0; --t) run(t);
  }
  if (progress) progress(done % 256);
  res.time_s = thread_cpu_s() - cpu0;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock0).count();
  if (res.valid_frames > 0) {
    res.marker_rms_m = std::sqrt(se_m / double(res.valid_frames));
    res.glove_rms_rad = std::sqrt(se_g / double(res.valid_frames));
  }
  return res;
}

}  // namespace fingertrack::fusion
