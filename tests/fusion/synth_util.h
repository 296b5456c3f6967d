#pragma once
// A small exact synthetic capture made with the fusion's own kinematics: smooth angles
// inside the limits, a moving wrist, markers and glove orientations (optionally with a
// heading about world z per sensor) and no noise unless asked.
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <vector>

#include "fingertrack/core/rotation.h"
#include "fingertrack/fusion/geometry.h"
#include "fingertrack/fusion/input.h"

namespace fingertrack::fusion::testing_util {

struct Synthetic {
  FusionInput input;
  std::vector<float> truth;  // [T, J]
  std::vector<Eigen::Isometry3d> X_WH;
};

inline Synthetic make_synthetic(const hand::HandModel& model, const HandGeometry& g, int frames, double fps,
                                double heading_rad = 0.0, double marker_noise_m = 0.0, uint32_t seed = 1,
                                double motion_t0 = 0.0) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  Synthetic s;
  FusionInput& in = s.input;
  const int J = model.num_dofs(), M = model.num_markers(), S = model.num_sensors();
  in.num_frames = frames;
  in.num_markers = M;
  in.num_sensors = S;
  in.fps = fps;
  std::vector<double> q(static_cast<size_t>(J));
  Eigen::Matrix3Xd p;
  std::vector<Eigen::Quaterniond> R_WS;
  for (int t = 0; t < frames; ++t) {
    // The stream's clock starts at 0; its motion is that of time motion_t0 + t / fps.
    in.time.push_back(t / fps);
    const double time = motion_t0 + t / fps;
    for (int k = 0; k < J; ++k) {
      const hand::DofSpec& d = model.dofs()[size_t(k)];
      const double mid = 0.5 * (d.lower + d.upper), amp = 0.35 * (d.upper - d.lower);
      q[size_t(k)] = mid + amp * std::sin(1.3 * time + 0.7 * k) * std::cos(0.4 * time + 0.3 * k);
      s.truth.push_back(float(q[size_t(k)]));
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = core::exp_so3(Eigen::Vector3d(0.6 * std::sin(0.5 * time), 0.4 * std::cos(0.7 * time), 1.0 + 0.5 * std::sin(0.3 * time)));
    X.translation() = Eigen::Vector3d(0.1 * std::sin(0.6 * time), 0.05 * std::cos(0.9 * time), 1.1);
    s.X_WH.push_back(X);
    geometry_fk(model, g, X, q.data(), nullptr, &p, &R_WS);
    for (int m = 0; m < M; ++m) {
      for (int c = 0; c < 3; ++c) in.p_W.push_back(p(c, m) + marker_noise_m * noise(rng));
      in.visible.push_back(1);
    }
    for (int k = 0; k < S; ++k) {
      const Eigen::Quaterniond h(Eigen::AngleAxisd(heading_rad * (1.0 + 0.1 * k), Eigen::Vector3d::UnitZ()));
      const Eigen::Quaterniond o = h * R_WS[size_t(k)];
      in.q_WS.insert(in.q_WS.end(), {o.w(), o.x(), o.y(), o.z()});
    }
  }
  return s;
}

}  // namespace fingertrack::fusion::testing_util
