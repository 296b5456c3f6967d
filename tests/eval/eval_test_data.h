#pragma once
// Small synthetic sessions and datasets for the evaluation tests: the shared kinematic
// generator (tests/support/kinematic_session.h) on the reference glove's hand model, angles
// oscillating inside their limits.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "kinematic_session.h"
#include "test_support.h"

namespace fingertrack::eval::testdata {

using fingertrack::testing::reference_hand;

// Angles of frame `time` (seconds): each angle oscillates around the middle of its limits.
inline std::vector<double> angles_at(const hand::HandModel& model, double time, double phase) {
  std::vector<double> a(size_t(model.num_dofs()));
  for (int j = 0; j < model.num_dofs(); ++j) {
    const hand::DofSpec& d = model.dofs()[size_t(j)];
    const double mid = 0.5 * (d.lower + d.upper), half = 0.5 * (d.upper - d.lower);
    a[size_t(j)] = mid + 0.5 * half * std::sin(1.3 * time + 0.7 * j + phase);
  }
  return a;
}

// T frames at fps; markers hidden where hide(t, m) is true.
template <typename Hide>
io::Session make_session(const std::string& name, const std::string& subject, int64_t T, double fps,
                     Hide hide, double phase = 0.0) {
  const hand::HandModel& model = reference_hand();
  fingertrack::testing::KinematicSessionOptions o;
  o.subject = subject;
  o.name = name;
  o.frames = T;
  o.fps = fps;
  o.created_by = "test";
  return fingertrack::testing::make_kinematic_session(
      model, o,
      [&](double time, double* q) {
        const std::vector<double> a = angles_at(model, time, phase);
        std::copy(a.begin(), a.end(), q);
      },
      [&](double time) {
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        X.linear() = (Eigen::AngleAxisd(0.5 * std::sin(0.7 * time + phase), Eigen::Vector3d::UnitZ()) *
                      Eigen::AngleAxisd(0.3 * std::sin(0.5 * time), Eigen::Vector3d::UnitX()))
                         .toRotationMatrix();
        X.translation() = Eigen::Vector3d(0.2 * std::sin(0.3 * time), 0.05 * time, 1.0);
        return X;
      },
      hide);
}

inline io::Session make_session(const std::string& name, const std::string& subject, int64_t T,
                            double fps = 60.0, double phase = 0.0) {
  return make_session(name, subject, T, fps, [](int64_t, int) { return false; }, phase);
}

// Writes sessions + manifest.toml into dir; `splits` names each session's split.
inline std::string write_dataset(const std::string& dir, const std::vector<io::Session>& sessions,
                                 const std::vector<std::string>& splits) {
  io::Manifest m;
  m.name = "evaltest";
  m.path = dir + "/manifest.toml";
  for (size_t i = 0; i < sessions.size(); ++i) {
    const std::string file = sessions[i].session + ".h5";
    io::write_session(dir + "/" + file, sessions[i]);
    io::ManifestEntry e;
    e.file = file;
    e.path = dir + "/" + file;
    e.subject = sessions[i].subject;
    e.split = splits[i];
    m.sessions.push_back(e);
  }
  io::write_manifest(m.path, m);
  return m.path;
}

}  // namespace fingertrack::eval::testdata
