#include "fingertrack/fusion/fuse.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <tuple>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/units.h"
#include "fingertrack/fusion/fuse_dataset.h"
#include "fingertrack/io/manifest.h"
#include "sim_util.h"

namespace fingertrack::fusion {
namespace {

TEST(Fuse, FusedBeatsGloveOnlyAndIkOnASimulatedSession) {
  sim::SimulatedSession ss = testing_util::simulate(40.0, "S4", 3);
  const hand::HandModel model = testing_util::pavllo_model();
  const FusionSummary sum = fuse_session(&ss.session, model, FusionOptions{}, "sim");
  std::printf("%s", sum.to_text().c_str());
  ASSERT_TRUE(sum.fused.available);
  ASSERT_TRUE(sum.glove_only.available);
  ASSERT_TRUE(sum.ik.available);
  EXPECT_LT(sum.fused.rmse_deg, sum.glove_only.rmse_deg);
  EXPECT_LT(sum.fused.rmse_deg, sum.ik.rmse_deg);
  EXPECT_LT(sum.fused.rmse_deg, 2.5);
  EXPECT_GT(sum.valid_frames, sum.frames * 9 / 10);
  EXPECT_LT(sum.marker_rms_mm, 1.5);
  EXPECT_TRUE(sum.offset_estimated);
  EXPECT_LT(std::abs(sum.offset.offset_s), 0.005);  // the simulator adds no latency
  ASSERT_TRUE(ss.session.has_fused());
  EXPECT_EQ(ss.session.fused_angles.size(), ss.session.truth_angles.size());
  EXPECT_NO_THROW(io::validate_session(ss.session, "fused"));
}

// A layout without glove sensors (configs/sim/qualisys13.toml): simulate, then fuse
// markers only against the truth.
TEST(Fuse, MarkersOnlyLayoutFusesASimulatedSession) {
  const sim::SimOptions o =
      sim::load_sim_options(fingertrack::testing::config_path("sim/qualisys13.toml"));
  const sim::Simulator simulator(o);
  sim::SessionPlan plan{"S4", "S4_q1", "test", 5, int64_t(30.0 * o.fps)};
  sim::SimulatedSession ss = sim::simulate_session(simulator, plan, "test");
  ASSERT_EQ(ss.session.num_sensors(), 0);
  const hand::HandModel model = hand::HandModel::load(fingertrack::testing::config_path("hand/qualisys-glove13.toml"));
  const FusionSummary sum = fuse_session(&ss.session, model, FusionOptions{}, "sim");
  std::printf("%s", sum.to_text().c_str());
  EXPECT_FALSE(sum.glove);
  EXPECT_EQ(sum.sensors, 0);
  ASSERT_TRUE(sum.fused.available);
  EXPECT_GT(sum.valid_frames, sum.frames * 8 / 10);
  EXPECT_LT(sum.marker_rms_mm, 2.0);
  EXPECT_LT(sum.fused.rmse_deg, 12.0);  // two markers per finger: PIP / DIP only through the tip
  EXPECT_NO_THROW(io::validate_session(ss.session, "fused"));
}

TEST(Fuse, AGloveLatencyInsideASessionIsFoundAndRemoved) {
  sim::SimulatedSession ss = testing_util::simulate(30.0, "S2", 4);
  const hand::HandModel model = testing_util::pavllo_model();
  // Delay the glove by 3 frames (50 ms at 60 Hz): frame t holds the glove of frame t - 3.
  io::Session& s = ss.session;
  const size_t S = size_t(s.num_sensors());
  for (int64_t t = s.num_frames - 1; t >= 3; --t)
    for (size_t k = 0; k < S * 4; ++k) s.imu_q_WS[size_t(t) * S * 4 + k] = s.imu_q_WS[size_t(t - 3) * S * 4 + k];
  FusionOptions o;
  o.compare = false;
  o.calibration.num_frames = 24;
  const FusionSummary sum = fuse_session(&s, model, o, "sim");
  ASSERT_TRUE(sum.offset.ok) << sum.offset.message;
  // The glove shows the hand 50 ms late: t_marker = t_glove - 0.05.
  EXPECT_NEAR(sum.offset.offset_s, -0.05, 0.006);
  EXPECT_TRUE(sum.offset_applied);
}

TEST(Fuse, SessionFileGetsFusedGroupAndSummary) {
  testing::TempDir dir;
  sim::SimulatedSession ss = testing_util::simulate(12.0, "S3", 5);
  const std::string path = dir.file("S3_05.h5");
  io::write_session(path, ss.session);
  FusionOptions o;
  o.calibration.num_frames = 20;
  const FusionSummary sum = fuse_session_file(path, o, FuseFileOptions{});
  const io::Session back = io::read_session(path);
  ASSERT_TRUE(back.has_fused());
  EXPECT_EQ(back.fused_valid.size(), size_t(back.num_frames));
  EXPECT_EQ(back.fused_residual.size(), size_t(back.num_frames) * 2);
  EXPECT_TRUE(back.has_truth());
  EXPECT_EQ(summary_path(path), dir.file("S3_05.fusion.json"));
  const nlohmann::json j = nlohmann::json::parse(core::read_text_file(summary_path(path)));
  EXPECT_EQ(j["frames"].get<int64_t>(), back.num_frames);
  EXPECT_NEAR(j["angle_error_vs_truth"]["fused"]["rmse_deg"].get<double>(), sum.fused.rmse_deg, 1e-9);
  EXPECT_TRUE(j["calibration"]["ran"].get<bool>());
  EXPECT_TRUE(j["calibration"]["scales"].contains("index"));
  EXPECT_EQ(j["tracking"]["valid_frames"].get<int64_t>(), sum.valid_frames);
}

// A split by time lists one file several times, with ranges: it is fused once, as a whole.
TEST(Fuse, DatasetFusesAFileListedTwiceOnce) {
  testing::TempDir dir;
  sim::SimulatedSession ss = testing_util::simulate(6.0, "S3", 7);
  io::write_session(dir.file("S3_07.h5"), ss.session);
  io::Manifest m;
  m.name = "ranges";
  m.allow_subject_overlap = true;  // a time split: one subject in train and test
  for (const auto& [split, a, b] : {std::tuple{"train", 0.0, 4.0}, std::tuple{"test", 4.0, 6.5}}) {
    io::ManifestEntry e;
    e.file = "S3_07.h5";
    e.subject = "S3";
    e.split = split;
    e.start_s = a;
    e.end_s = b;
    m.sessions.push_back(e);
  }
  io::write_manifest(dir.file("manifest.toml"), m);
  FusionOptions o;
  o.calibration.num_frames = 20;
  DatasetFuseOptions d;
  d.jobs = 2;  // two jobs on one file would race on its /fused group
  d.progress = false;
  const DatasetFusionSummary sum = fuse_dataset(dir.path(), o, d);
  ASSERT_EQ(sum.sessions.size(), 1u);
  EXPECT_EQ(sum.frames, ss.session.num_frames);
  const io::Session back = io::read_session(dir.file("S3_07.h5"));
  ASSERT_TRUE(back.has_fused());
  EXPECT_EQ(back.fused_valid.size(), size_t(back.num_frames));
}

TEST(Fuse, BadInputLeavesTheFilesAsTheyWere) {
  testing::TempDir dir;
  sim::SimulatedSession ss = testing_util::simulate(3.0, "S3", 6);
  const std::string path = dir.file("S3_06.h5");
  io::write_session(path, ss.session);
  const std::string before = core::read_text_file(path);
  // A hand model whose markers the session does not have: the mapping leaves them unmapped.
  FuseFileOptions fo;
  fo.hand_config = testing::config_path("hand/qualisys-glove13.toml");
  try {
    fuse_session_file(path, FusionOptions{}, fo);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hand_top"), std::string::npos) << e.what();
  }
  EXPECT_EQ(core::read_text_file(path), before);
  EXPECT_FALSE(core::path_exists(summary_path(path)));
  for (const auto& entry : std::filesystem::directory_iterator(dir.path()))
    EXPECT_EQ(entry.path().filename().string(), "S3_06.h5");  // no temporaries left
}

TEST(Fuse, AngleErrorWrapsAndMasks) {
  const std::vector<float> est = {float(core::kPi - 0.01), 0.5f, 0.0f, 0.0f};
  const std::vector<float> truth = {float(-core::kPi + 0.01), 0.5f, 1.0f, 1.0f};
  const std::vector<uint8_t> mask = {1, 0};
  const AngleError e = angle_error(est, truth, 2, &mask);
  EXPECT_TRUE(e.available);
  EXPECT_EQ(e.frames, 1);
  EXPECT_NEAR(e.max_deg, 0.02 * core::kDegPerRad, 1e-3);
  const AngleError all = angle_error(est, truth, 2, nullptr);
  EXPECT_EQ(all.frames, 2);
  const std::vector<uint8_t> nothing = {0, 0};
  EXPECT_FALSE(angle_error(est, truth, 2, &nothing).available);
}

}  // namespace
}  // namespace fingertrack::fusion
