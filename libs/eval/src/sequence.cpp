#include "fingertrack/eval/sequence.h"

#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"

namespace fingertrack::eval {

AngleSource parse_angle_source(const std::string& text, const std::string& where) {
  if (text == "auto") return AngleSource::kAuto;
  if (text == "truth") return AngleSource::kTruth;
  if (text == "fused") return AngleSource::kFused;
  throw core::InputError(where, "unknown angle source '" + text + "'; valid: auto, truth, fused");
}

const char* to_string(AngleSource source) {
  switch (source) {
    case AngleSource::kAuto: return "auto";
    case AngleSource::kTruth: return "truth";
    case AngleSource::kFused: return "fused";
  }
  return "?";
}

int64_t EvalSequence::num_complete() const {
  int64_t n = 0;
  for (uint8_t c : complete) n += c;
  return n;
}

EvalSequence sequence_from_session(const io::Session& s, AngleSource angles, const std::string& where) {
  const int64_t T = s.num_frames;
  const int M = s.num_markers(), J = s.num_joints();
  FT_CHECK_INPUT(M > 0, where, "the session has no markers");
  FT_CHECK_INPUT(int64_t(s.markers_p_W.size()) == T * M * 3 &&
                     int64_t(s.markers_visible.size()) == T * M && int64_t(s.time.size()) == T,
                 where, "marker arrays do not match ", T, " frames x ", M, " markers");
  EvalSequence q;
  q.name = s.session.empty() ? where : s.session;
  q.subject = s.subject;
  q.fps = s.fps;
  q.num_frames = T;
  q.marker_names = s.marker_names;
  q.hand_model_text = s.hand_model;
  q.time = s.time;
  q.p_W.resize(size_t(T) * M * 3);
  q.visible.resize(size_t(T) * M);
  q.complete.assign(size_t(T), 1);
  for (int64_t t = 0; t < T; ++t) {
    for (int m = 0; m < M; ++m) {
      const size_t i = size_t(t) * M + m;
      bool finite = true;
      for (int k = 0; k < 3; ++k) finite = finite && std::isfinite(s.markers_p_W[3 * i + k]);
      const bool vis = s.markers_visible[i] != 0;
      FT_CHECK_INPUT(!vis || finite, where, "frame ", t, " marker ", s.marker_names[m],
                     ": flagged visible but its position is not finite");
      q.visible[i] = vis ? 1 : 0;
      for (int k = 0; k < 3; ++k)
        q.p_W[3 * i + k] = vis ? double(s.markers_p_W[3 * i + k])
                               : std::numeric_limits<double>::quiet_NaN();
      if (!vis) q.complete[size_t(t)] = 0;
    }
  }
  for (int64_t t = 1; t < T; ++t)
    FT_CHECK_INPUT(q.time[t] > q.time[t - 1], where, "/time is not increasing at frame ", t);

  const bool use_truth =
      angles == AngleSource::kTruth || (angles == AngleSource::kAuto && s.has_truth());
  const bool use_fused = !use_truth && (angles == AngleSource::kFused || s.has_fused());
  if (angles == AngleSource::kTruth)
    FT_CHECK_INPUT(s.has_truth(), where, "no /truth/angles (asked for --angles truth)");
  if (angles == AngleSource::kFused)
    FT_CHECK_INPUT(s.has_fused(), where, "no /fused/angles (asked for --angles fused; run fuse)");
  if (use_truth || use_fused) {
    const std::vector<float>& src = use_truth ? s.truth_angles : s.fused_angles;
    FT_CHECK_INPUT(int64_t(src.size()) == T * J, where, "angles do not match ", T, " x ", J);
    q.joint_names = s.joint_names;
    q.angle_source = use_truth ? "truth" : "fused";
    q.angles.resize(src.size());
    q.angles_valid.assign(size_t(T), 1);
    for (int64_t t = 0; t < T; ++t) {
      bool ok = use_truth || (!s.fused_valid.empty() && s.fused_valid[size_t(t)] != 0);
      for (int j = 0; j < J; ++j) {
        const double a = src[size_t(t) * J + j];
        q.angles[size_t(t) * J + j] = a;
        ok = ok && std::isfinite(a);
      }
      q.angles_valid[size_t(t)] = ok ? 1 : 0;
    }
    if (!s.hand_model.empty()) {
      try {
        const hand::HandModel model = hand::HandModel::parse(s.hand_model, where + " hand_model attribute");
        std::vector<std::string> fingers;
        for (const auto& n : q.joint_names) {
          const int d = model.dof_index(n);
          if (d < 0) break;
          fingers.push_back(model.bones()[size_t(model.dofs()[size_t(d)].bone)].finger);
        }
        if (fingers.size() == q.joint_names.size()) q.joint_fingers = fingers;
      } catch (const core::InputError& e) {
        core::log_warn(where, ": hand model not used for per-finger errors: ", e.what());
      }
    }
  }
  return q;
}

}  // namespace fingertrack::eval
