#include "fingertrack/runtime/tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/units.h"
#include "fingertrack/runtime/object_space.h"
#include "tracker_impl.h"

namespace fingertrack::runtime {

const char* to_string(TrackStatus s) {
  switch (s) {
    case TrackStatus::kTracked: return "tracked";
    case TrackStatus::kHeld: return "held";
    case TrackStatus::kNoPose: return "no pose";
  }
  return "unknown";
}

void TrackerOptions::validate() const {
  const char* where = "tracker options";
  FT_CHECK_INPUT(std::isfinite(offset_decay_m_per_s) && offset_decay_m_per_s >= 0.0, where,
                 "offset_decay_m_per_s = ", offset_decay_m_per_s, ": must be finite and >= 0");
  FT_CHECK_INPUT(std::isfinite(offset_cap_m) && offset_cap_m >= 0.0, where,
                 "offset_cap_m = ", offset_cap_m, ": must be finite and >= 0");
  FT_CHECK_INPUT(std::isfinite(hidden_offset_time_constant_s) && hidden_offset_time_constant_s >= 0.0,
                 where, "hidden_offset_time_constant_s = ", hidden_offset_time_constant_s,
                 ": must be finite and >= 0 (0 holds the offset)");
  FT_CHECK_INPUT(std::isfinite(hidden_offset_motion_scale_m) && hidden_offset_motion_scale_m >= 0.0,
                 where, "hidden_offset_motion_scale_m = ", hidden_offset_motion_scale_m,
                 ": must be finite and >= 0 (0 disables)");
  FT_CHECK_INPUT(std::isfinite(max_gap_s) && max_gap_s >= 0.0, where, "max_gap_s = ", max_gap_s,
                 ": must be finite and >= 0 (0 disables)");
  FT_CHECK_INPUT(max_finger_correction_rad >= 0.0 && max_finger_correction_rad <= core::kPi,
                 where, "max_finger_correction_rad = ", max_finger_correction_rad,
                 ": must be in [0, pi]");
  FT_CHECK_INPUT(std::isfinite(alignment_tolerance_m) && alignment_tolerance_m > 0.0, where,
                 "alignment_tolerance_m = ", alignment_tolerance_m, ": must be finite and > 0");
  FT_CHECK_INPUT(std::isfinite(alignment_reanchor_s) && alignment_reanchor_s >= 0.0, where,
                 "alignment_reanchor_s = ", alignment_reanchor_s, ": must be finite and >= 0");
  FT_CHECK_INPUT(std::isfinite(reach_tolerance_m) && reach_tolerance_m >= 0.0, where,
                 "reach_tolerance_m = ", reach_tolerance_m, ": must be finite and >= 0");
  FT_CHECK_INPUT(weight_precision == WeightPrecision::kFloat ||
                     weight_precision == WeightPrecision::kHalf,
                 where, "weight_precision = ", int(weight_precision), ": must be float or half");
}

Tracker::Impl::Impl(ModelBundle bundle, const TrackerOptions& options)
    : b(std::move(bundle)), opt(options) {
  opt.validate();
  b.validate("model");
  pack_weights(&b, opt.weight_precision);
  M = b.num_markers();
  J = b.num_joints();
  FT_CHECK_INPUT(M <= kMaxObjectSpaceMarkers, "model", M, " markers, the runtime supports up to ",
                 kMaxObjectSpaceMarkers);
  // Room for every marker: a fit of more points than the first frames had never allocates.
  align_gate = core::AlignCache(M);
  align_marker = core::AlignCache(M);
  align_joint = core::AlignCache(M);
  // The hand model serves the angles (post-processing, bone rotations): a marker-only
  // model (no joint net) fills markers and reports no angles, so it does not load one.
  if (!b.hand_model.empty() && b.has_joints()) {
    hand.emplace(hand::HandModel::parse(b.hand_model, "model file hand_model.toml"));
    joint_to_dof.resize(J);
    for (int j = 0; j < J; ++j) {
      joint_to_dof[j] = hand->dof_index(b.joint_names[j]);
      FT_CHECK_INPUT(joint_to_dof[j] >= 0, "model file hand_model.toml", "joint '",
                     b.joint_names[j], "' predicted by the model is not an angle of hand model ",
                     hand->name());
    }
    q_model.assign(hand->num_dofs(), 0.0);
    joint_lo.resize(J);
    joint_hi.resize(J);
    for (int j = 0; j < J; ++j) {
      joint_lo[j] = float(hand->dofs()[joint_to_dof[j]].lower);
      joint_hi[j] = float(hand->dofs()[joint_to_dof[j]].upper);
    }
    hdata = hand->make_data();
    aligner.emplace(*hand, b.marker_names);
    out.R_PB.assign(hand->num_bones(), Eigen::Quaterniond::Identity());
    held_R_PB = out.R_PB;
  }
  init_gate();
  p_in.assign(3 * M, 0.0f);
  vis.assign(M, 0);
  net_in.assign(b.marker_net_inputs(), 0.0f);
  obs_O.assign(3 * M, 0.0f);
  pred_O.assign(3 * M, 0.0f);
  out_O.assign(3 * M, 0.0f);
  x_obs_O.assign(3 * M, 0.0f);
  motion_ref_O.assign(3 * M, 0.0f);
  motion_max_m.assign(M, 0.0f);
  x_pred_O.assign(3 * M, 0.0f);
  est_W.assign(3 * M, 0.0f);
  joint_in.assign(3 * M, 0.0f);
  scratch_a.assign(b.joint_net.max_width(), 0.0f);
  scratch_b.assign(b.joint_net.max_width(), 0.0f);
  net_scratch.assign(marker_net_scratch_size(b), 0.0f);
  S = b.marker_state_size();
  for (auto* v : {&state, &state_next, &state_scratch}) v->assign(S, 0.0f);
  last_seen_t.assign(M, -std::numeric_limits<double>::infinity());
  for (auto* v : {&tss, &tss_prev, &tss_x}) v->assign(M, 0.0f);
  held_O.assign(3 * M, 0.0f);
  blend_on = opt.use_classical_blend && b.classical_blend.enabled();
  if (blend_on) {
    classical = AffineFiller(M);
    blend_in.cell.assign(M, -1);
  }
  blend_in.network_W.assign(3 * M, 0.0f);
  blend_in.classical_W.assign(3 * M, std::numeric_limits<float>::quiet_NaN());
  all_visible.assign(M, 1);
  prev_p_W.assign(3 * M, 0.0f);
  prev_est_W.assign(3 * M, 0.0f);
  prev_vis.assign(M, 0);
  offsets.assign(3 * M, 0.0f);
  blend.assign(3 * M, 0.0f);
  out.angles.assign(J, 0.0f);
  held_angles.assign(J, 0.0f);
  out.p_W.assign(3 * M, 0.0f);
  out.visible.assign(M, 0);
  out.predicted.assign(M, 1);
}

core::AlignStatus Tracker::Impl::predict_markers(const float* p_W, const uint8_t* v, bool run_net,
                                           float* o_obs, float* o_pred, core::Alignment* X_WO,
                                           const float* t_seen, const float* state_in,
                                           float* state_out) {
  const core::AlignStatus st =
      to_object_space(b.template_H, p_W, v, !b.marker_options.align_on_all_visible,
                      b.alignment_markers, o_obs, X_WO, &align_marker);
  if (st != core::AlignStatus::kOk || !run_net) return st;
  std::copy(o_obs, o_obs + 3 * M, net_in.begin());
  if (b.marker_options.hold_hidden_inputs)
    for (int m = 0; m < M; ++m)
      if (!v[m]) std::copy(&held_O[3 * m], &held_O[3 * m] + 3, net_in.begin() + 3 * m);
  int at = 3 * M;
  if (b.marker_options.marker_input_mask) {
    for (int m = 0; m < M; ++m) net_in[at + m] = v[m] ? 1.0f : 0.0f;
    at += M;
  }
  if (b.marker_options.time_since_seen_inputs) std::copy(t_seen, t_seen + M, net_in.begin() + at);
  marker_net_step(b, net_in.data(), state_in, o_pred, state_out, net_scratch.data());
  return st;
}

void Tracker::Impl::hold(double t) {
  out.status = have_pose ? TrackStatus::kHeld : TrackStatus::kNoPose;
  out.timestamp_s = t;
  out.num_predicted = 0;
  out.num_offsets_active = 0;
  out.fingers_corrected = 0;
  out.num_angles_clamped = 0;
  out.num_filled_limited = 0;
  for (int m = 0; m < M; ++m) {
    out.predicted[m] = vis[m] ? 0 : 1;
    out.num_predicted += out.predicted[m];
    for (int k = 0; k < 3; ++k) {
      float& p = out.p_W[3 * m + k];
      if (vis[m])
        p = p_in[3 * m + k];
      else if (!have_pose)  // nothing better than the template at the (identity) pose
        p = float(out.X_WH.linear().row(k).dot(b.template_H.col(m).cast<double>()) +
                  out.X_WH.translation()[k]);
      // else: keep the last filled position
    }
  }
}

bool Tracker::Impl::joints_and_pose() {
  core::Alignment X_WH;
  core::AlignStatus st = to_object_space(b.template_H, est_W.data(), all_visible.data(), true,
                                   b.alignment_markers, joint_in.data(), &X_WH, &align_joint);
  if (st != core::AlignStatus::kOk) {
    // The completed alignment markers are collinear: fall back on all completed markers.
    st = to_object_space(b.template_H, est_W.data(), all_visible.data(), false,
                         b.alignment_markers, joint_in.data(), &X_WH, &align_joint);
  }
  // Both failed (the filled markers are degenerate or not finite): no pose from this frame,
  // rather than the joint network run on zeros at the identity pose.
  if (st != core::AlignStatus::kOk) return false;
  out.X_WH.setIdentity();
  out.X_WH.linear() = X_WH.R;
  out.X_WH.translation() = X_WH.t;
  if (b.has_joints())
    mlp_forward(b.joint_net, b.joint_norm, joint_in.data(), out.angles.data(), scratch_a.data(),
                scratch_b.data());
  out.fingers_corrected = 0;
  out.num_angles_clamped = 0;
  if (!hand) return true;
  // Inside the limits before anything uses the angles (kinematics, post-processing, the
  // caller). A NaN stays NaN here and is caught by the caller's finiteness check.
  for (int j = 0; j < J; ++j) {
    float& a = out.angles[j];
    if (a < joint_lo[j] || a > joint_hi[j]) {
      a = std::min(std::max(a, joint_lo[j]), joint_hi[j]);
      ++out.num_angles_clamped;
    }
    q_model[joint_to_dof[j]] = a;
  }
  aligner->forward_kinematics(out.X_WH, q_model.data(), &hdata);
  if (opt.postprocess_fingers && aligner) {
    out.fingers_corrected = aligner->apply(out.X_WH, p_in.data(), vis.data(),
                                           opt.max_finger_correction_rad, q_model.data(), &hdata);
    // The correction keeps the angles within the limits (in double); the clamp only absorbs
    // the rounding to float.
    if (out.fingers_corrected)
      for (int j = 0; j < J; ++j)
        out.angles[j] =
            std::min(std::max(float(q_model[joint_to_dof[j]]), joint_lo[j]), joint_hi[j]);
  }
  const auto& bones = hand->bones();
  for (int i = 0; i < hand->num_bones(); ++i) {
    const Eigen::Matrix3d R_WP =
        bones[i].parent >= 0 ? hdata.X_WB[bones[i].parent].linear() : out.X_WH.linear();
    out.R_PB[i] = Eigen::Quaterniond(R_WP.transpose() * hdata.X_WB[i].linear()).normalized();
  }
  return true;
}

Tracker::Tracker(const std::string& model_path, const TrackerOptions& options)
    : impl_(std::make_unique<Impl>(load_model_file(model_path), options)) {}
Tracker::Tracker(ModelBundle bundle, const TrackerOptions& options)
    : impl_(std::make_unique<Impl>(std::move(bundle), options)) {}
Tracker::~Tracker() = default;
Tracker::Tracker(Tracker&&) noexcept = default;
Tracker& Tracker::operator=(Tracker&&) noexcept = default;

const ModelBundle& Tracker::bundle() const { return impl_->b; }
const TrackerOptions& Tracker::options() const { return impl_->opt; }
const Tracker::BlendInputs& Tracker::blend_inputs() const { return impl_->blend_in; }
int Tracker::num_markers() const { return impl_->M; }
int Tracker::num_joints() const { return impl_->J; }
const hand::HandModel* Tracker::hand_model() const {
  return impl_->hand ? &*impl_->hand : nullptr;
}
std::vector<std::string> Tracker::bone_names() const {
  std::vector<std::string> names;
  if (impl_->hand)
    for (const hand::BoneSpec& bs : impl_->hand->bones()) names.push_back(bs.name);
  return names;
}
const std::vector<float>& Tracker::joint_lower() const { return impl_->joint_lo; }
const std::vector<float>& Tracker::joint_upper() const { return impl_->joint_hi; }
const TrackerFrame& Tracker::last() const { return impl_->out; }

void Tracker::reset() {
  Impl& s = *impl_;
  s.reset_temporal();
  s.reset_gate();
  if (s.blend_on) s.classical.reset();
  s.have_pose = false;
  s.any_update = false;
  s.frames = 0;
  s.out.status = TrackStatus::kNoPose;
  s.out.frame_index = -1;
  s.out.X_WH.setIdentity();
  std::fill(s.out.angles.begin(), s.out.angles.end(), 0.0f);
  std::fill(s.out.R_PB.begin(), s.out.R_PB.end(), Eigen::Quaterniond::Identity());
}

// Back to world: the estimate (a visible marker keeps its raw coordinates exactly) and the
// reported position (the estimate plus the re-entry blending).
void Tracker::Impl::to_world(const core::Alignment& X_WO) {
  out.num_predicted = 0;
  out.num_offsets_active = 0;
  const ClassicalBlend& cb = b.classical_blend;
  if (blend_on) std::fill(blend_in.cell.begin(), blend_in.cell.end(), -1);
  for (int m = 0; m < M; ++m) {
    const Eigen::Map<const Eigen::Vector3f> reentry(blend.data() + 3 * m);
    const bool has_blend = reentry.x() != 0.0f || reentry.y() != 0.0f || reentry.z() != 0.0f;
    const bool has_offset = has_blend || offsets[3 * m] != 0.0f ||
                            offsets[3 * m + 1] != 0.0f || offsets[3 * m + 2] != 0.0f;
    out.num_offsets_active += has_offset;
    out.predicted[m] = vis[m] ? 0 : 1;
    out.num_predicted += out.predicted[m];
    const Eigen::Map<const Eigen::Vector3f> est_O(out_O.data() + 3 * m);
    if (vis[m]) {
      for (int k = 0; k < 3; ++k) est_W[3 * m + k] = blend_in.network_W[3 * m + k] = p_in[3 * m + k];
    } else {
      Eigen::Vector3d p = X_WO.R * est_O.cast<double>() + X_WO.t;
      for (int k = 0; k < 3; ++k) blend_in.network_W[3 * m + k] = float(p[k]);
      const float* c = blend_in.classical_W.data() + 3 * m;
      if (blend_on && std::isfinite(c[0]) && std::isfinite(c[1]) && std::isfinite(c[2])) {
        const double dist = std::sqrt((p[0] - c[0]) * (p[0] - c[0]) + (p[1] - c[1]) * (p[1] - c[1]) +
                                      (p[2] - c[2]) * (p[2] - c[2]));
        const int cell = cb.cell(tss[m], float(classical.deformation_m()), float(dist));
        blend_in.cell[m] = cell;
        const double g = cb.alpha(m, cell);
        for (int k = 0; k < 3; ++k) p[k] = c[k] + g * (p[k] - c[k]);
      }
      for (int k = 0; k < 3; ++k) est_W[3 * m + k] = float(p[k]);
    }
    if (!has_blend) {
      for (int k = 0; k < 3; ++k) out.p_W[3 * m + k] = est_W[3 * m + k];
    } else {
      const Eigen::Vector3d p = X_WO.R * reentry.cast<double>() +
                                Eigen::Map<const Eigen::Vector3f>(est_W.data() + 3 * m).cast<double>();
      for (int k = 0; k < 3; ++k) out.p_W[3 * m + k] = float(p[k]);
    }
  }
}

// A tracked frame becomes the previous one of the next update.
void Tracker::Impl::commit(double t, const core::Alignment& X_WO) {
  out.status = TrackStatus::kTracked;
  out.timestamp_s = t;
  out.alignment_rms_m = X_WO.rms;
  have_pose = true;
  have_prev = true;
  prev_t = t;
  std::copy(out.p_W.begin(), out.p_W.end(), prev_p_W.begin());
  std::copy(blend_in.network_W.begin(), blend_in.network_W.end(), prev_est_W.begin());
  std::copy(vis.begin(), vis.end(), prev_vis.begin());
  // Commit the marker net's step and what it saw (pointer swaps: no allocation).
  std::swap(state, state_next);
  std::swap(tss_prev, tss);
  for (int m = 0; m < M; ++m)
    if (vis[m]) last_seen_t[m] = t;
  if (b.marker_options.hold_hidden_inputs)
    for (int m = 0; m < M; ++m)
      if (vis[m]) std::copy(&obs_O[3 * m], &obs_O[3 * m] + 3, &held_O[3 * m]);
}

const TrackerFrame& Tracker::update(double t, const float* p_W, const uint8_t* visible,
                                    int n_markers) {
  Impl& s = *impl_;
  // The "where" strings are built only when a check fails (no allocation otherwise).
  FT_CHECK_INPUT(n_markers == s.M, "frame " + std::to_string(s.frames), n_markers,
                 " markers given, the model tracks ", s.M);
  FT_CHECK_INPUT(p_W != nullptr && visible != nullptr, "frame " + std::to_string(s.frames),
                 "positions or visibility missing");
  FT_CHECK_INPUT(std::isfinite(t), "frame " + std::to_string(s.frames), "timestamp ", t,
                 " is not finite");
  FT_CHECK_INPUT(!s.any_update || t >= s.last_t, "frame " + std::to_string(s.frames),
                 "timestamp ", t, " s goes backwards (previous frame at ", s.last_t, " s)");
  s.any_update = true;
  s.last_t = t;
  s.out.frame_index = s.frames++;

  int n_vis = 0;
  for (int m = 0; m < s.M; ++m) {
    const float* p = p_W + 3 * m;
    bool ok = visible[m] != 0;
    for (int k = 0; k < 3; ++k) ok = ok && std::isfinite(p[k]) && std::abs(p[k]) < kMaxCoordinate_m;
    s.vis[m] = ok ? 1 : 0;
    for (int k = 0; k < 3; ++k) s.p_in[3 * m + k] = ok ? p[k] : 0.0f;
  }
  const bool aligned_markers_fit = s.reject_outliers(t);
  for (int m = 0; m < s.M; ++m) n_vis += s.vis[m];
  // The affine combination follows every frame, tracked or not, as evaluate's baseline; its
  // reference is its own output, never the network's.
  if (s.blend_on) {
    s.classical.predict(s.p_in.data(), s.vis.data(), s.blend_in.classical_W.data());
    s.classical.commit(s.blend_in.classical_W.data());
  }
  std::copy(s.vis.begin(), s.vis.end(), s.out.visible.begin());
  s.out.num_visible = n_vis;
  s.out.num_alignment_visible = 0;
  for (int a : s.b.alignment_markers) s.out.num_alignment_visible += s.vis[a];

  if (s.have_prev && s.opt.max_gap_s > 0.0 && t - s.prev_t > s.opt.max_gap_s) s.reset_temporal();
  const double dt = s.have_prev ? t - s.prev_t : 0.0;
  // Time since seen: 0 while visible, the elapsed time (capped) while hidden; the cap when
  // not seen since the start or a reset (last_seen_t = -inf).
  const double cap = s.b.marker_options.time_since_seen_cap_s;
  for (int m = 0; m < s.M; ++m)
    s.tss[m] = s.vis[m] ? 0.0f : float(std::min(t - s.last_seen_t[m], cap));

  core::Alignment X_WO;
  const bool any_occluded = n_vis < s.M;
  // A stateless net runs only when a marker needs filling; a recurrent one steps on every
  // tracked frame, as in training (its state follows the whole sequence).
  const core::AlignStatus st =
      aligned_markers_fit
          ? s.predict_markers(s.p_in.data(), s.vis.data(), any_occluded || s.S > 0,
                              s.obs_O.data(), s.pred_O.data(), &X_WO, s.tss.data(),
                              s.state.data(), s.state_next.data())
          : core::AlignStatus::kDegenerate;
  if (st != core::AlignStatus::kOk) {
    s.hold(t);
    return s.out;
  }
  for (int m = 0; m < s.M; ++m)
    for (int k = 0; k < 3; ++k)
      s.out_O[3 * m + k] = s.vis[m] ? s.obs_O[3 * m + k] : s.pred_O[3 * m + k];
  s.apply_offsets(dt, X_WO);
  s.limit_filled(X_WO);

  s.to_world(X_WO);
  // The state must stay usable if a later stage produced garbage: keep the copy of the
  // previous pose until this frame is known to be finite.
  const Eigen::Isometry3d held_X_WH = s.out.X_WH;
  std::copy(s.out.angles.begin(), s.out.angles.end(), s.held_angles.begin());
  std::copy(s.out.R_PB.begin(), s.out.R_PB.end(), s.held_R_PB.begin());
  bool finite = s.joints_and_pose() && s.out.X_WH.matrix().allFinite();
  for (int j = 0; j < s.J; ++j) finite = finite && std::isfinite(s.out.angles[j]);
  for (int i = 0; i < 3 * s.M; ++i)
    finite = finite && std::isfinite(s.out.p_W[i]) && std::isfinite(s.est_W[i]);
  for (int i = 0; i < s.S; ++i) finite = finite && std::isfinite(s.state_next[i]);
  if (!finite) {
    // Only reachable with absurd (but finite) inputs or a network that overflows; never hand
    // NaN (or a pose computed from nothing) to the caller.
    s.out.X_WH = held_X_WH;
    std::copy(s.prev_p_W.begin(), s.prev_p_W.end(), s.out.p_W.begin());
    std::copy(s.held_angles.begin(), s.held_angles.end(), s.out.angles.begin());
    std::copy(s.held_R_PB.begin(), s.held_R_PB.end(), s.out.R_PB.begin());
    s.reset_temporal();
    s.hold(t);
    return s.out;
  }
  s.commit(t, X_WO);
  return s.out;
}

}  // namespace fingertrack::runtime
