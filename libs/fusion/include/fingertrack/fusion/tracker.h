#pragma once
// Per-frame tracking: one small Ceres problem per frame, built once and re-solved from the
// previous frame's solution (warm start). Unknowns: root pose, joint angles (bounded by
// the joint limits) and, with the glove, a heading bias per sensor plus one shared by the
// glove (random walks). Residuals: visible markers (robust), glove orientations relative
// to the calibrated mountings (robust), deviation from a constant-velocity prediction
// (temporal smoothness), a weak pull toward the rest pose and the heading random walks.
// Without the glove the same problem is markers-only inverse kinematics.
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/fusion/calibration.h"
#include "fingertrack/fusion/geometry.h"
#include "fingertrack/fusion/input.h"
#include "fingertrack/fusion/options.h"

namespace fingertrack::fusion {

enum class InvalidReason : uint8_t {
  kValid = 0,
  kFewMarkers,         // fewer visible markers than valid.min_visible_markers
  kAlignmentMissing,   // an alignment marker is not visible
  kMarkerResidual,     // marker RMS above valid.max_marker_rms_m
  kGloveResidual,      // glove RMS above valid.max_glove_rms_rad
  kSolverFailed,       // Ceres returned no usable solution
};
constexpr int kNumInvalidReasons = 6;
const char* to_string(InvalidReason r);

struct TrackState {
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  std::vector<double> angles;     // J
  double shared_heading = 0.0;    // rad about world up
  std::vector<double> headings;   // S
};

struct FrameReport {
  int iterations = 0;
  bool usable = true;
  int visible = 0;
  double marker_rms_m = 0.0;   // RMS distance over visible markers (0 when none)
  double glove_rms_rad = 0.0;  // RMS orientation angle over sensors (0 without glove)
};

// The per-frame fusion solver (not the runtime Tracker, which runs the trained networks).
class FrameSolver {
 public:
  // use_glove = false: markers-only IK (no glove residuals, no heading states).
  FrameSolver(const hand::HandModel& model, const HandGeometry& geometry, const FusionOptions& options,
              bool use_glove, double fps);
  ~FrameSolver();
  FrameSolver(const FrameSolver&) = delete;
  FrameSolver& operator=(const FrameSolver&) = delete;

  // Starts a new track from `state` (no velocity). The next solve loosens the heading
  // priors and allows more iterations, since the state is only a guess.
  void reset(const TrackState& state);
  // Solves one frame: p_W (M x 3), visible (M), q_WS (S x 4, ignored without glove).
  FrameReport solve(const double* p_W, const uint8_t* visible, const double* q_WS);
  TrackState state() const;
  void state_to_arrays(float* angles, float* X_WH7) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

struct TrackResult {
  int64_t num_frames = 0;
  std::vector<float> angles;       // [T, J]
  std::vector<float> X_WH;         // [T, 7]
  std::vector<uint8_t> valid;      // [T]
  std::vector<uint8_t> reason;     // [T] InvalidReason
  std::vector<float> residual;     // [T, 2] marker RMS (m), glove RMS (rad)
  std::vector<float> heading;      // [T, 1 + S] shared + per-sensor headings (rad), with glove
  std::array<int64_t, kNumInvalidReasons> reason_counts{};
  int64_t valid_frames = 0;
  int64_t iterations = 0;
  int64_t start_frame = 0;         // where the track began (forward from it, then backward)
  double marker_rms_m = 0.0;       // over valid frames
  double glove_rms_rad = 0.0;      // over valid frames (0 without glove)
  double time_s = 0.0;             // solving time, CPU seconds of the calling thread
  double wall_s = 0.0;             // solving time, wall clock
};

// Tracks a whole session: starts at the first frame whose alignment markers give a root
// pose, runs forward to the end, then backward from the start to frame 0. The initial
// angles come from the glove (calibrated mountings) or the rest pose, the initial
// headings from the nearest calibration frame. progress (may be empty) is called with the
// number of frames done since its last call, every few hundred frames.
using ProgressFn = std::function<void(int64_t)>;
TrackResult track_session(const FusionInput& in, const hand::HandModel& model,
                          const CalibrationResult& calibration, const FusionOptions& options,
                          bool use_glove, const ProgressFn& progress = {});

}  // namespace fingertrack::fusion
