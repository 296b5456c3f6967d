#pragma once
// Simulator scenario options (configs/sim/*.toml). Every field has a documented default;
// validate() names the field, its value and the rule it breaks. Units in the config file
// follow the key suffix (_mm, _deg, _s, _hz); the structs hold the same units, converted
// where used.
#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace fingertrack::sim {

struct Range {
  double lo = 0.0, hi = 0.0;
  double mid() const { return 0.5 * (lo + hi); }
};

struct DatasetOptions {
  // Total over the train subjects (split equally); 0 = no train split (a test-only
  // scenario, e.g. configs/sim/shift/*.toml).
  double train_minutes = 30.0;
  double val_minutes = 6.0;      // total over the val subjects
  double test_minutes = 6.0;     // total over the test subjects
  double session_minutes = 3.0;  // target length of one session
  int min_sessions_per_subject = 2;
  std::vector<std::string> train_subjects{"S1", "S2"};
  std::vector<std::string> val_subjects{"S3"};
  std::vector<std::string> test_subjects{"S4"};
};

// One source of finger motion in the [motion] mix ([[motion.sources]]): each session draws
// one source with probability weight / total weight.
struct MotionSourceOptions {
  std::string kind = "generator";  // "generator" (MotionGenerator) or "file" (a motion file)
  double weight = 1.0;             // > 0
  std::string path;                // file: motion file (fingertrack motion import), of the model's DoFs
  Range time_warp{1.0, 1.0};       // file: playback speed factor, drawn per session
  double warp_wobble = 0.0;        // file: slow speed variation, share of the speed (sine, ~0.2 Hz)
  double noise_deg = 0.0;          // file: constant per-session offset per DoF, std
  // Splits whose sessions may draw this source (empty = all). A session with no eligible
  // source uses the generator: e.g. real motion only in the test split.
  std::vector<std::string> splits;
};

struct MotionOptions {
  std::string gestures_path = "gestures.toml";  // gesture library, beside the config by default
  // Replay instead of synthetic finger motion: BVH files (session k plays file k mod n from
  // a random start) through a channel mapping (replay.h). Empty: synthetic motion.
  std::vector<std::string> replay_bvh;
  std::string replay_mapping;
  double replay_metres_per_unit = 0.01;  // BVH length unit (Axis Neuron: cm)
  // The mix of sources; empty = the generator only. Not with replay_bvh.
  std::vector<MotionSourceOptions> sources;
  double gesture_fraction = 0.6;    // share of motion segments that are library gestures
  Range transition_s{0.3, 0.8};     // min-jerk transition duration between poses
  Range random_hold_s{0.0, 0.6};    // hold after a random pose
  double tremor_deg = 0.7;          // smooth small motion on every DoF (amplitude)
  double tremor_hz = 1.5;           // its typical frequency
  // Coupling of the random poses, drawn once per session (per generator) uniformly from
  // each [lo, hi]; lo == hi (a single number in the config) fixes it. The defaults are one
  // fixed coupling; configs/sim/default.toml gives ranges (sources: configs/sim/README.md).
  Range dip_pip_ratio{0.67, 0.67};      // distal flexion = ratio x middle flexion (~2/3)
  Range dip_noise_deg{3.0, 3.0};        // std of distal flexion about that line
  Range neighbour_coupling{0.6, 0.6};   // 0 = fingers independent, 1 = all fingers curl alike
  Range joint_independence{0.0, 0.0};   // share of each joint's flexion drawn apart from its finger's curl
  Range independent_finger{0.0, 0.0};   // probability that a random pose moves one finger alone
  Range enslaving{0.0, 0.0};            // share of that finger's flexion change its neighbours make
  Range hyperextension{0.5, 0.5};       // share of the extension (negative) limit an open finger reaches
  // Flexion order within a finger: in each transition every finger draws a lag in
  // [-L, L] (L drawn per session from this range): its distal flexions (level >= 2) start
  // that much after its first joint's, or before it when negative, so fingers close
  // proximal-first or distal-first instead of on a straight line in joint space. 0: off.
  Range joint_lag_s{0.0, 0.0};
  double random_curl_max = 0.85;    // random poses use at most this share of flexion range
  double random_spread = 0.5;       // share of abduction range used by random poses
  double random_twist = 0.2;        // share of the remaining axes' range used by random poses
  double gesture_jitter_deg = 4.0;  // random variation of gesture targets, std per DoF
  // The take starts with the calibration pose held this long (the hand model's rest pose,
  // a flat hand), as glove software asks for; 0 = none. Synthetic motion only. The
  // subject never holds it exactly: each DoF is off by a constant normal draw of
  // calibration_pose_jitter_deg (std), with the tremor on top. Clamped to the limits:
  // joints that cannot hyperextend (PIP, DIP: lower limit 0) sit at 0 or slightly flexed.
  double calibration_pose_s = 0.0;
  double calibration_pose_jitter_deg = 3.0;
  std::string flexion_axis = "y";   // joint axis of finger flexion (positive = toward the palm)
  std::string abduction_axis = "x";
  // Fingers whose joints use other axes: finger -> {flexion axis, abduction axis}.
  std::map<std::string, std::pair<std::string, std::string>> finger_axes{{"thumb", {"x", "y"}}};
  // The motion's own limits for the DoFs a pattern matches (glob, gestures.h), in place of
  // the hand model's: motion the model does not allow (a DIP hyperextending in a pinch,
  // test sets only: configs/sim/shift/). Later entries win. Empty: the model's limits.
  struct LimitOverride {
    std::string pattern;
    double lo_deg = 0.0, hi_deg = 0.0;
  };
  std::vector<LimitOverride> limits_deg;
};

struct WristOptions {
  Eigen::Vector3d volume_center{0.0, 0.0, 1.1};  // wrist positions, world (z up), metres
  Eigen::Vector3d volume_size{0.8, 0.8, 0.5};
  Range waypoint_interval_s{1.0, 3.0};  // min-jerk between random waypoints
  Range yaw_deg{-70.0, 70.0};           // fingers' heading around the vertical
  Range pitch_deg{-40.0, 35.0};         // fingers up (+) / down (-)
  Range roll_deg{-20.0, 180.0};         // 0 palm down, 90 palm sideways (thumb up), 180 up
  double wobble_mm = 15.0;              // low-frequency sinusoids on top of the waypoints
  double wobble_deg = 6.0;
};

struct CameraRing {
  int count = 8;
  double radius = 2.5;        // m, around the volume centre's vertical
  double height = 2.4;        // m above the floor
  double phase_deg = 0.0;     // azimuth of the first camera
  Eigen::Vector3d look_at{0.0, 0.0, 1.0};
};
struct CameraSpec {
  Eigen::Vector3d position{0.0, 0.0, 2.5};
  Eigen::Vector3d look_at{0.0, 0.0, 1.0};
};
struct CameraOptions {
  // Default: 6 cameras high (2.6 m) and 4 low (0.5 m, seeing palm-up hands).
  std::vector<CameraRing> rings{CameraRing{6, 2.5, 2.6, 0.0, {0.0, 0.0, 1.1}},
                                CameraRing{4, 2.2, 0.5, 45.0, {0.0, 0.0, 1.1}}};
  std::vector<CameraSpec> cameras;              // extra cameras placed one by one
  double fov_deg = 70.0;                        // full cone angle of view
  double range_m = 7.0;
};

struct OpticsOptions {
  bool occlusion = true;            // camera visibility model on (off: only dropouts)
  int min_cameras = 2;              // a marker is reconstructed when this many see it
  double noise_mm = 0.5;            // position noise, std per axis
  double capsule_scale = 1.25;      // multiplies the model's link radii (the glove's thickness)
  double palm_thickness_mm = 26.0;  // palm slab thickness
  double palm_margin_mm = 8.0;      // slab extent beyond the wrist / knuckle joints
  double facing_max_deg = 85.0;     // back-of-hand LEDs: visible up to this angle off normal
  double finger_facing_max_deg = 180.0;  // finger LEDs (180 = no facing test)
  double dropout_rate_hz = 0.1;     // Markov dropout starts per marker per second
  double dropout_mean_s = 0.05;     // mean dropout duration
};

struct ImuOptions {
  double noise_deg = 0.7;                 // white orientation noise, std per axis
  double misalignment_deg = 3.0;          // per-session mounting error, std per axis
  double drift_deg_per_min = 3.0;         // heading drift rate, std over sensors
  double drift_walk_deg_per_min = 1.0;    // random walk of that rate, per sqrt(minute)
  double disturbance_per_min = 0.5;       // magnetic disturbances (Poisson rate)
  Range disturbance_deg{5.0, 20.0};       // their heading offset
  Range disturbance_rise_s{1.0, 3.0};
  Range disturbance_hold_s{0.0, 2.0};
  Range disturbance_recover_s{2.0, 5.0};
  double heading_offset_deg = 0.0;        // constant glove-world vs optical-world heading
};

struct SubjectOptions {
  std::string name;
  double length_scale = 1.0;
  double width_scale = 1.0;
  std::map<std::string, double> finger_scale;  // per finger, on top of length_scale
  double marker_jitter_mm = 3.0;       // per-session re-placement, std per axis
  double glove_misalignment_deg = 2.0; // this subject's glove fit, constant over sessions
  // The glove's own skeleton (what its software assumes): the base model by default.
  double glove_length_scale = 1.0;
  double glove_width_scale = 1.0;
};

struct SimOptions {
  std::string source;         // the config file (for messages)
  // The scenarios `source` inherits from (`base = "FILE"`, nearest first): every input
  // file the options were read from, for build keys.
  std::vector<std::string> bases;
  uint64_t seed = 1;
  double fps = 60.0;
  std::string hand_model_path;  // resolved against the config's folder
  DatasetOptions dataset;
  MotionOptions motion;
  WristOptions wrist;
  CameraOptions cameras;
  OpticsOptions optics;
  ImuOptions imu;
  std::vector<SubjectOptions> subjects;

  // Throws InputError(source, "field = value: rule").
  void validate() const;
  const SubjectOptions* subject(const std::string& name) const;
};

// Loads a scenario; unknown keys, wrong types and invalid values throw InputError naming
// the file, line and key. Relative paths inside resolve against the file's folder.
// `base = "FILE"` (top level) inherits another scenario: its tables are merged key by key
// under this file's (a table given here overrides only the keys it sets; any other value,
// arrays and arrays of tables such as [[subjects]] included, replaces the base's); each
// file's paths resolve against its own folder; bases may chain (at most 8).
SimOptions load_sim_options(const std::string& path);
SimOptions parse_sim_options(const std::string& toml_text, const std::string& source,
                             const std::string& base_dir);

}  // namespace fingertrack::sim
