#pragma once
// The real-time tracker: one hand, one frame at a time, on one thread. Internal C++ class
// behind the C API (fingertrack.h, the installed interface); not installed.
//
// Per frame: invalid coordinates count as occluded, visible markers that cannot belong to the
// hand are rejected (TrackerOptions::reject_outliers), the visible markers are aligned to the
// template, the occluded ones filled by the marker predictor and kept continuous with offsets,
// the joint angles predicted, clamped to the hand model's limits, and each finger rotated
// (within them) to point at its observed fingertip marker. The networks run in Eigen from the
// model file's weights; after construction update() allocates nothing.
//
// A recurrent marker net steps once per tracked frame; its state restarts on reset() and
// after a gap longer than max_gap_s. A held frame does not step it (time since seen keeps
// counting). How the defaults below were chosen: docs/results/tracker-defaults.md.
//
// No torch in this header (pimpl).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/core/units.h"
#include "fingertrack/runtime/model_bundle.h"

namespace fingertrack::hand {
class HandModel;
}

namespace fingertrack::runtime {

// Every field is also in the C API's ft_tracker_options (fingertrack.h; capi/c_api.cpp copies
// them): a new field goes there too, appended after the last one (the struct grows by size).
struct TrackerOptions {
  // Temporal offsets (reference behaviour, Pavllo et al.): when the set of visible markers
  // changes, a marker that becomes occluded continues from its last position and a marker
  // that reappears blends back from where it was shown.
  bool use_offsets = true;
  // Re-entry offsets shrink at this speed (m/s) while the marker stays visible; false: a
  // reappearing marker jumps to its observation at once (reference "smoothing" switch).
  bool smooth_reentry = true;
  // A marker hidden again while its re-entry blend still runs: false (default) reports its
  // estimate, dropping what remained of the blend (the reported position jumps by at most
  // that remainder, itself no longer than the re-entry's own jump); true keeps the blend
  // while hidden (smoother, but in per-frame occlusion, where markers flicker, the reported
  // hidden markers then trail their estimates: 2-21 % larger errors on every data set,
  // docs/results/classical-blend.md). The joint predictor sees the estimates either way.
  bool reentry_blend_while_hidden = false;
  double offset_decay_m_per_s = 0.25;
  // No offset exceeds this length (m): keeps a bad prediction from dragging a marker far.
  double offset_cap_m = 0.1;
  // The reference keeps the offset of a still-occluded marker constant; true decays it too,
  // at offset_decay_m_per_s.
  bool decay_while_occluded = false;
  // > 0: the offset of a marker that stays hidden also fades exponentially with this time
  // constant (s), so the prediction takes over during a long gap. 0: held (the reference).
  double hidden_offset_time_constant_s = 1.0;
  // > 0: the offset of a marker that stays hidden also fades with the marker net's own
  // motion of that marker, by exp(-d / scale) for a frame in which the prediction moved d
  // (m, hand frame): the offset corrects the net's miss at one pose, which is still right
  // while the pose holds and stale once the net sees the finger move. 0: off.
  double hidden_offset_motion_scale_m = 0.1;
  // A gap between frames longer than this (s) restarts the temporal logic: the last
  // positions are too old to continue from. 0 disables the check.
  double max_gap_s = 1.0;
  // Finger-direction post-processing (needs the hand model stored in the model file).
  bool postprocess_fingers = true;
  // Largest rotation (rad) the post-processing applies to one finger; larger corrections
  // are clamped to it (pi never clamps, as in the reference). Small because fingers are
  // pointed with the model's default skeleton, not the subject's.
  double max_finger_correction_rad = 2.0 * core::kRadPerDeg;
  // Outlier markers: a visible marker that cannot belong to the hand (a ghost, a swapped
  // label, a spike) is treated as occluded for that frame and counted in
  // TrackerFrame::num_outliers. Two tests, after the input check (non-finite or beyond
  // 10 km counts as occluded):
  //  - the visible alignment markers (rigid on the back of the hand) must keep the
  //    template's distances between them within alignment_tolerance_m. With 4 or more
  //    visible, the one whose removal makes the others fit is the outlier; when no single
  //    removal fits (or only 3 are visible and they do not fit, or they are collinear) the
  //    frame is held (TrackerFrame::alignment_rejected): which marker is wrong cannot be
  //    told, so every visible marker of the frame counts as an outlier (the last filled
  //    positions are reported).
  //  - every other marker must lie within reach of its bone chain in the hand model: no
  //    farther from the chain's first joint (e.g. the MCP) than the bone lengths between
  //    them plus the marker's standoff allow, plus reach_tolerance_m (subject size, noise).
  //    Needs the hand model of the model file and 3 fitting alignment markers (their fit
  //    is the hand frame the reach is tested in); otherwise only the first test runs.
  // Filled (predicted) markers are pulled back within the same reach. The tolerances must
  // cover the subject's size against the model's (0.01 m is too tight for a hand 10 %
  // smaller or larger).
  bool reject_outliers = true;
  double alignment_tolerance_m = 0.02;
  // The alignment markers are rigid on the subject, not necessarily at the template's
  // distances (a hand outside the training sizes): once a frame is to be held by the first
  // test (no single outlier explains the misfit) in a run of frames this long (s) whose
  // observed distances stayed within half the tolerance of each other, those become the
  // test's reference, until reset(). 0 = always the template's distances (every frame of
  // such a hand is held).
  double alignment_reanchor_s = 0.25;
  double reach_tolerance_m = 0.02;
  // Blend each filled marker with the affine combination of the visible markers as the model
  // file's classical_blend says (ModelBundle::classical_blend; no effect on a model without
  // one). false: the network's estimate alone (the "direct" filler).
  bool use_classical_blend = true;
  // Precision of the networks' weights in the per-frame products (pack_weights; float
  // accumulation either way). kHalf rounds each weight of the marker net to IEEE half (the
  // joint net stays float: in half it moved a worst-frame joint maximum by 1.1 %): faster (the
  // weights stream at half the bytes), every evaluate figure moves by < 0.3 %; float where the
  // CPU lacks F16C. Speed and the evaluate figures: docs/results/runtime-speed.md.
  WeightPrecision weight_precision = WeightPrecision::kFloat;

  // Throws InputError("tracker options", ...) naming the field, its value and the rule.
  void validate() const;
};

enum class TrackStatus {
  kTracked,  // pose from this frame
  kHeld,     // too few visible markers (or degenerate): the last pose is repeated
  kNoPose,   // nothing tracked yet: identity pose, zero angles
};
const char* to_string(TrackStatus s);

// Output of one frame; owned by the tracker, overwritten by the next update().
struct TrackerFrame {
  int64_t frame_index = -1;  // number of update() calls before this one
  double timestamp_s = 0.0;
  TrackStatus status = TrackStatus::kNoPose;
  bool pose_held() const { return status != TrackStatus::kTracked; }

  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();  // wrist (hand frame) in world
  // J, radians, bundle joint order; empty for a marker-only model (bundle().has_joints()
  // false: markers and wrist pose only).
  std::vector<float> angles;
  // Local rotation of every bone of the hand model (R_PB, rest rotation included), in the
  // model's bone order; empty when the model file has no hand model.
  std::vector<Eigen::Quaterniond> R_PB;
  std::vector<float> p_W;                    // 3M filled marker positions, world, metres
  std::vector<uint8_t> visible;              // M, input visibility after validation (0 for outliers)
  std::vector<uint8_t> predicted;            // M, 1 = position from the predictor / held
  int num_visible = 0;
  int num_predicted = 0;
  int num_offsets_active = 0;                // markers whose offset is non-zero
  int fingers_corrected = 0;                 // post-processing rotations applied
  int num_outliers = 0;          // visible markers rejected as inconsistent with the hand
  bool alignment_rejected = false;  // the alignment markers did not fit: frame held
  // Angles the joint predictor put outside the hand model's limits, clamped to them (the
  // angles reported are always within the limits when the model file has a hand model).
  int num_angles_clamped = 0;
  int num_filled_limited = 0;    // filled markers pulled back within reach of the hand
  // Alignment (back-of-hand) markers observed, after the outlier test. A frame with fewer
  // than 3 can still be tracked (aligned on the other visible markers when the model aligns
  // on all visible ones): the wrist pose then rests on filled alignment markers.
  int num_alignment_visible = 0;
  double alignment_rms_m = 0.0;              // residual of the visible-marker alignment
};

class Tracker {
 public:
  // Loads the model file (InputError naming it when it is not a valid export).
  explicit Tracker(const std::string& model_path, const TrackerOptions& options = {});
  explicit Tracker(ModelBundle bundle, const TrackerOptions& options = {});
  ~Tracker();
  Tracker(Tracker&&) noexcept;
  Tracker& operator=(Tracker&&) noexcept;

  const ModelBundle& bundle() const;
  const TrackerOptions& options() const;
  int num_markers() const;
  int num_joints() const;
  // The hand model of the file, or nullptr when it has none or the model predicts no
  // angles (a marker-only model): no post-processing, no R_PB.
  const hand::HandModel* hand_model() const;
  std::vector<std::string> bone_names() const;  // order of TrackerFrame::R_PB
  // Limits (radians, bundle joint order) that every reported angle lies within, from the
  // hand model; empty when the model file has none (the angles are then not limited).
  const std::vector<float>& joint_lower() const;
  const std::vector<float>& joint_upper() const;

  // p_W: 3 * n_markers floats (x, y, z per marker, bundle marker order, metres, world);
  // visible: n_markers bytes (non-zero = observed). Throws InputError("frame N", ...) when
  // n_markers differs from the model or the timestamp is not finite or goes backwards; the
  // tracker state is unchanged then. Never returns NaN.
  const TrackerFrame& update(double timestamp_s, const float* p_W, const uint8_t* visible,
                             int n_markers);
  const TrackerFrame& last() const;
  // Forgets the temporal state and the held pose (a new take).
  void reset();

  // The classical blend's inputs after a tracked frame: per marker the network's estimate
  // (marker net plus offsets) and the affine combination (3M world each; NaN where it has no
  // estimate, or the blend is off) and the column of ClassicalBlend::alpha that weighed them
  // (-1: visible, or no affine estimate; `cell` is empty when the blend is off). The
  // tracker's own buffers, no copies. For calibrating and inspecting the blend
  // (learn/classical_blend.h).
  struct BlendInputs {
    std::vector<float> network_W, classical_W;
    std::vector<int> cell;
  };
  const BlendInputs& blend_inputs() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fingertrack::runtime
