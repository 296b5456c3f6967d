#include "fingertrack/fusion/fuse.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"
#include "fingertrack/fusion/input.h"
#include <cmath>
#include "fingertrack/sim/simulator.h"
#include "test_support.h"

namespace fingertrack::fusion {
namespace {

using fingertrack::testing::config_path;

sim::SimulatedSession simulate(double seconds, const std::string& subject, int index) {
  sim::SimOptions o = sim::load_sim_options(config_path("sim/default.toml"));
  sim::Simulator simulator(o);
  sim::SessionPlan plan;
  plan.subject = subject;
  plan.session = subject + "_t" + std::to_string(index);
  plan.split = "test";
  plan.index = index;
  plan.num_frames = int64_t(seconds * o.fps);
  return sim::simulate_session(simulator, plan, "test");
}

TEST(Fuse, FusedBeatsGloveOnlyAndIkOnASimulatedSession) {
  sim::SimulatedSession ss = simulate(std::getenv("FT_SECONDS") ? std::atof(std::getenv("FT_SECONDS")) : 60.0, std::getenv("FT_SUBJECT") ? std::getenv("FT_SUBJECT") : "S4", 3);
  const HandModel model = HandModel::load(config_path("hand/pavllo2018.toml"));
  FusionOptions o;
  if (const char* e = std::getenv("FT_TUNE")) {
    std::string spec = e;
    size_t pos = 0;
    while (pos < spec.size()) {
      size_t end = spec.find(',', pos);
      if (end == std::string::npos) end = spec.size();
      const std::string kv = spec.substr(pos, end - pos);
      const size_t eq = kv.find('=');
      const std::string k = kv.substr(0, eq);
      const double v = std::atof(kv.substr(eq + 1).c_str());
      if (k == "gs") o.glove_sigma_rad = v;
      else if (k == "ms") o.marker_sigma_m = v;
      else if (k == "hw") o.heading_walk_rad_per_sqrt_s = v;
      else if (k == "sw") o.shared_heading_walk_rad_per_sqrt_s = v;
      else if (k == "aa") o.angle_accel_sigma_rad_s2 = v;
      else if (k == "ra") o.root_accel_sigma_m_s2 = v;
      else if (k == "rr") o.root_rot_accel_sigma_rad_s2 = v;
      else if (k == "ap") o.angle_prior_sigma_rad = v;
      else if (k == "it") o.max_iterations = int(v);
      else if (k == "mode") o.calibration.scale_mode = v == 0 ? ScaleMode::kNone : v == 1 ? ScaleMode::kPerFinger : ScaleMode::kPerSegment;
      else if (k == "mo") o.calibration.marker_offset_sigma_m = v;
      else if (k == "mnt") o.calibration.mounting_sigma_rad = v;
      else if (k == "nf") o.calibration.num_frames = int(v);
      else if (k == "gl") o.glove_loss_scale_rad = v;
      else if (k == "ml") o.marker_loss_scale_m = v;
      else if (k == "cal") o.calibration.enabled = v != 0;
      else ADD_FAILURE() << "unknown tune key " << k;
      pos = end + 1;
    }
  }
  if (std::getenv("FT_ORACLE")) {
    const HandModel subj = model.with_shape(ss.shape);
    CalibrationResult cal;
    cal.geometry = HandGeometry::from_model(subj);
    cal.geometry.p_BM = ss.marker_offsets_B;
    for (size_t s = 0; s < ss.mount_error.size(); ++s)
      cal.geometry.R_BS[s] = cal.geometry.R_BS[s] * ss.mount_error[s];
    CalibrationFrame f;
    f.frame = 0;
    const int S = model.num_sensors();
    f.shared_heading = ss.heading_rad[0];
    for (int k = 0; k < S; ++k) f.headings.push_back(ss.heading_rad[size_t(k)] - f.shared_heading);
    cal.frames.push_back(f);
    const FusionInput in = make_fusion_input(ss.session, model, "sim");
    const TrackResult tr = track_session(in, model, cal, o, true);
    const AngleError e = angle_error(tr.angles, ss.session.truth_angles, model.num_dofs(), &tr.valid);
    std::printf("ORACLE geometry: fused RMSE %.2f MAE %.2f, marker rms %.2f mm glove %.2f deg\n", e.rmse_deg, e.mae_deg,
                tr.marker_rms_m * 1000, tr.glove_rms_rad * kDegPerRad);
    // heading error of the estimate
    double se = 0; int64_t n = 0;
    for (int64_t t = 0; t < in.num_frames; ++t) {
      if (!tr.valid[size_t(t)]) continue;
      for (int k = 0; k < S; ++k) {
        const double est = tr.heading[size_t(t) * size_t(1 + S)] + tr.heading[size_t(t) * size_t(1 + S) + 1 + size_t(k)];
        const double d = std::remainder(est - ss.heading_rad[size_t(t) * size_t(S) + size_t(k)], 2 * kPi);
        se += d * d; ++n;
      }
    }
    std::printf("ORACLE heading RMSE %.2f deg\n", std::sqrt(se / double(n)) * kDegPerRad);
    for (size_t j = 0; j < e.joint_rmse_deg.size(); ++j) std::printf(" %.1f", e.joint_rmse_deg[j]);
    std::printf("\n");
    return;
  }
  const FusionSummary sum = fuse_session(&ss.session, model, o, "sim");
  std::printf("%s", sum.to_text().c_str());
  const auto names = model.joint_names();
  {
    const int J = model.num_dofs();
    std::vector<double> bias(size_t(J), 0.0);
    int64_t n = 0;
    for (int64_t t = 0; t < ss.session.num_frames; ++t) {
      if (!ss.session.fused_valid[size_t(t)]) continue;
      ++n;
      for (int j = 0; j < J; ++j) bias[size_t(j)] += ss.session.fused_angles[size_t(t * J + j)] - ss.session.truth_angles[size_t(t * J + j)];
    }
    std::printf("bias:");
    for (int j = 0; j < J; ++j) std::printf(" %s %.2f", names[size_t(j)].c_str(), bias[size_t(j)] / n * kDegPerRad);
    std::printf("\n");
  }
  for (size_t j = 0; j < names.size(); ++j)
    std::printf("  %-12s fused %6.2f glove %6.2f ik %6.2f\n", names[j].c_str(), sum.fused.joint_rmse_deg[j],
                sum.glove_only.joint_rmse_deg[j], sum.ik.joint_rmse_deg[j]);
  std::printf("mounts (deg):");
  for (size_t s = 0; s < ss.mount_error.size(); ++s) {
    const Eigen::Vector3d e = log_so3(ss.mount_error[s].toRotationMatrix()) * kDegPerRad;
    const Eigen::Vector3d c = sum.calibration.mount_rotvec[s] * kDegPerRad;
    std::printf(" [%.1f %.1f %.1f | %.1f %.1f %.1f]", e.x(), e.y(), e.z(), c.x(), c.y(), c.z());
  }
  std::printf("\nshape: len %.3f wid %.3f", ss.shape.length_scale, ss.shape.width_scale);
  for (auto& [f, v] : ss.shape.finger_scale) std::printf(" %s %.3f", f.c_str(), v);
  std::printf("\ncalib groups:");
  for (int g = 0; g < sum.calibration.layout.num_groups(); ++g)
    std::printf(" %s %.3f", sum.calibration.layout.group_names[size_t(g)].c_str(), sum.calibration.group_scales[size_t(g)]);
  std::printf("\n");
  ASSERT_TRUE(sum.fused.available);
  EXPECT_LT(sum.fused.rmse_deg, sum.glove_only.rmse_deg);
  EXPECT_LT(sum.fused.rmse_deg, sum.ik.rmse_deg);
}

}  // namespace
}  // namespace fingertrack::fusion
