#include "fingertrack/view/scene.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <memory>
#include <optional>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/fusion/glove_angles.h"
#include "fingertrack/hand/hand_model.h"

namespace fingertrack::view {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

int find_name(const std::vector<std::string>& names, const std::string& name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : int(it - names.begin());
}

bool finite_pose(const float* X) {
  for (int k = 0; k < 7; ++k)
    if (!std::isfinite(X[k])) return false;
  return true;
}

// One angle source as the frame loop reads it.
struct Source {
  std::string name, kind;
  std::shared_ptr<const hand::HandModel> model;   // null: wrist frame only
  std::vector<int> dof_from_file;           // per model dof: column of `angles`, -1 = absent (0)
  const float* angles = nullptr;            // [T, J] in the session's joint order
  int J = 0;
  const float* X_WH = nullptr;              // [T, 7]
  const uint8_t* valid = nullptr;           // [T] or null
  std::optional<fusion::GloveAngleSolver> glove;
  const float* q_WS = nullptr;              // [T, S, 4] (glove)
  int S = 0;
  std::vector<double> q_WS_frame;           // one frame of q_WS (glove scratch)
  std::vector<int> clip_bone;               // per clip bone: model bone index, -1 = absent
  // Per frame (scratch).
  std::optional<hand::HandData> data;
  std::vector<double> q;                    // model dof order
  std::vector<uint8_t> q_known;             // model dof: angle given by the file
  bool ok = false;
};

std::shared_ptr<const hand::HandModel> parse_model(const io::Session& s, const std::string& where,
                                             std::vector<std::string>* notes) {
  if (s.hand_model.empty()) {
    notes->push_back(where + " stores no hand model: no skeleton, wrist frames only");
    return nullptr;
  }
  try {
    return std::make_shared<const hand::HandModel>(hand::HandModel::parse(s.hand_model, where + " hand_model attribute"));
  } catch (const core::InputError& e) {
    notes->push_back(std::string("no skeleton: ") + e.what());
    return nullptr;
  }
}

void map_dofs(Source* src, const std::vector<std::string>& joint_names, std::vector<std::string>* notes) {
  if (!src->model) return;
  const hand::HandModel& m = *src->model;
  src->dof_from_file.assign(size_t(m.num_dofs()), -1);
  src->q_known.assign(size_t(m.num_dofs()), 0);
  int missing = 0;
  for (int d = 0; d < m.num_dofs(); ++d) {
    src->dof_from_file[size_t(d)] = find_name(joint_names, m.dofs()[size_t(d)].name);
    src->q_known[size_t(d)] = src->dof_from_file[size_t(d)] >= 0;
    missing += src->dof_from_file[size_t(d)] < 0;
  }
  if (missing > 0)
    notes->push_back(src->name + ": " + std::to_string(missing) + " of the hand model's angles are not in the file (drawn at 0)");
}

// Fills src->q / X / ok for frame t; false when the source has no pose there.
bool eval_source(Source* s, int64_t t, Eigen::Isometry3d* X) {
  s->ok = false;
  if (!s->X_WH || !finite_pose(s->X_WH + 7 * t)) return false;
  if (s->valid && !s->valid[t]) return false;
  *X = core::pose_from_array7(s->X_WH + 7 * t);
  if (!s->model) return s->ok = true;
  if (s->glove) {
    s->q_WS_frame.resize(size_t(4 * s->S));
    for (int k = 0; k < 4 * s->S; ++k) s->q_WS_frame[size_t(k)] = s->q_WS[size_t(t) * 4 * s->S + k];
    s->glove->solve(s->q_WS_frame.data(), s->q.data());
  } else {
    for (size_t d = 0; d < s->q.size(); ++d) {
      const int c = s->dof_from_file[d];
      s->q[d] = c >= 0 ? double(s->angles[size_t(t) * s->J + c]) : 0.0;
      if (!std::isfinite(s->q[d])) return false;
    }
  }
  s->model->forward_kinematics(*X, s->q.data(), &*s->data);
  return s->ok = true;
}

// Max-pools full-rate values into the kept frames (NaN ignored).
void pool(std::vector<float>* out, int64_t t, int stride, double v) {
  if (!std::isfinite(v)) return;
  float& o = (*out)[size_t(t / stride)];
  if (!std::isfinite(o) || float(v) > o) o = float(v);
}

// An error series against the reference source.
struct Pair {
  int src = 0;
  std::vector<std::pair<int, int>> dofs;  // (source dof, reference dof) of the same name
  size_t angle_series = 0, position_series = 0;
};

// What the steps of clip_from_session share: the (sliced) inputs, the decimation, the clip.
struct ClipBuild {
  const io::Session& base;
  const io::Session* pred;  // null: no prediction file
  const std::string& where;
  ViewClip& c;
  int64_t T, Tk;
  int st, M;
  std::vector<int> pm;  // prediction marker of each base marker
  bool base_filled = false, pred_filled = false;
  int64_t hidden_truth = 0, filled = 0;
  std::vector<std::unique_ptr<Source>> srcs;
  int ref = -1;  // source the errors are against
  std::vector<Pair> pairs;
  long ms = -1, rs = -1;  // marker error and fusion residual series, -1 = none

  size_t new_series(const std::string& name, const std::string& unit, const std::string& source) {
    c.series.push_back({name, unit, source, std::vector<float>(size_t(Tk), kNaNf)});
    return c.series.size() - 1;
  }
};

// The prediction must be a track output of this recording: same frames, same times, and
// some of its markers; fills b->pm.
void match_prediction(ClipBuild* b) {
  const io::Session& base = b->base;
  const io::Session* pred = b->pred;
  const std::string& where = b->where;
  const int64_t T = b->T;
  FT_CHECK_INPUT(pred->num_frames == T, where, "the prediction has ", pred->num_frames, " frames, the session ", T,
                 ": not a track output of this recording");
  for (int64_t t = 0; t < T; ++t)
    FT_CHECK_INPUT(std::abs(pred->time[size_t(t)] - base.time[size_t(t)]) <= 1e-6, where, "frame ", t,
                   ": the prediction's time ", pred->time[size_t(t)], " s differs from the session's ", base.time[size_t(t)],
                   " s: not a track output of this recording");
  int found = 0;
  for (int m = 0; m < b->M; ++m) {
    b->pm.push_back(find_name(pred->marker_names, base.marker_names[size_t(m)]));
    found += b->pm.back() >= 0;
  }
  FT_CHECK_INPUT(found > 0, where, "the prediction has none of the session's markers");
}

// The kept frames' marker positions and flags (seen / hidden truth / filled).
void copy_markers(ClipBuild* b) {
  const io::Session& base = b->base;
  const io::Session* pred = b->pred;
  ViewClip& c = b->c;
  const int M = b->M, st = b->st;
  c.p_W.assign(size_t(b->Tk) * M * 3, kNaNf);
  c.marker_flags.assign(size_t(b->Tk) * M, 0);
  if (b->base_filled || b->pred_filled) c.filled_p_W.assign(size_t(b->Tk) * M * 3, kNaNf);
  for (int64_t k = 0; k < b->Tk; ++k) {
    const int64_t t = k * st;
    for (int m = 0; m < M; ++m) {
      const size_t i = size_t(t) * M + m, o = size_t(k) * M + m;
      const float* p = &base.markers_p_W[i * 3];
      const bool seen = base.markers_visible[i] != 0;
      uint8_t f = 0;
      if (seen) std::copy_n(p, 3, &c.p_W[o * 3]);
      if (pred) {
        const int q = b->pm[size_t(m)];
        const size_t j = q >= 0 ? size_t(t) * pred->num_markers() + q : 0;
        const bool pred_seen = q >= 0 && pred->markers_visible[j] != 0;
        if (seen) f = pred_seen || q < 0 ? kSeen : kHiddenTruth;
        if (q >= 0 && b->pred_filled && pred->pred_filled[j] && std::isfinite(pred->markers_p_W[j * 3]) && !pred_seen) {
          f |= kFilled;
          std::copy_n(&pred->markers_p_W[j * 3], 3, &c.filled_p_W[o * 3]);
        }
      } else {
        if (seen) f = kSeen;
        if (b->base_filled && base.pred_filled[i] && std::isfinite(p[0])) {
          f = kFilled;  // a track output: the position is the model's estimate
          std::copy_n(p, 3, &c.filled_p_W[o * 3]);
          for (int d = 0; d < 3; ++d) c.p_W[o * 3 + d] = kNaNf;
        }
      }
      b->hidden_truth += (f & kHiddenTruth) != 0;
      b->filled += (f & kFilled) != 0;
      c.marker_flags[o] = f;
    }
  }
}

// The skeleton sources (truth, fused, glove-only, predictions) and the clip's bones.
void add_sources(ClipBuild* b, const ClipOptions& opt) {
  const io::Session& base = b->base;
  const io::Session* pred = b->pred;
  const std::string& where = b->where;
  ViewClip& c = b->c;
  const auto base_model = parse_model(base, where, &c.notes);
  std::shared_ptr<const hand::HandModel> pred_model;
  if (pred && pred->has_pred()) pred_model = pred->pred_angles.empty() ? nullptr : parse_model(*pred, where + " (prediction)", &c.notes);
  const hand::HandModel* topo = base_model ? base_model.get() : pred_model.get();
  if (topo)
    for (const hand::BoneSpec& bs : topo->bones()) {
      c.bone_names.push_back(bs.name);
      c.bone_parent.push_back(bs.parent);
    }
  std::vector<std::unique_ptr<Source>>& srcs = b->srcs;
  auto add = [&](const std::string& name, const std::string& kind, std::shared_ptr<const hand::HandModel> model,
                 const io::Session& s, const std::vector<float>& angles, const std::vector<float>& X, const uint8_t* valid) {
    auto src = std::make_unique<Source>();
    src->name = name;
    src->kind = kind;
    src->model = angles.empty() ? nullptr : model;
    src->angles = angles.empty() ? nullptr : angles.data();
    src->J = s.num_joints();
    src->X_WH = X.data();
    src->valid = valid;
    map_dofs(src.get(), s.joint_names, &c.notes);
    srcs.push_back(std::move(src));
    return srcs.back().get();
  };
  if (base.has_truth()) add("truth", "truth", base_model, base, base.truth_angles, base.truth_X_WH, nullptr);
  if (base.has_fused()) add("fused", "fused", base_model, base, base.fused_angles, base.fused_X_WH, base.fused_valid.data());
  if (opt.glove_only && base.num_sensors() > 0 && base_model && base_model->num_sensors() > 0 && base.num_joints() > 0) {
    const std::vector<float>& X = base.has_fused() ? base.fused_X_WH : base.truth_X_WH;
    if (X.empty()) {
      c.notes.push_back("glove-only angles not shown: no fused or true wrist pose to place them at");
    } else if (base_model->sensor_names() != base.sensor_names) {
      c.notes.push_back("glove-only angles not shown: the file's glove sensors differ from its hand model's");
    } else {
      Source* g = add("glove-only", "glove", base_model, base, base.truth_angles.empty() ? base.fused_angles : base.truth_angles,
                      X, base.has_fused() ? base.fused_valid.data() : nullptr);
      std::vector<Eigen::Quaterniond> R_BS;
      for (const hand::SensorSpec& sp : base_model->sensors()) R_BS.push_back(sp.R_BS);
      g->glove.emplace(*base_model, R_BS);
      g->q_WS = base.imu_q_WS.data();
      g->S = base.num_sensors();
      g->angles = nullptr;
      g->q_known.assign(size_t(base_model->num_dofs()), 1);
      c.notes.push_back("glove-only: the glove's angles through the hand model's sensor mountings (uncalibrated), at the " +
                        std::string(base.has_fused() ? "fused" : "true") + " wrist pose");
    }
  }
  const bool two_preds = base.has_pred() && pred && pred->has_pred();
  if (base.has_pred()) {
    const auto m = base.pred_angles.empty() ? nullptr : base_model;
    add(two_preds ? "predicted (" + where + ")" : "predicted", "predicted", m, base, base.pred_angles, base.pred_X_WH, nullptr);
    if (base.pred_angles.empty()) c.notes.push_back("the prediction is a marker-only model's: filled markers and wrist pose, no angles");
  }
  if (pred && pred->has_pred()) {
    add(two_preds ? "predicted (2)" : "predicted", "predicted", pred_model, *pred, pred->pred_angles, pred->pred_X_WH, nullptr);
    if (pred->pred_angles.empty()) c.notes.push_back("the prediction is a marker-only model's: filled markers and wrist pose, no angles");
  }
  for (auto& s : srcs) {
    if (!s->model) continue;
    s->data.emplace(s->model->make_data());
    s->q.assign(size_t(s->model->num_dofs()), 0.0);
    for (const std::string& bn : c.bone_names) s->clip_bone.push_back(s->model->bone_index(bn));
  }
  for (auto& s : srcs) {
    SkeletonSource out;
    out.name = s->name;
    out.kind = s->kind;
    out.X_WH.assign(size_t(b->Tk) * 7, kNaNf);
    if (s->model && topo) out.joints_p_W.assign(size_t(b->Tk) * c.num_bones() * 3, kNaNf);
    c.sources.push_back(std::move(out));
  }
}

// Error series against the truth, else the fusion; then the marker and residual series.
void add_series(ClipBuild* b) {
  const std::vector<std::unique_ptr<Source>>& srcs = b->srcs;
  ViewClip& c = b->c;
  int& ref = b->ref;
  for (size_t i = 0; i < srcs.size() && ref < 0; ++i)
    if (srcs[i]->kind == "truth" && srcs[i]->model) ref = int(i);
  for (size_t i = 0; i < srcs.size() && ref < 0; ++i)
    if (srcs[i]->kind == "fused" && srcs[i]->model) ref = int(i);
  if (ref >= 0) {
    const Source& r = *srcs[size_t(ref)];
    for (size_t i = 0; i < srcs.size(); ++i) {
      const Source& s = *srcs[i];
      if (int(i) == ref || !s.model) continue;
      Pair p;
      p.src = int(i);
      for (int d = 0; d < s.model->num_dofs(); ++d) {
        const int rd = r.model->dof_index(s.model->dofs()[size_t(d)].name);
        if (rd >= 0 && s.q_known[size_t(d)] && r.q_known[size_t(rd)]) p.dofs.push_back({d, rd});
      }
      const std::string vs = s.name + " vs " + r.name;
      if (!p.dofs.empty()) p.angle_series = b->new_series(vs + ": joint angles (RMS)", "deg", s.name);
      p.position_series = b->new_series(vs + ": joint positions (mean)", "cm", s.name);
      b->pairs.push_back(p);
    }
  } else if (!srcs.empty()) {
    c.notes.push_back("no true or fused angles: no joint error to plot");
  }
  const bool marker_series = b->hidden_truth > 0 || (b->pred && b->pred_filled);
  if (marker_series && b->hidden_truth > 0) b->ms = long(b->new_series("filled markers vs recorded (RMS over hidden)", "cm", "markers"));
  const bool residual = b->base.has_fused() && !b->base.fused_residual.empty();
  if (residual) b->rs = long(b->new_series("fusion marker residual (RMS)", "cm", "fused"));
  if (b->filled > 0 && b->hidden_truth == 0 && b->pred)
    c.notes.push_back("no marker was hidden from the model that the recording saw: no marker error to plot");
}

// Frame t's joint errors of every pair, pooled into the kept frames.
void pool_joint_errors(ClipBuild* b, int64_t t) {
  const int B = b->c.num_bones();
  for (const Pair& p : b->pairs) {
    const Source& s = *b->srcs[size_t(p.src)];
    const Source& r = *b->srcs[size_t(b->ref)];
    if (!s.ok || !r.ok) continue;
    if (!p.dofs.empty()) {
      double sq = 0;
      for (const auto& [d, rd] : p.dofs) sq += std::pow(core::wrap_angle(s.q[size_t(d)] - r.q[size_t(rd)]), 2);
      pool(&b->c.series[p.angle_series].values, t, b->st, std::sqrt(sq / double(p.dofs.size())) * core::kDegPerRad);
    }
    double sum = 0;
    int n = 0;
    for (int bi = 0; bi < B; ++bi) {
      const int sb = s.clip_bone[size_t(bi)], rb = r.clip_bone[size_t(bi)];
      if (sb < 0 || rb < 0) continue;
      sum += (s.data->X_WB[size_t(sb)].translation() - r.data->X_WB[size_t(rb)].translation()).norm();
      ++n;
    }
    if (n > 0) pool(&b->c.series[p.position_series].values, t, b->st, sum / n * core::kCmPerM);
  }
}

// Frame t's error of the prediction's filled markers against the recorded ones it hid.
void pool_marker_error(ClipBuild* b, int64_t t) {
  const io::Session& base = b->base;
  const io::Session* pred = b->pred;
  double sq = 0;
  int n = 0;
  for (int m = 0; m < b->M; ++m) {
    const int q = b->pm[size_t(m)];
    if (q < 0) continue;
    const size_t i = size_t(t) * b->M + m, j = size_t(t) * pred->num_markers() + q;
    if (!base.markers_visible[i] || pred->markers_visible[j] || !b->pred_filled || !pred->pred_filled[j]) continue;
    double e = 0;
    for (int d = 0; d < 3; ++d) e += std::pow(double(pred->markers_p_W[j * 3 + d]) - base.markers_p_W[i * 3 + d], 2);
    if (!std::isfinite(e)) continue;
    sq += e;
    ++n;
  }
  if (n > 0) pool(&b->c.series[size_t(b->ms)].values, t, b->st, std::sqrt(sq / n) * core::kCmPerM);
}

// One pass over the full-rate frames: kinematics, errors, the kept frames' joints.
void frame_pass(ClipBuild* b) {
  ViewClip& c = b->c;
  const int B = c.num_bones(), st = b->st;
  std::vector<Eigen::Isometry3d> X(b->srcs.size());
  for (int64_t t = 0; t < b->T; ++t) {
    const bool keep = t % st == 0;
    const int64_t k = t / st;
    for (size_t i = 0; i < b->srcs.size(); ++i) {
      Source& s = *b->srcs[i];
      if (!eval_source(&s, t, &X[i]) || !keep) continue;
      core::pose_to_array7(X[i], &c.sources[i].X_WH[size_t(k) * 7]);
      if (!s.model || c.sources[i].joints_p_W.empty()) continue;
      for (int bi = 0; bi < B; ++bi) {
        const int mb = s.clip_bone[size_t(bi)];
        if (mb < 0) continue;
        const Eigen::Vector3d p = s.data->X_WB[size_t(mb)].translation();
        for (int d = 0; d < 3; ++d) c.sources[i].joints_p_W[(size_t(k) * B + bi) * 3 + d] = float(p[d]);
      }
    }
    pool_joint_errors(b, t);
    if (b->ms >= 0 && b->pred) pool_marker_error(b, t);
    if (b->rs >= 0 && b->base.fused_valid[size_t(t)])
      pool(&c.series[size_t(b->rs)].values, t, st, double(b->base.fused_residual[size_t(t) * 2]) * core::kCmPerM);
  }
}

}  // namespace

int ViewClip::source_index(const std::string& n) const {
  for (size_t i = 0; i < sources.size(); ++i)
    if (sources[i].name == n) return int(i);
  return -1;
}
int ViewClip::bone_index(const std::string& n) const { return find_name(bone_names, n); }
int ViewClip::marker_index(const std::string& n) const { return find_name(marker_names, n); }

void ViewClip::check() const {
  const size_t T = size_t(num_frames()), M = size_t(num_markers()), B = size_t(num_bones());
  FT_ASSERT(p_W.size() == T * M * 3 && marker_flags.size() == T * M, "clip ", name, ": marker arrays");
  FT_ASSERT(filled_p_W.empty() || filled_p_W.size() == T * M * 3, "clip ", name, ": filled array");
  FT_ASSERT(bone_parent.size() == B, "clip ", name, ": bone parents");
  for (const auto& s : sources)
    FT_ASSERT(s.X_WH.size() == T * 7 && (s.joints_p_W.empty() || s.joints_p_W.size() == T * B * 3), "clip ", name,
              ": source ", s.name);
  for (const auto& e : series) FT_ASSERT(e.values.size() == T, "clip ", name, ": series ", e.name);
}

void ClipOptions::validate() const {
  const std::string w = "view options";
  FT_CHECK_INPUT(max_frames >= 2, w, "max_frames = ", max_frames, ": must be >= 2");
  FT_CHECK_INPUT(!(start_s >= end_s), w, "start_s = ", start_s, " is not before end_s = ", end_s);
  FT_CHECK_INPUT(up_axis == "y" || up_axis == "z", w, "up_axis = '", up_axis, "': must be y or z");
}

ViewClip clip_from_session(const io::Session& base_in, const io::Session* pred_in, const std::string& where,
                           const ClipOptions& opt) {
  opt.validate();
  const bool ranged = !std::isnan(opt.start_s) || !std::isnan(opt.end_s);
  const io::Session base = ranged ? io::slice_session_time(base_in, opt.start_s, opt.end_s) : base_in;
  std::optional<io::Session> pred_slice;
  if (pred_in && ranged) pred_slice = io::slice_session_time(*pred_in, opt.start_s, opt.end_s);
  const io::Session* pred = pred_in ? (ranged ? &*pred_slice : pred_in) : nullptr;
  const int64_t T = base.num_frames;
  FT_CHECK_INPUT(T > 0, where, ranged ? "the time range holds no frame" : "has no frames");

  ViewClip c;
  c.name = base.session;
  c.source_fps = base.fps;
  c.up_axis = opt.up_axis;
  c.stride = int((T + opt.max_frames - 1) / opt.max_frames);
  const int st = c.stride;
  const int64_t Tk = (T + st - 1) / st;
  c.first_source_frame = 0;
  c.marker_names = base.marker_names;
  for (int64_t k = 0; k < Tk; ++k) c.time.push_back(base.time[size_t(k * st)]);
  if (st > 1)
    c.notes.push_back("decimated: 1 frame in " + std::to_string(st) + " of " + std::to_string(T) +
                      " is shown; the error plot holds the largest value of each " + std::to_string(st) + " frames");

  ClipBuild b{base, pred, where, c, T, Tk, st, base.num_markers()};
  if (pred) match_prediction(&b);
  b.base_filled = !base.pred_filled.empty();
  b.pred_filled = pred && !pred->pred_filled.empty();
  copy_markers(&b);
  if (pred && b.base_filled) c.notes.push_back(where + " is itself a track output: its filled markers are left out, the prediction's are shown");
  add_sources(&b, opt);
  add_series(&b);
  frame_pass(&b);
  // Opens on the prediction's joint error, else the filled markers' error.
  for (size_t i = 0; i < c.series.size() && c.default_series < 0; ++i)
    if (c.series[i].unit == "deg" && c.series[i].source.rfind("predicted", 0) == 0) c.default_series = int(i);
  if (c.default_series < 0) c.default_series = int(b.ms);
  if (b.srcs.empty()) c.notes.push_back("no angles in the file (no truth, fusion or prediction): markers only");
  c.check();
  return c;
}

}  // namespace fingertrack::view
