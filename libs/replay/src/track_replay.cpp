#include "fingertrack/replay/track_replay.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/occlusion/scenario.h"
#include "fingertrack/core/strings.h"
#include "fingertrack/io/marker_stream.h"

namespace fs = std::filesystem;

namespace fingertrack::replay {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

}  // namespace

TrackInput read_track_input(const std::string& path, const std::vector<std::string>& model_markers,
                            const std::string& mapping, const io::MarkerFileOptions& file_options) {
  TrackInput in;
  in.source = path;
  io::MarkerStreamOptions so;
  so.file = file_options;
  so.mapping = mapping;
  std::vector<std::string> missing;
  io::MarkerRecording rec;
  if (io::is_session_path(path)) {
    io::SessionReadOptions ro;
    ro.imu = false;
    ro.pred = false;
    in.session = io::read_session(path, ro);
    in.from_session = true;
    FT_CHECK_INPUT(mapping.empty(), path, "--map applies to marker recordings, not sessions");
    rec = io::marker_stream(io::session_markers(in.session, path), model_markers, so, &missing);
    in.session.markers_p_W.clear();
    in.session.markers_visible.clear();
  } else {
    rec = io::read_marker_stream(path, model_markers, so, &missing);
  }
  FT_CHECK_INPUT(missing.empty(), path, "lacks markers the model tracks: ", core::join(missing),
                 " (rename them with a mapping file: --map MAP.toml)");
  in.T = rec.num_frames();
  in.M = rec.num_markers();
  in.time = std::move(rec.time);
  in.fps = rec.rate_hz;
  in.p = std::move(rec.p);
  in.vis = std::move(rec.visible);
  return in;
}

int64_t apply_occlusion_scenario(TrackInput* input, const std::string& occlude, uint64_t seed) {
  const occlusion::ScenarioSpec spec = occlusion::parse_scenario(occlude, "--occlude");
  occlusion::ScenarioOptions so;
  so.seed = seed;
  occlusion::MaskContext ctx;
  ctx.num_frames = input->T;
  ctx.num_markers = input->M;
  ctx.time = input->time.data();
  ctx.recorded_visible = input->vis.data();
  const occlusion::OcclusionMask mask = occlusion::make_occlusion_mask(spec, so, ctx);
  int64_t hidden = 0;
  for (size_t i = 0; i < mask.occluded.size(); ++i) {
    if (!mask.occluded[i] || !input->vis[i]) continue;
    input->vis[i] = 0;
    for (int k = 0; k < 3; ++k) input->p[i * 3 + k] = kNaN;
    ++hidden;
  }
  core::log_info("occlusion scenario ", occlude, " (seed ", seed, "): ", hidden,
           " marker samples hidden on top of the recording");
  return hidden;
}

io::MarkerRecording track_input_recording(const TrackInput& in, const std::vector<std::string>& names) {
  FT_ASSERT(int(names.size()) == in.M, names.size(), " names for ", in.M, " markers");
  io::MarkerRecording r;
  r.names = names;
  r.rate_hz = in.fps;
  r.time = in.time;
  r.source = in.source;
  r.p.assign(size_t(in.T) * in.M * 3, kNaN);
  r.visible.assign(size_t(in.T) * in.M, 0);
  for (size_t i = 0; i < r.visible.size(); ++i) {
    bool finite = in.vis[i] != 0;
    for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(in.p[i * 3 + k]);
    if (!finite) continue;  // the tracker treats it as hidden too
    r.visible[i] = 1;
    for (int k = 0; k < 3; ++k) r.p[i * 3 + k] = in.p[i * 3 + k];
  }
  return r;
}

TrackOutput replay(runtime::Tracker& tr, const TrackInput& in, bool show_progress) {
  const int M = in.M, J = tr.num_joints(), nb = int(tr.bone_names().size());
  TrackOutput o;
  o.p_W.resize(size_t(in.T) * M * 3);
  o.predicted.resize(size_t(in.T) * M);
  o.angles.resize(size_t(in.T) * J);
  o.X_WH.resize(size_t(in.T) * 7);
  o.R_PB.resize(size_t(in.T) * nb * 4);
  o.status.resize(size_t(in.T));
  o.frame_us.resize(size_t(in.T));
  o.outliers_per_marker.assign(size_t(M), 0);
  o.visible_per_marker.assign(size_t(M), 0);
  core::Progress::Options po;
  po.enabled = show_progress;
  core::Progress progress("track", in.T, po);
  for (int64_t t = 0; t < in.T; ++t) {
    const auto t0 = std::chrono::steady_clock::now();
    const runtime::TrackerFrame& f = tr.update(in.time[t], &in.p[size_t(t) * M * 3],
                                      &in.vis[size_t(t) * M], M);
    o.frame_us[t] = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
    std::copy(f.p_W.begin(), f.p_W.end(), o.p_W.begin() + size_t(t) * M * 3);
    std::copy(f.predicted.begin(), f.predicted.end(), o.predicted.begin() + size_t(t) * M);
    std::copy(f.angles.begin(), f.angles.end(), o.angles.begin() + size_t(t) * J);
    core::pose_to_array7(f.X_WH, &o.X_WH[size_t(t) * 7]);
    for (int i = 0; i < nb; ++i) core::quat_to_wxyz(f.R_PB[i], &o.R_PB[(size_t(t) * nb + i) * 4]);
    o.status[t] = uint8_t(f.status);
    o.tracked += f.status == runtime::TrackStatus::kTracked;
    o.held += f.status == runtime::TrackStatus::kHeld;
    o.no_pose += f.status == runtime::TrackStatus::kNoPose;
    o.predicted_samples += f.num_predicted;
    o.outlier_samples += f.num_outliers;
    // f.visible is the input visibility after the tests: 0 where a visible marker was rejected
    // (or its position was not finite, which read_track_input never passes as visible).
    for (int m = 0; m < M; ++m) {
      if (!in.vis[size_t(t) * M + m]) continue;
      ++o.visible_per_marker[m];
      o.outliers_per_marker[m] += f.visible[m] == 0;
    }
    o.corrections += f.fingers_corrected;
    progress.add();
  }
  progress.finish();
  return o;
}

namespace {

// The outlier line: how many visible markers were rejected, the worst markers, and, when one
// is rejected in most of the frames it was seen in, what that usually means (a hand model
// that does not fit the subject: its markers lie beyond the model's reach).
std::string outlier_report(const runtime::Tracker& tr, const TrackOutput& o, double T) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "visible markers rejected as outliers: %.2f per frame", double(o.outlier_samples) / T);
  std::string s = buf;
  const std::vector<std::string>& names = tr.bundle().marker_names;
  std::vector<int> order;
  for (int m = 0; m < int(o.outliers_per_marker.size()); ++m)
    if (o.outliers_per_marker[m] > 0) order.push_back(m);
  const auto rate = [&](int m) { return double(o.outliers_per_marker[m]) / double(std::max<int64_t>(o.visible_per_marker[m], 1)); };
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return rate(a) > rate(b); });
  for (size_t i = 0; i < order.size() && i < 4; ++i) {
    std::snprintf(buf, sizeof buf, "%s%s %.0f %%", i ? ", " : "; most: ", names[size_t(order[i])].c_str(), 100.0 * rate(order[i]));
    s += buf;
  }
  if (!order.empty()) s += " of the frames each was seen in";
  if (!order.empty() && rate(order.front()) > 0.5)
    s += " (a marker rejected in most frames usually lies beyond the hand model's reach: a model that does "
         "not fit the subject; fit one with `fingertrack model fit` and train on it, or see --reach-tolerance)";
  return s + "\n";
}

}  // namespace

std::string replay_report(const runtime::Tracker& tr, const TrackInput& in, const TrackOutput& o) {
  std::vector<double> us = o.frame_us;
  std::sort(us.begin(), us.end());
  char buf[512];
  std::string s;
  std::snprintf(buf, sizeof buf, "%lld frames: %lld tracked, %lld held, %lld before the first pose\n",
                (long long)in.T, (long long)o.tracked, (long long)o.held, (long long)o.no_pose);
  s += buf;
  const double T = double(std::max<int64_t>(in.T, 1));
  std::snprintf(buf, sizeof buf, "markers predicted: %.2f per frame (of %d); finger corrections: %.2f per frame\n",
                double(o.predicted_samples) / T, in.M, double(o.corrections) / T);
  s += buf;
  s += outlier_report(tr, o, T);
  if (!us.empty()) {
    std::snprintf(buf, sizeof buf, "tracker time per frame: median %.1f us, p99 %.1f us (%s)\n", us[us.size() / 2],
                  us[std::min(us.size() - 1, size_t(0.99 * double(us.size())))],
                  tr.hand_model()       ? "with post-processing"
                  : tr.num_joints() == 0 ? "marker-only model: no post-processing"
                                         : "no hand model: no post-processing");
    s += buf;
  }
  return s;
}

// The hand model as a BVH skeleton: every bone a joint with ZXY rotation channels (the root
// also with positions), bones without children or angles as End Sites of their parent.
io::GloveRecording bvh_animation(const hand::HandModel& hand, const TrackInput& in, const TrackOutput& out) {
  const auto& bones = hand.bones();
  const int nb = hand.num_bones();
  std::vector<int> children(nb, 0), joint_of_bone(nb, -1);
  for (const hand::BoneSpec& b : bones)
    if (b.parent >= 0) ++children[b.parent];
  io::GloveRecording g;
  for (int b = 0; b < nb; ++b) {
    const hand::BoneSpec& bs = bones[b];
    if (b > 0 && children[b] == 0 && bs.num_dofs == 0) {
      g.joints[joint_of_bone[bs.parent]].end_sites_P.push_back(bs.offset_P);
      continue;
    }
    io::GloveJoint j;
    j.name = bs.name;
    j.parent = bs.parent >= 0 ? joint_of_bone[bs.parent] : -1;
    j.offset_P = bs.parent >= 0 ? bs.offset_P : Eigen::Vector3d::Zero();
    if (bs.parent < 0)
      j.channels = {io::BvhChannel::kXposition, io::BvhChannel::kYposition, io::BvhChannel::kZposition};
    j.channels.insert(j.channels.end(),
                      {io::BvhChannel::kZrotation, io::BvhChannel::kXrotation, io::BvhChannel::kYrotation});
    joint_of_bone[b] = int(g.joints.size());
    g.joints.push_back(std::move(j));
  }
  g.frame_time_s = 1.0 / in.fps;
  g.resize(in.T);
  const int J = g.num_joints();
  for (int64_t t = 0; t < in.T; ++t) {
    const Eigen::Isometry3d X_WH = core::pose_from_array7(&out.X_WH[size_t(t) * 7]);
    for (int b = 0; b < nb; ++b) {
      const int j = joint_of_bone[b];
      if (j < 0) continue;
      Eigen::Quaterniond q = core::quat_from_wxyz(&out.R_PB[(size_t(t) * nb + b) * 4]);
      Eigen::Vector3d p = g.joints[j].offset_P;
      if (bones[b].parent < 0) {
        q = Eigen::Quaterniond(X_WH.linear()) * q;
        p = X_WH.translation();
      }
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      core::quat_to_wxyz(q.normalized(), &g.q_PJ[(size_t(t) * J + j) * 4]);
      for (int k = 0; k < 3; ++k) g.p_PJ[(size_t(t) * J + j) * 3 + k] = p[k];
    }
  }
  return g;
}

io::Session prediction_session(const runtime::ModelBundle& b, const TrackInput& in, const TrackOutput& o,
                         const std::string& created_by) {
  io::Session s;
  const std::string stem = fs::path(in.source).stem().string();
  if (in.from_session) {
    const io::Session& src = in.session;
    s.subject = src.subject;
    s.session = src.session;
    s.source = src.source;
  } else {
    s.subject = stem;
    s.session = stem;
    s.source = io::SessionSource::kRecorded;
  }
  s.hand = b.hand;
  s.fps = in.fps;
  s.marker_names = b.marker_names;
  s.joint_names = b.joint_names;
  s.hand_model = b.hand_model;
  s.created_by = created_by;
  s.resize(in.T);
  s.time = in.time;
  const int M = in.M, J = b.num_joints();
  s.pred_angles.assign(size_t(in.T) * J, kNaN);
  s.pred_X_WH.assign(size_t(in.T) * 7, kNaN);
  s.pred_filled.assign(size_t(in.T) * M, 0);
  for (int64_t t = 0; t < in.T; ++t) {
    const bool pose = o.status[t] != uint8_t(runtime::TrackStatus::kNoPose);
    for (int m = 0; m < M; ++m) {
      const size_t i = size_t(t) * M + m;
      const bool observed = in.vis[i] != 0 && o.predicted[i] == 0;
      if (!observed && !pose) continue;  // nothing known: NaN / invisible
      s.markers_visible[i] = in.vis[i] != 0 ? 1 : 0;  // the input visibility
      s.pred_filled[i] = observed ? 0 : 1;
      for (int k = 0; k < 3; ++k) s.markers_p_W[i * 3 + k] = o.p_W[i * 3 + k];
    }
    if (!pose) continue;
    std::copy_n(&o.angles[size_t(t) * J], J, &s.pred_angles[size_t(t) * J]);
    std::copy_n(&o.X_WH[size_t(t) * 7], 7, &s.pred_X_WH[size_t(t) * 7]);
  }
  // Keep the input's ground truth when it describes the same joints (for evaluation).
  if (in.from_session && in.session.joint_names == b.joint_names) {
    s.truth_angles = in.session.truth_angles;
    s.truth_X_WH = in.session.truth_X_WH;
    s.fused_angles = in.session.fused_angles;
    s.fused_X_WH = in.session.fused_X_WH;
    s.fused_valid = in.session.fused_valid;
    s.fused_residual = in.session.fused_residual;
  } else if (in.from_session && (in.session.has_truth() || in.session.has_fused())) {
    if (b.has_joints())
      core::log_warn(in.source, ": its truth / fused angles use other joints than the model; not copied");
    else
      core::log_info(in.source, ": its truth / fused angles are not copied (the model is marker-only: no joint angles)");
  }
  return s;
}

}  // namespace fingertrack::replay
