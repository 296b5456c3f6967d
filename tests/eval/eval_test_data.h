#pragma once
// Small synthetic sessions and datasets for the evaluation tests: the reference glove's hand
// model (configs/hand/pavllo2018.toml, the 9 markers of hand.csv and the reference's 26 angles)
// moved through space by forward kinematics, angles oscillating inside their limits.
#include <Eigen/Geometry>
#include <cmath>
#include <string>
#include <vector>

#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "test_support.h"

namespace fingertrack::eval::testdata {

inline const HandModel& reference_hand() {
  static const HandModel model = HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
  return model;
}

// Angles of frame `time` (seconds): each angle oscillates around the middle of its limits.
inline std::vector<double> angles_at(const HandModel& model, double time, double phase) {
  std::vector<double> a(size_t(model.num_dofs()));
  for (int j = 0; j < model.num_dofs(); ++j) {
    const DofSpec& d = model.dofs()[size_t(j)];
    const double mid = 0.5 * (d.lower + d.upper), half = 0.5 * (d.upper - d.lower);
    a[size_t(j)] = mid + 0.5 * half * std::sin(1.3 * time + 0.7 * j + phase);
  }
  return a;
}

// T frames at fps; markers hidden where hide(t, m) is true.
template <typename Hide>
Session make_session(const std::string& name, const std::string& subject, int64_t T, double fps,
                     Hide hide, double phase = 0.0) {
  const HandModel& model = reference_hand();
  HandData data = model.make_data();
  Session s;
  s.subject = subject;
  s.session = name;
  s.fps = fps;
  s.hand = model.hand_side();
  s.marker_names = model.marker_names();
  s.joint_names = model.joint_names();
  s.hand_model = model.config_text();
  s.created_by = "test";
  s.resize(T);
  const int M = s.num_markers(), J = s.num_joints();
  s.truth_angles.assign(size_t(T) * J, 0.0f);
  s.truth_X_WH.assign(size_t(T) * 7, 0.0f);
  for (int64_t t = 0; t < T; ++t) {
    const double time = double(t) / fps;
    s.time[size_t(t)] = time;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = (Eigen::AngleAxisd(0.5 * std::sin(0.7 * time + phase), Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(0.3 * std::sin(0.5 * time), Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    X.translation() = Eigen::Vector3d(0.2 * std::sin(0.3 * time), 0.05 * time, 1.0);
    const std::vector<double> a = angles_at(model, time, phase);
    model.forward_kinematics(X, a.data(), &data);
    for (int m = 0; m < M; ++m) {
      const size_t i = size_t(t) * M + m;
      const bool hidden = hide(t, m);
      s.markers_visible[i] = hidden ? 0 : 1;
      for (int k = 0; k < 3; ++k)
        s.markers_p_W[3 * i + k] = hidden ? std::nanf("") : float(data.p_WM(k, m));
    }
    for (int j = 0; j < J; ++j) s.truth_angles[size_t(t) * J + j] = float(a[size_t(j)]);
    pose_to_array7(X, &s.truth_X_WH[size_t(t) * 7]);
  }
  return s;
}

inline Session make_session(const std::string& name, const std::string& subject, int64_t T,
                            double fps = 60.0, double phase = 0.0) {
  return make_session(name, subject, T, fps, [](int64_t, int) { return false; }, phase);
}

// Writes sessions + manifest.toml into dir; `splits` names each session's split.
inline std::string write_dataset(const std::string& dir, const std::vector<Session>& sessions,
                                 const std::vector<std::string>& splits) {
  Manifest m;
  m.name = "evaltest";
  m.path = dir + "/manifest.toml";
  for (size_t i = 0; i < sessions.size(); ++i) {
    const std::string file = sessions[i].session + ".h5";
    write_session(dir + "/" + file, sessions[i]);
    ManifestEntry e;
    e.file = file;
    e.path = dir + "/" + file;
    e.subject = sessions[i].subject;
    e.split = splits[i];
    m.sessions.push_back(e);
  }
  write_manifest(m.path, m);
  return m.path;
}

}  // namespace fingertrack::eval::testdata
