#pragma once
// Motion files as a simulator motion source ([[motion.sources]] kind = "file"): the clip is
// resampled once to a uniform grid (its /time may have gaps where a fusion had no valid
// frame) and each session plays it from a random start, forward then backward (never a
// jump), at a per-session speed (time warping, with an optional slow wobble), with a
// constant per-session offset per DoF (angle noise), clamped to the model's limits.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/sim/motion.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/random.h"
#include "fingertrack/sim/replay.h"

namespace fingertrack::sim {

// Reads a motion file for `model`: InputError naming the file for another DoF set (see
// motion_joint_columns), angles reordered to the model's DoFs, resampled at the clip's fps
// and clamped (clamped_values counts).
MappedAngles load_motion_clip(const std::string& path, const hand::HandModel& model);

class ClipPlayer : public AngleGenerator {
 public:
  // `clip` must outlive the player (the Simulator keeps it).
  ClipPlayer(const MappedAngles& clip, const hand::HandModel& model, const MotionSourceOptions& options, double fps,
             uint64_t seed);
  void next(double* angles) override;

 private:
  const MappedAngles& clip_;
  int J_;
  double dt_, pos_s_, speed_, wobble_, wobble_hz_, wobble_phase_, t_ = 0.0;
  std::vector<double> offset_, lower_, upper_;
};

}  // namespace fingertrack::sim
