#pragma once
// The sessions the viewer tests show: the reference glove's hand model moving (truth, glove,
// a fusion 0.02 rad off the truth), the index tip LMIF unrecorded in frames 50..79, and what
// `track --h5` would write for it: predicted angles 0.05 rad off the truth, the middle tip
// LINF hidden from the tracker in frames 100..159 and filled 1 cm beside its recording.
#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/io/session.h"
#include "kinematic_session.h"

namespace fingertrack::testing {

constexpr double kFusedOffset = 0.02, kPredOffset = 0.05, kFillOffset = 0.01;

inline bool demo_hidden(int64_t t, int m) {
  return reference_hand().marker_names()[size_t(m)] == "LMIF" && t >= 50 && t < 80;
}

inline io::Session demo_session(int64_t frames = 240, bool truth = true, bool glove = true, bool fused = true) {
  const hand::HandModel& hand = reference_hand();
  KinematicSessionOptions o;
  o.frames = frames;
  o.truth = truth;
  o.glove = glove;
  io::Session s = make_kinematic_session(
      hand, o,
      [&](double t, double* q) {
        for (int k = 0; k < hand.num_dofs(); ++k) q[k] = 0.25 + 0.2 * std::sin(1.3 * t + 0.7 * k);
      },
      [](double t) {
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        X.linear() = Eigen::AngleAxisd(0.2 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        X.translation() = Eigen::Vector3d(0.1 * t, 0.2, 1.0);
        return X;
      },
      demo_hidden);
  if (fused && truth) {
    const int64_t T = s.num_frames;
    s.fused_angles = s.truth_angles;
    for (auto& a : s.fused_angles) a += float(kFusedOffset);
    s.fused_X_WH = s.truth_X_WH;
    s.fused_valid.assign(size_t(T), 1);
    s.fused_residual.assign(size_t(T) * 2, 0.001f);
    for (int64_t t = 10; t < 13; ++t) {  // not usable: NaN allowed there
      s.fused_valid[size_t(t)] = 0;
      for (int j = 0; j < s.num_joints(); ++j) s.fused_angles[size_t(t) * s.num_joints() + j] = NAN;
    }
  }
  return s;
}

// A track output of `base` (which must have truth): joint_names empty = a marker-only model.
inline io::Session demo_prediction(const io::Session& base, bool marker_only = false) {
  io::Session p;
  p.subject = base.subject;
  p.session = base.session;
  p.hand = base.hand;
  p.fps = base.fps;
  p.source = base.source;
  p.marker_names = base.marker_names;
  if (!marker_only) p.joint_names = base.joint_names;
  p.hand_model = base.hand_model;
  p.created_by = "fingertrack test track";
  p.resize(base.num_frames);
  p.time = base.time;
  const int64_t T = base.num_frames;
  const int M = base.num_markers();
  const int linf = int(std::find(p.marker_names.begin(), p.marker_names.end(), "LINF") - p.marker_names.begin());
  p.pred_filled.assign(size_t(T) * M, 0);
  p.pred_X_WH = base.truth_X_WH;
  if (!marker_only) {
    p.pred_angles = base.truth_angles;
    for (auto& a : p.pred_angles) a += float(kPredOffset);
  }
  hand::HandData d = reference_hand().make_data();
  std::vector<double> q(size_t(reference_hand().num_dofs()));
  for (int64_t t = 0; t < T; ++t) {
    for (int m = 0; m < M; ++m) {
      const size_t i = size_t(t) * M + m;
      const bool hide = m == linf && t >= 100 && t < 160;
      if (base.markers_visible[i] && !hide) {
        p.markers_visible[i] = 1;
        for (int k = 0; k < 3; ++k) p.markers_p_W[3 * i + k] = base.markers_p_W[3 * i + k];
      } else if (hide) {
        p.pred_filled[i] = 1;
        for (int k = 0; k < 3; ++k) p.markers_p_W[3 * i + k] = base.markers_p_W[3 * i + k] + (k == 0 ? float(kFillOffset) : 0.f);
      } else {  // not recorded: filled where the true hand puts it
        for (int k = 0; k < reference_hand().num_dofs(); ++k) q[size_t(k)] = base.truth_angles[size_t(t) * base.num_joints() + k];
        reference_hand().forward_kinematics(core::pose_from_array7(&base.truth_X_WH[size_t(t) * 7]), q.data(), &d);
        p.pred_filled[i] = 1;
        for (int k = 0; k < 3; ++k) p.markers_p_W[3 * i + k] = float(d.p_WM(k, m));
      }
    }
  }
  return p;
}

}  // namespace fingertrack::testing
