#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/sim/replay.h"
#include "fingertrack/sim/simulator.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

// Two joints; the finger's channels in Axis Neuron order (Y X Z), degrees per frame.
std::string bvh_text() {
  return R"(HIERARCHY
ROOT LeftHand
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Yrotation Xrotation Zrotation
  JOINT LeftHandIndex1
  {
    OFFSET 10 0 0
    CHANNELS 3 Yrotation Xrotation Zrotation
    End Site
    {
      OFFSET 3 0 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.1
0 0 0 0 0 0 5 0 -20
0 0 0 0 0 0 -4 3 -40
0 0 0 0 0 0 0 0 -60
)";
}

const char* kMapping = R"(
[[channel]]
joint = "LeftHandIndex1"
channel = "Zrotation"
dof = "index1.y"
sign = -1.0
[[channel]]
joint = "LeftHandIndex1"
channel = "Yrotation"
dof = "index1.x"
offset_deg = 2.0
)";

hand::HandModel reference_model() {
  return hand::HandModel::load(fingertrack::testing::config_path("hand/pavllo2018.toml"));
}

TEST(Replay, ChannelsDecomposeAndMapWithSignAndOffset) {
  const io::GloveRecording g = io::bvh_from_string(bvh_text(), "test.bvh");
  const AngleTable t = angle_table_from_glove(g);
  EXPECT_NEAR(t.fps, 10.0, 1e-9);
  ASSERT_EQ(t.num_frames, 3);
  const auto col = [&](const std::string& n) {
    return int(std::find(t.columns.begin(), t.columns.end(), n) - t.columns.begin());
  };
  const int z = col("LeftHandIndex1.Zrotation"), y = col("LeftHandIndex1.Yrotation");
  ASSERT_LT(z, int(t.columns.size()));
  const size_t C = t.columns.size();
  EXPECT_NEAR(t.values_deg[1 * C + size_t(z)], -40.0, 1e-6);
  EXPECT_NEAR(t.values_deg[1 * C + size_t(y)], -4.0, 1e-6);
  EXPECT_NEAR(t.values_deg[1 * C + size_t(col("LeftHandIndex1.Xrotation"))], 3.0, 1e-6);

  const hand::HandModel m = reference_model();
  const MappedAngles a = map_angles(t, parse_replay_mapping(kMapping, "map.toml"), m);
  const int J = m.num_dofs();
  const int flex = m.dof_index("index1.y"), abd = m.dof_index("index1.x");
  EXPECT_NEAR(a.angles[size_t(0 * J + flex)], 20.0 * core::kRadPerDeg, 1e-9);
  EXPECT_NEAR(a.angles[size_t(1 * J + flex)], 40.0 * core::kRadPerDeg, 1e-9);
  EXPECT_NEAR(a.angles[size_t(0 * J + abd)], 7.0 * core::kRadPerDeg, 1e-9);   // 5 + 2
  EXPECT_NEAR(a.angles[size_t(1 * J + abd)], -2.0 * core::kRadPerDeg, 1e-9);  // -4 + 2
  EXPECT_EQ(a.angles[size_t(0 * J + m.dof_index("middle2.y"))], 0.0);   // unmapped: rest
  EXPECT_EQ(a.clamped_values, 0);
}

TEST(Replay, ValuesOutsideTheLimitsAreClampedAndCounted) {
  AngleTable t;
  t.fps = 30;
  t.columns = {"J.Zrotation"};
  t.num_frames = 2;
  t.values_deg = {-130.0, 10.0};
  const hand::HandModel m = reference_model();
  const MappedAngles a = map_angles(
      t, parse_replay_mapping("[[channel]]\njoint = \"J\"\nchannel = \"Zrotation\"\ndof = \"index2.y\"\nsign = -1\n", "m"), m);
  EXPECT_EQ(a.clamped_values, 2);
  EXPECT_NEAR(a.angles[size_t(m.dof_index("index2.y"))], m.upper_limits()[m.dof_index("index2.y")], 1e-12);
  EXPECT_NEAR(a.angles[size_t(m.num_dofs() + m.dof_index("index2.y"))], 0.0, 1e-12);  // -10 -> lower 0
}

TEST(Replay, MappingErrorsNameTheEntry) {
  const hand::HandModel m = reference_model();
  const AngleTable t = angle_table_from_glove(io::bvh_from_string(bvh_text(), "test.bvh"));
  auto msg = [&](const std::string& text) {
    try {
      map_angles(t, parse_replay_mapping(text, "map.toml"), m);
    } catch (const core::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  std::string e = msg("[[channel]]\njoint = \"LeftHandIndex1\"\nchannel = \"Zrotation\"\ndof = \"index9.y\"\n");
  EXPECT_NE(e.find("map.toml"), std::string::npos) << e;
  EXPECT_NE(e.find("index9.y"), std::string::npos) << e;
  e = msg("[[channel]]\njoint = \"LeftHandRing1\"\nchannel = \"Zrotation\"\ndof = \"ring1.y\"\n");
  EXPECT_NE(e.find("LeftHandRing1.Zrotation"), std::string::npos) << e;
  e = msg("[[channel]]\njoint = \"LeftHandIndex1\"\nchannel = \"Zrotation\"\ndof = \"index1.y\"\n"
          "[[channel]]\njoint = \"LeftHandIndex1\"\nchannel = \"Xrotation\"\ndof = \"index1.y\"\n");
  EXPECT_NE(e.find("already fed"), std::string::npos) << e;
  e = msg("[[channel]]\njoint = \"A\"\nchannel = \"Xposition\"\ndof = \"index1.y\"\n");
  EXPECT_NE(e.find("Xposition"), std::string::npos) << e;
  e = msg("[[channel]]\njoint = \"A\"\nchannel = \"Xrotation\"\ndof = \"index1.y\"\nsine = 1\n");
  EXPECT_NE(e.find("unknown key 'channel[0].sine'"), std::string::npos) << e;
}

TEST(Replay, AxisNeuronMappingFeedsEveryDofOfTheReferenceModel) {
  const hand::HandModel m = reference_model();
  const ReplayMapping map = load_replay_mapping(fingertrack::testing::config_path("sim/replay_axis_neuron.toml"));
  AngleTable t;
  t.fps = 60;
  t.num_frames = 1;
  for (const ChannelMap& c : map.channels) {
    const std::string col = c.joint + "." + c.channel;
    if (std::find(t.columns.begin(), t.columns.end(), col) == t.columns.end()) t.columns.push_back(col);
  }
  t.values_deg.assign(t.columns.size(), -10.0);
  const MappedAngles a = map_angles(t, map, m);
  EXPECT_EQ(int(map.channels.size()), m.num_dofs());  // one channel per DoF, none twice
  // Flexion channels of -10 deg flex the fingers by +10 deg.
  EXPECT_NEAR(a.angles[size_t(m.dof_index("middle2.y"))], 10.0 * core::kRadPerDeg, 1e-9);
}

TEST(Replay, SourcePlaysForwardThenBackwardWithInterpolation) {
  MappedAngles a;
  a.fps = 10.0;
  a.num_frames = 3;
  a.angles = {0.0, 1.0, 2.0};  // one DoF
  ReplaySource src(a, 1, 20.0, 0.0);
  double q;
  std::vector<double> seen;
  for (int i = 0; i < 9; ++i) {
    src.next(&q);
    seen.push_back(q);
  }
  const std::vector<double> expect{0.0, 0.5, 1.0, 1.5, 2.0, 1.5, 1.0, 0.5, 0.0};
  for (size_t i = 0; i < expect.size(); ++i) EXPECT_NEAR(seen[i], expect[i], 1e-9) << i;
}

TEST(Replay, ABvhFileDrivesTheSimulator) {
  fingertrack::testing::TempDir dir;
  core::write_text_file_atomic(dir.file("take.bvh"), bvh_text());
  core::write_text_file_atomic(dir.file("map.toml"), kMapping);
  SimOptions o = testing::default_options();
  o.motion.replay_bvh = {dir.file("take.bvh")};
  o.motion.replay_mapping = dir.file("map.toml");
  const Simulator sim(o);
  const SimulatedSession out = simulate_session(sim, SessionPlan{"S1", "S1_01", "train", 0, 120}, "t");
  const int J = out.session.num_joints();
  const int flex = sim.base_model().dof_index("index1.y");
  double lo = 1e9, hi = -1e9;
  for (int64_t t = 0; t < out.session.num_frames; ++t) {
    const double v = out.session.truth_angles[size_t(t * J + flex)];
    lo = std::min(lo, v);
    hi = std::max(hi, v);
    EXPECT_EQ(out.session.truth_angles[size_t(t * J + sim.base_model().dof_index("ring2.y"))], 0.0f);
  }
  // Sampled at 60 Hz from a random start: within one sample of the extremes (20 deg/0.1 s).
  EXPECT_NEAR(lo, 20.0 * core::kRadPerDeg, 3.5 * core::kRadPerDeg);
  EXPECT_NEAR(hi, 60.0 * core::kRadPerDeg, 3.5 * core::kRadPerDeg);
}

}  // namespace
}  // namespace fingertrack::sim
