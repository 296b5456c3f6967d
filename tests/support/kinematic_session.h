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
#include "fingertrack/io/recording.h"
#include "fingertrack/io/session.h"
#include "test_support.h"

namespace fingertrack::testing {

inline const hand::HandModel& reference_hand() {
  static const hand::HandModel model = hand::HandModel::load(config_path("hand/pavllo2018.toml"));
  return model;
}

struct KinematicSessionOptions {
  std::string subject = "S1";
  std::string name = "S1_01";
  int64_t frames = 300;
  double fps = 60.0;
  io::SessionSource source = io::SessionSource::kSimulated;
  std::string created_by = "fingertrack test";
  bool truth = true;  // write /truth (the angles and wrist poses the markers come from)
  bool glove = false; // write /imu: the model's sensors, oriented as its bones (R_WS)
};

// angles(time, double* q) fills num_dofs() angles; wrist(time) is X_WH; hidden(t, m) says
// whether marker m is hidden in frame t (called for every frame and marker, in that order).
template <class Angles, class Wrist, class Hidden>
io::Session make_kinematic_session(const hand::HandModel& model, const KinematicSessionOptions& o,
                               Angles angles, Wrist wrist, Hidden hidden) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  io::Session s;
  s.subject = o.subject;
  s.session = o.name;
  s.hand = model.hand_side();
  s.fps = o.fps;
  s.source = o.source;
  s.marker_names = model.marker_names();
  s.joint_names = model.joint_names();
  s.hand_model = model.config_text();
  s.created_by = o.created_by;
  if (o.glove) s.sensor_names = model.sensor_names();
  s.resize(o.frames);
  const int64_t T = o.frames;
  const int M = model.num_markers(), J = model.num_dofs();
  if (o.truth) {
    s.truth_angles.assign(size_t(T * J), 0.0f);
    s.truth_X_WH.assign(size_t(T * 7), 0.0f);
  }
  hand::HandData data = model.make_data();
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
    for (int k = 0; o.glove && k < model.num_sensors(); ++k) {
      Eigen::Quaterniond q = data.R_WS[size_t(k)];
      if (q.w() < 0) q.coeffs() = -q.coeffs();
      core::quat_to_wxyz(q.normalized(), &s.imu_q_WS[size_t((t * model.num_sensors() + k) * 4)]);
    }
    if (o.truth) {
      for (int j = 0; j < J; ++j) s.truth_angles[size_t(t * J + j)] = float(q[size_t(j)]);
      core::pose_to_array7(X_WH, &s.truth_X_WH[size_t(t * 7)]);
    }
  }
  return s;
}

// The /imu of a session as an inertial glove exports it: a BVH of one root joint per sensor
// (ZXY rotation channels) whose rotation is the sensor's world orientation, at the session's
// frame rate. With write_bvh it is a glove file for import (`fuse --glove`, recipe `glove`).
inline io::GloveRecording glove_recording_of(const io::Session& s) {
  io::GloveRecording g;
  for (const std::string& n : s.sensor_names) {
    io::GloveJoint j;
    j.name = n;
    j.channels = {io::BvhChannel::kZrotation, io::BvhChannel::kXrotation, io::BvhChannel::kYrotation};
    g.joints.push_back(j);
  }
  g.frame_time_s = 1.0 / s.fps;
  g.resize(s.num_frames);
  for (size_t i = 0; i < s.imu_q_WS.size(); ++i) g.q_PJ[i] = double(s.imu_q_WS[i]);
  g.source = s.session + ".bvh";
  return g;
}

// The /markers of a session as a marker table (time, positions, visibility).
inline io::MarkerRecording marker_recording_of(const io::Session& s) {
  io::MarkerRecording r;
  r.names = s.marker_names;
  r.rate_hz = s.fps;
  r.resize(s.num_frames);
  r.time = s.time;
  r.p = s.markers_p_W;
  r.visible = s.markers_visible;
  r.source = s.session + ".csv";
  return r;
}

}  // namespace fingertrack::testing
