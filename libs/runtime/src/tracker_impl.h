#pragma once
// Private state of the Tracker: every buffer the per-frame path touches is allocated here,
// at construction, so update() never allocates.
#include <optional>
#include <vector>

#include "fingertrack/core/alignment.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/runtime/classical_estimate.h"
#include "fingertrack/runtime/finger_directions.h"
#include "fingertrack/runtime/tracker.h"

namespace fingertrack::runtime {

// Coordinates beyond this (metres) are treated as occluded: a capture volume is never
// kilometres wide, and such values would overflow the float networks.
constexpr float kMaxCoordinate_m = 1.0e4f;

struct Tracker::Impl {
  Impl(ModelBundle bundle, const TrackerOptions& options);

  // Aligns p_W (visible markers; the alignment set follows the marker options) into object
  // space and runs the marker network (any kind, marker_net_step): obs_O gets the aligned
  // inputs (0 when occluded), pred_O the prediction of all markers (only when run_net);
  // tss: the M time-since-seen inputs (used when the model has them); state_in -> state_out
  // (marker_state_size() floats; unused for a stateless net). Returns the alignment status.
  core::AlignStatus predict_markers(const float* p_W, const uint8_t* vis, bool run_net, float* obs_O,
                              float* pred_O, core::Alignment* X_WO, const float* tss,
                              const float* state_in, float* state_out);
  // Temporal logic (tracker_temporal.cpp): updates the offsets for this frame, adds the
  // occlusion offsets to out_O (object space of this frame, X_WO) and leaves the re-entry
  // blending in `blend` (added to the reported positions only).
  void apply_offsets(double dt, const core::Alignment& X_WO);
  void reset_temporal();
  void hold(double t);
  // The steps of update() after the marker net and the offsets: this frame's estimates and
  // reported positions in world (and the classical blend), then the frame as the previous one.
  void to_world(const core::Alignment& X_WO);
  void commit(double t, const core::Alignment& X_WO);
  // Outlier gate (tracker_gate.cpp). init_gate: the reach of every marker from the hand
  // model. reject_outliers: marks visible markers inconsistent with the hand as occluded in
  // vis / p_in (counted in out.num_outliers); false when the alignment markers do not fit
  // and the frame must be held (t: the frame's time, for the re-anchoring). limit_filled: pulls hidden markers of out_O back within reach.
  void init_gate();
  bool reject_outliers(double t);
  void limit_filled(const core::Alignment& X_WO);
  // Wrist pose, joint angles, post-processing and bone rotations from est_W; false when the
  // filled markers cannot be aligned (out is then partly overwritten: the caller restores it).
  bool joints_and_pose();

  ModelBundle b;
  TrackerOptions opt;
  int M = 0, J = 0;
  std::optional<hand::HandModel> hand;
  std::optional<FingerAligner> aligner;
  hand::HandData hdata;
  std::vector<int> joint_to_dof;  // bundle joint -> hand model dof
  std::vector<double> q_model;    // hand model dof order
  std::vector<float> joint_lo, joint_hi;  // J: limits of each bundle joint (hand model)

  // Where each marker can be, in object space (the template frame): within reach_radius of
  // reach_center (a negative radius: unknown, no test). Alignment markers have radius 0.
  std::vector<Eigen::Vector3f> reach_center;
  std::vector<float> reach_radius;
  std::vector<uint8_t> is_alignment;  // M
  core::Alignment X_gate;                   // this frame's fit of the alignment markers
  bool have_gate = false;             // X_gate is valid (3 or more fit)
  // The template's side of the per-frame rigid fits (the gate's, the marker stage's, the
  // joint stage's), kept while their points stay the same.
  core::AlignCache align_gate, align_marker, align_joint;
  // The subject's distances between alignment markers (M x M, row-major): the template's
  // until a run of rejected frames re-anchors them (TrackerOptions::alignment_reanchor_s).
  // rigid_run_*: the current run's first frame (time, its observed distances and visible
  // alignment markers); rigid_run_t = NaN when no run is open. Kept across reset_temporal (a property of the
  // subject, not of the stream's continuity); reset_gate() restores the template's.
  std::vector<float> rigid_d, rigid_run_d;
  std::vector<uint8_t> rigid_run_vis;
  double rigid_run_t = 0.0;
  void reset_gate();
  bool reanchor_rigid(double t, const int* idx, int na, bool held);

  // Per-frame buffers.
  std::vector<float> p_in;        // 3M sanitized input (0 where occluded)
  std::vector<uint8_t> vis;       // M sanitized visibility
  std::vector<float> net_in;      // marker net input (3M or 4M)
  // 3M each, this frame's object space: aligned observations, marker-net prediction, and the
  // estimate (observation where visible, prediction + occlusion offset where hidden).
  std::vector<float> obs_O, pred_O, out_O;
  std::vector<float> x_obs_O, x_pred_O;     // 3M: previous frame through the current set
  // TrackerOptions::hidden_offset_motion_scale_m: per hidden marker, the prediction its
  // offset was based on (3M) and the largest distance of later predictions from it (M).
  std::vector<float> motion_ref_O, motion_max_m;
  std::vector<float> est_W;       // 3M estimate in world: what the joint predictor sees
  std::vector<float> joint_in;    // 3M
  std::vector<float> scratch_a, scratch_b;  // joint net
  std::vector<float> net_scratch;           // marker net (marker_net_scratch_size)
  std::vector<uint8_t> all_visible;  // M ones
  std::vector<float> held_angles;    // J: last good angles while a frame is being computed
  std::vector<Eigen::Quaterniond> held_R_PB;

  // Temporal state.
  // Two kinds of offsets, both in object space (see tracker_temporal.cpp): `offsets` make the
  // estimate of a hidden marker continue from its last estimate (accuracy: they feed the
  // networks), `blend` only smooths the reported position (TrackerFrame::p_W) of a marker whose
  // estimate jumped when it reappeared; it never feeds a network or the next offsets.
  bool have_prev = false;          // prev_* hold the last tracked frame
  double prev_t = 0.0;             // time of the last tracked frame
  std::vector<float> prev_p_W;     // 3M reported world positions of the last tracked frame
  std::vector<float> prev_est_W;   // 3M estimated world positions of the last tracked frame
  std::vector<uint8_t> prev_vis;   // M
  std::vector<float> offsets;      // 3M occlusion offsets (non-zero on hidden markers only)
  std::vector<float> blend;        // 3M re-entry blending of the reported positions

  // Recurrent marker net (S = marker_state_size() > 0; all empty for a stateless net). The
  // net steps once per tracked frame: state_next = step(this frame, state), committed when
  // the frame is tracked (state <- state_next). The offsets' re-run of last frame through
  // this frame's set (tracker_temporal.cpp) starts from `state` too, into state_scratch.
  int S = 0;
  std::vector<float> state, state_next, state_scratch;
  // Time since seen (MarkerNetOptions::time_since_seen_inputs): the time of the last tracked
  // frame in which each marker was visible (-inf: not since the start or a reset), this
  // frame's inputs and last tracked frame's.
  std::vector<double> last_seen_t;
  std::vector<float> tss, tss_prev, tss_x;
  // MarkerNetOptions::hold_hidden_inputs: each marker's object-space position in the last
  // tracked frame it was seen (3M; 0 = not since the start or a reset).
  std::vector<float> held_O;
  // The classical blend (ModelBundle::classical_blend, TrackerOptions::use_classical_blend):
  // the affine combination streamed on the sanitized world inputs of every frame. blend_in
  // holds, for blend_inputs(), this frame's affine estimate (3M, NaN where it has none), the
  // network's estimate before the blend (3M world: what the offsets continue from,
  // prev_est_W, so the blend never feeds back into the network's side; kept with the blend
  // off too) and each hidden marker's cell (empty with the blend off).
  bool blend_on = false;
  AffineFiller classical;
  Tracker::BlendInputs blend_in;

  bool have_pose = false;
  bool any_update = false;
  double last_t = 0.0;             // time of the last update (tracked or not)
  int64_t frames = 0;
  TrackerFrame out;
};

}  // namespace fingertrack::runtime
