#pragma once
// A small synthetic Session with every group filled, for the io and cli tests: 3 markers,
// 2 glove sensors, 4 joint angles, occlusions at known frames, NaN where the schema allows.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "fingertrack/io/session.h"

namespace fingertrack::testing {

struct FixtureOptions {
  int64_t frames = 2500;  // more than one 1024-frame chunk, not a multiple of it
  bool sensors = true;
  bool truth = true;
  bool fused = true;
  bool pred = true;
};

inline void set_unit_quat(std::mt19937& rng, float* q) {
  std::normal_distribution<float> n(0.f, 1.f);
  double norm = 0;
  for (int k = 0; k < 4; ++k) {
    q[k] = n(rng);
    norm += double(q[k]) * q[k];
  }
  for (int k = 0; k < 4; ++k) q[k] = float(q[k] / std::sqrt(norm));
}

// Marker m is hidden in frames where (t / (7 + 5 m)) % 4 == 3: regular runs of 7 + 5 m
// frames; marker 0 is also hidden in the first 3 frames.
inline bool fixture_hidden(int64_t t, int m) { return (t / (7 + 5 * m)) % 4 == 3 || (m == 0 && t < 3); }

inline io::Session make_fixture_session(const FixtureOptions& o = {}) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> u(-0.5f, 0.5f);
  io::Session s;
  s.subject = "S1";
  s.session = "S1_01";
  s.hand = "left";
  s.fps = 60.0;
  s.source = io::SessionSource::kSimulated;
  s.marker_names = {"LEHAR", "LMIF", "LTHF"};
  if (o.sensors) s.sensor_names = {"LeftHand", "LeftHandIndex1"};
  s.joint_names = {"index1.x", "index1.y", "index1.z", "index2.y"};
  s.hand_model = "name = \"fixture\"\n# a hand model text with \"quotes\" and unicode: \xc2\xb0\n";
  s.created_by = "fingertrack test";
  s.resize(o.frames);
  const int64_t T = o.frames, M = 3, S = s.num_sensors(), J = 4;
  for (int64_t t = 0; t < T; ++t) {
    s.time[t] = double(t) / s.fps + (t % 3 == 0 ? 1e-9 : 0.0);
    for (int m = 0; m < M; ++m) {
      if (fixture_hidden(t, m)) continue;
      s.markers_visible[t * M + m] = 1;
      for (int k = 0; k < 3; ++k) s.markers_p_W[(t * M + m) * 3 + k] = u(rng);
    }
    for (int64_t k = 0; k < S; ++k) set_unit_quat(rng, &s.imu_q_WS[(t * S + k) * 4]);
  }
  auto fill_pose = [&](std::vector<float>& angles, std::vector<float>& X) {
    angles.resize(size_t(T * J));
    X.resize(size_t(T * 7));
    for (auto& a : angles) a = u(rng);
    for (int64_t t = 0; t < T; ++t) {
      for (int k = 0; k < 3; ++k) X[t * 7 + k] = u(rng);
      set_unit_quat(rng, &X[t * 7 + 3]);
    }
  };
  if (o.truth) fill_pose(s.truth_angles, s.truth_X_WH);
  if (o.fused) {
    fill_pose(s.fused_angles, s.fused_X_WH);
    s.fused_valid.assign(size_t(T), 1);
    s.fused_residual.resize(size_t(T * 2));
    for (auto& r : s.fused_residual) r = std::abs(u(rng)) * 0.01f;
    for (int64_t t = 100; t < std::min<int64_t>(110, T); ++t) {  // unusable: NaN allowed
      s.fused_valid[t] = 0;
      for (int64_t j = 0; j < J; ++j) s.fused_angles[t * J + j] = nan;
      s.fused_residual[t * 2] = nan;
    }
  }
  if (o.pred) {
    fill_pose(s.pred_angles, s.pred_X_WH);
    s.pred_filled.assign(size_t(T * M), 0);
    for (int64_t i = 0; i < T * M; ++i) s.pred_filled[i] = s.markers_visible[i] ? 0 : 1;
    if (T > 5) s.pred_angles[5 * J + 1] = nan;  // a frame the runtime could not solve
  }
  return s;
}

}  // namespace fingertrack::testing
