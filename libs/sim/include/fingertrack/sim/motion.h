#pragma once
// Finger motion: a sequence of segments, each a minimum-jerk transition from the current
// pose to a target followed by a hold. Targets are library gestures (with small random
// variation) or random poses inside the joint limits with the couplings of real hands
// (distal flexion follows the middle joint, neighbouring fingers curl together, spread
// shrinks as fingers curl). Fingers start each transition with small individual delays,
// and a slow smooth motion on every DoF keeps holds alive. Output is clamped to limits.
// The coupling is not one fixed law: each generator (one per session) draws its own from
// the options' ranges (MotionOptions, configs/sim/README.md), so a dataset spans hands.
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/sim/gestures.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/random.h"

namespace fingertrack::sim {

// Something that produces joint angles frame after frame (synthetic motion or a replay).
class AngleGenerator {
 public:
  virtual ~AngleGenerator() = default;
  // Writes num_dofs angles (radians) of the next frame.
  virtual void next(double* angles) = 0;
};

// Role of each DoF for the random poses: flexion / abduction / other, by finger axes.
struct DofRoles {
  enum Role { kFlexion, kAbduction, kOther, kPalm };
  std::vector<Role> role;       // per DoF
  std::vector<int> level;       // per DoF: joint level along its finger (1 = first joint)
  std::vector<int> finger;      // per DoF: index into `fingers`, -1 for palm DoFs
  std::vector<std::string> fingers;  // in order across the palm
};
// flexion/abduction axes: the options' axes; the thumb (or any finger named in
// `overrides`, finger -> {flexion axis, abduction axis}) may use others.
DofRoles dof_roles(const hand::HandModel& model, const MotionOptions& options);

// One session's coupling, drawn from the MotionOptions ranges (see there for meanings).
struct Coupling {
  double dip_pip_ratio = 0.67;
  double dip_noise_deg = 3.0;
  double neighbour_coupling = 0.6;
  double joint_independence = 0.0;
  double independent_finger = 0.0;
  double enslaving = 0.0;
  double hyperextension = 0.5;
  double joint_lag_s = 0.0;
};
// Uniform draws within each range; a fixed range (lo == hi) takes no draw.
Coupling draw_coupling(const MotionOptions& options, Rng& rng);

class MotionGenerator : public AngleGenerator {
 public:
  // gestures may be null (random motion only).
  MotionGenerator(const hand::HandModel& model, const MotionOptions& options,
                  const GestureLibrary* gestures, double fps, uint64_t seed);
  void next(double* angles) override;
  // Name of the current segment's target ("random" for random poses, "random_finger"
  // when one finger moves alone).
  const std::string& label() const { return label_; }
  const Coupling& coupling() const { return coupling_; }
  // A random coupled pose (exposed for tests).
  void random_pose(double* angles);

 private:
  void start_segment();
  // Moves one finger to its place in a random pose (to_), the others stay (from_) but for
  // the enslaved share of the moved finger's flexion change on its neighbours.
  void isolate_finger();
  void clamp(double* q) const;  // into the motion's limits (lower_, upper_)
  const hand::HandModel& model_;
  MotionOptions options_;
  const GestureLibrary* gestures_;
  DofRoles roles_;
  Coupling coupling_;
  std::vector<std::vector<int>> finger_flexion_;  // per finger: flexion DoF per level (1-based, -1 none)
  double dt_;
  Rng rng_;
  int J_;
  std::vector<double> lower_, upper_;  // the motion's limits (motion_limits)
  std::vector<double> from_, to_, current_;
  std::vector<double> delay_;             // per DoF start delay of this transition
  std::vector<double> tremor_f_, tremor_p_;  // 2 per DoF
  std::vector<double> curl_, level2_, finger_delay_;  // scratch (per finger), reserved once
  const Gesture* gesture_ = nullptr;
  std::string label_;
  double seg_t_ = 0.0, transition_ = 1.0, hold_ = 0.0, t_ = 0.0;
  double lag_total_ = 0.0;  // longest joint lag of this transition (the segment lasts that much longer)
  double gesture_total_weight_ = 0.0;
};

}  // namespace fingertrack::sim
