#pragma once
// The one synthetic-session generator of the tests that need a moving hand: a hand model
// (by default the reference glove's, configs/hand/pavllo2018.toml) driven through time by
// forward kinematics. The caller gives the motion (angles and wrist pose of a time) and
// which markers are hidden; hidden markers are NaN and 0 in the mask, as in real files.
// (session_fixture.h is the other kind: random values in every group, for file tests.)
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"
#include "test_support.h"

namespace fingertrack::testing {

inline const HandModel& reference_hand() {
  static const HandModel model = HandModel::load(config_path("hand/pavllo2018.toml"));
  return model;
}

struct KinematicSessionOptions {
  std::string subject = "S1";
  std::string name = "S1_01";
  int64_t frames = 300;
  double fps = 60.0;
  SessionSource source = SessionSource::kSimulated;
  std::string created_by = "fingertrack test";
  bool truth = true;  // write /truth (the angles and wrist poses the markers come from)
};

// angles(time, double* q) fills num_dofs() angles; wrist(time) is X_WH; hidden(t, m) says
// whether marker m is hidden in frame t (called for every frame and marker, in that order).
template <class Angles, class Wrist, class Hidden>
Session make_kinematic_session(const HandModel& model, const KinematicSessionOptions& o,
                               Angles angles, Wrist wrist, Hidden hidden) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  Session s;
  s.subject = o.subject;
  s.session = o.name;
  s.hand = model.hand_side();
  s.fps = o.fps;
  s.source = o.source;
  s.marker_names = model.marker_names();
  s.joint_names = model.joint_names();
  s.hand_model = model.config_text();
  s.created_by = o.created_by;
  s.resize(o.frames);
  const int64_t T = o.frames;
  const int M = model.num_markers(), J = model.num_dofs();
  if (o.truth) {
    s.truth_angles.assign(size_t(T * J), 0.0f);
    s.truth_X_WH.assign(size_t(T * 7), 0.0f);
  }
  HandData data = model.make_data();
  std::vector<double> q(static_cast<size_t>(J));
  for (int64_t t = 0; t < T; ++t) {
    const double time = double(t) / o.fps;
    s.time[size_t(t)] = time;
    angles(time, q.data());
    const Eigen::Isometry3d X_WH = wrist(time);
    model.forward_kinematics(X_WH, q.data(), &data);
    for (int m = 0; m < M; ++m) {
      const size_t i = size_t(t * M + m);
      const bool hide = hidden(t, m);
      s.markers_visible[i] = hide ? 0 : 1;
      for (int k = 0; k < 3; ++k) s.markers_p_W[3 * i + size_t(k)] = hide ? nan : float(data.p_WM(k, m));
    }
    if (o.truth) {
      for (int j = 0; j < J; ++j) s.truth_angles[size_t(t * J + j)] = float(q[size_t(j)]);
      pose_to_array7(X_WH, &s.truth_X_WH[size_t(t * 7)]);
    }
  }
  return s;
}

}  // namespace fingertrack::testing
