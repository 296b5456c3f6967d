#pragma once
// Gesture library (configs/sim/gestures.toml): hand poses defined as data, as target
// angles in degrees for DoF name patterns (glob: * ? [abc]), applied in order so later
// entries override earlier ones, on top of an optional base gesture. A gesture may ask
// for two end sites to touch (pinch, OK sign): the angles of both chains are then adjusted
// at load time until the tips meet. A gesture may oscillate (finger wiggle).
// Gestures are parametric: an angle may be a range [pattern, lo, hi] (each use draws
// uniformly inside it), and `closure` scales a set of DoFs by one factor per use (the
// size of the grasped object), so a grasp is a family of poses, not one pose.
//
//   [[gesture]]
//   name = "pinch_index"
//   base = "rest"                        # optional, defined earlier
//   weight = 1.0                         # how often it is chosen
//   hold_s = [0.3, 1.0]                  # optional, else [defaults] hold_s
//   angles = [["index*.y", 40], ["thumb1.z", 20, 35]]   # degrees, or [lo, hi] degrees
//   closure = { dofs = "[imrp]*.y", range = [0.8, 1.2] }  # optional: one factor per use
//   touch = ["thumb_tip", "index_tip"]   # optional: bone names
//   oscillate = { dofs = "*[12].y", amplitude_deg = 20, frequency_hz = 2.0, phase_step_deg = 90 }
#include <Eigen/Core>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/random.h"

namespace fingertrack::sim {

// Glob match of a whole name: '*' any run, '?' one character, '[abc]' / '[a-c]' a class.
bool glob_match(const std::string& pattern, const std::string& name);

// The limits motion is drawn within: the hand model's, with MotionOptions::limits_deg
// applied in order. InputError when a pattern matches no DoF of the model.
struct JointLimits {
  std::vector<double> lower, upper;  // num_dofs, radians
  void clamp(double* angles) const;
};
JointLimits motion_limits(const hand::HandModel& model, const MotionOptions& motion);

struct Gesture {
  std::string name;
  double weight = 1.0;
  Range hold_s{0.4, 1.2};
  std::vector<double> angles;   // num_dofs, radians, inside the limits (mid of a range)
  std::vector<double> half_range;  // num_dofs, radians: each use draws angles +- this
  std::vector<int> closure_dofs;   // DoFs scaled by one closure factor per use
  Range closure{1.0, 1.0};
  // One use's target (without the generator's jitter): ranges and closure drawn from rng,
  // which is left untouched for a gesture without either.
  void draw(Rng& rng, std::vector<double>* target) const;
  // Oscillation (empty dofs: none): angle += amplitude * sin(2 pi f t + phase(finger)),
  // the phase stepping by phase_step from finger to finger across the palm.
  std::vector<int> oscillate_dofs;
  double amplitude_rad = 0.0, frequency_hz = 0.0, phase_step_rad = 0.0;
  std::vector<double> dof_phase;  // num_dofs, radians (finger order across the palm)
  double touch_distance_m = -1.0; // achieved tip distance when `touch` was asked
};

struct GestureLibrary {
  std::string source;
  std::vector<Gesture> gestures;
  const Gesture* find(const std::string& name) const;
};

// Reads and resolves a library against a model; InputError names the file, line and key
// (unknown keys, a pattern matching no DoF, an unknown base or bone, bad ranges).
// `motion` supplies the flexion axes (touch contacts are finger pads, on the palmar side).
GestureLibrary load_gestures(const std::string& path, const hand::HandModel& model,
                             const MotionOptions& motion);
GestureLibrary parse_gestures(const std::string& toml_text, const std::string& source,
                              const hand::HandModel& model, const MotionOptions& motion);

// A contact point: bone joint + offset in the bone frame (e.g. a fingertip's pad).
struct ContactPoint {
  int bone = -1;
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();
};
// The pad of an end site: `radius` of its link toward the palmar side, the side its
// nearest flexion DoF moves it to.
ContactPoint finger_pad(const hand::HandModel& model, const MotionOptions& motion, int bone);

// Moves the DoFs of both chains (up to the palm) so that the two contact points come
// within `target_m` of each other, staying near `angles` and inside limits (`limits`, or
// the model's when null). Returns the distance reached.
double solve_touch(const hand::HandModel& model, const ContactPoint& a, const ContactPoint& b,
                   double target_m, std::vector<double>* angles, const JointLimits* limits = nullptr);

}  // namespace fingertrack::sim
