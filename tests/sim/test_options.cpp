#include <gtest/gtest.h>

#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/sim/options.h"
#include "sim_test_util.h"
#include "test_support.h"

namespace fingertrack::sim {
namespace {

std::string base_text() {
  return R"(
seed = 3
hand_model = "hand.toml"
[[subjects]]
name = "S1"
[[subjects]]
name = "S2"
[[subjects]]
name = "S3"
[[subjects]]
name = "S4"
)";
}

std::string error_of(const std::string& text) {
  return fingertrack::testing::error_of([&] { parse_sim_options(text, "scenario.toml", "/cfg"); });
}

TEST(SimOptions, DefaultConfigLoadsAndValidates) {
  const SimOptions o = testing::default_options();
  EXPECT_EQ(o.fps, 60.0);
  EXPECT_EQ(o.dataset.train_minutes, 30.0);
  EXPECT_EQ(o.subjects.size(), 4u);
  EXPECT_NE(o.hand_model_path.find("hand/pavllo2018.toml"), std::string::npos);
  EXPECT_NE(o.motion.gestures_path.find("gestures.toml"), std::string::npos);
  int cams = 0;
  for (const CameraRing& r : o.cameras.rings) cams += r.count;
  EXPECT_GE(cams, 8);
  EXPECT_LE(cams, 12);
  EXPECT_NO_THROW(o.validate());
}

TEST(SimOptions, RelativePathsResolveAgainstTheConfigFolder) {
  const SimOptions o = parse_sim_options(base_text(), "scenario.toml", "/cfg");
  EXPECT_EQ(o.hand_model_path, "/cfg/hand.toml");
  EXPECT_EQ(o.seed, 3u);
}

TEST(SimOptions, UnknownKeysAreRejectedNamingKeyAndFile) {
  std::string msg = error_of("colour = 3\n" + base_text());
  EXPECT_NE(msg.find("scenario.toml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("unknown key 'colour'"), std::string::npos) << msg;
  msg = error_of(base_text() + "[optics]\nnoise_m = 0.5\n");
  EXPECT_NE(msg.find("'optics.noise_m'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("scenario.toml:"), std::string::npos) << msg;  // with a line number
  msg = error_of(base_text() + "[[cameras.ring]]\ncount = 4\nradiuss = 2\n");
  EXPECT_NE(msg.find("cameras.ring[0].radiuss"), std::string::npos) << msg;
}

TEST(SimOptions, BadValuesNameTheFieldAndRule) {
  std::string msg = error_of("fps = 5\n" + base_text());
  EXPECT_NE(msg.find("fps = 5"), std::string::npos) << msg;
  msg = error_of(base_text() + "[optics]\nnoise_mm = -1\n");
  EXPECT_NE(msg.find("optics.noise_mm = -1"), std::string::npos) << msg;
  msg = error_of(base_text() + "[motion]\ntransition_s = [0.8, 0.3]\n");
  EXPECT_NE(msg.find("motion.transition_s"), std::string::npos) << msg;
  msg = error_of(base_text() + "[optics]\nnoise_mm = \"half\"\n");
  EXPECT_NE(msg.find("must be a number"), std::string::npos) << msg;
  msg = error_of(base_text() + "[dataset]\ntest_subjects = [\"S9\"]\n");
  EXPECT_NE(msg.find("S9"), std::string::npos) << msg;
  msg = error_of(base_text() + "[dataset]\nval_subjects = [\"S1\"]\n");
  EXPECT_NE(msg.find("more than one split"), std::string::npos) << msg;
  msg = error_of(base_text() + "[motion]\nflexion_axis = \"w\"\n");
  EXPECT_NE(msg.find("motion.flexion_axis"), std::string::npos) << msg;
  msg = error_of(base_text() + "length_scale = 3.0\n");  // on the last subject, S4
  EXPECT_NE(msg.find("subjects[3].length_scale = 3: must be in (0.5, 2)"), std::string::npos)
      << msg;
  msg = error_of("seed = \n" + base_text());
  EXPECT_NE(msg.find("TOML syntax error"), std::string::npos) << msg;
}

// validate() checks section by section: a rule of each still fires, naming field and rule.
TEST(SimOptions, EverySectionIsValidated) {
  const std::pair<const char*, const char*> cases[] = {
      {"[[motion.sources]]\nkind = \"generator\"\nweight = 0\n", "motion.sources[0].weight = 0: must be > 0"},
      {"[motion]\ngesture_jitter_deg = 40\n", "motion.gesture_jitter_deg = 40: must be in [0, 30]"},
      {"[wrist]\nwobble_mm = 500\n", "wrist.wobble_mm = 500: must be in [0, 200]"},
      {"[cameras]\nfov_deg = 200\n", "cameras.fov_deg = 200: must be in (1, 179)"},
      {"[optics]\ndropout_rate_hz = 5000\n", "optics.dropout_rate_hz = 5000: must be in [0, fps)"},
      {"[imu]\nnoise_deg = 100\n", "imu.noise_deg = 100: must be in [0, 90]"},
  };
  for (const auto& [extra, expected] : cases) {
    const std::string msg = error_of(base_text() + extra);
    EXPECT_NE(msg.find(expected), std::string::npos) << extra << " -> " << msg;
  }
}

TEST(SimOptions, CouplingIsANumberOrARange) {
  SimOptions o = parse_sim_options(
      base_text() + "[motion]\ndip_pip_ratio = [0.5, 0.8]\nenslaving = 0.2\n", "scenario.toml", "/cfg");
  EXPECT_EQ(o.motion.dip_pip_ratio.lo, 0.5);
  EXPECT_EQ(o.motion.dip_pip_ratio.hi, 0.8);
  EXPECT_EQ(o.motion.enslaving.lo, 0.2);
  EXPECT_EQ(o.motion.enslaving.hi, 0.2);
  EXPECT_EQ(o.motion.neighbour_coupling.lo, 0.6);  // absent: the fixed default
  std::string msg = error_of(base_text() + "[motion]\nindependent_finger = [0.5, 1.5]\n");
  EXPECT_NE(msg.find("motion.independent_finger = [0.5, 1.5]"), std::string::npos) << msg;
  msg = error_of(base_text() + "[motion]\ndip_pip_ratio = [0.8, 0.5]\n");
  EXPECT_NE(msg.find("motion.dip_pip_ratio"), std::string::npos) << msg;
  msg = error_of(base_text() + "[motion]\nhyperextension = \"a lot\"\n");
  EXPECT_NE(msg.find("must be a number"), std::string::npos) << msg;
}

TEST(SimOptions, CountsAndDatasetSizesStayInRange) {
  // 2^32 + 1 once wrapped to 1 through an int cast and passed validation.
  std::string msg = error_of(base_text() + "[optics]\nmin_cameras = 4294967297\n");
  EXPECT_NE(msg.find("'optics.min_cameras' = 4294967297 is out of range"), std::string::npos)
      << msg;
  EXPECT_NE(msg.find("scenario.toml:"), std::string::npos) << msg;
  msg = error_of(base_text() + "[[cameras.ring]]\ncount = -4294967294\nradius = 2\n");
  EXPECT_NE(msg.find("cameras.ring[0].count"), std::string::npos) << msg;
  msg = error_of(base_text() + "[dataset]\nmin_sessions_per_subject = 4294967298\n");
  EXPECT_NE(msg.find("dataset.min_sessions_per_subject"), std::string::npos) << msg;
  // Session counts that would overflow an int (minutes / session_minutes).
  msg = error_of(base_text() + "[dataset]\nsession_minutes = 1e-12\n");
  EXPECT_NE(msg.find("dataset.session_minutes = 1e-12: must be in [0.01, 600]"),
            std::string::npos)
      << msg;
  msg = error_of(base_text() + "[dataset]\ntrain_minutes = 1e300\n");
  EXPECT_NE(msg.find("dataset.train_minutes"), std::string::npos) << msg;
}

TEST(SimOptions, MissingFileIsAnInputError) {
  EXPECT_THROW(load_sim_options("/nonexistent/scenario.toml"), core::InputError);
}


TEST(SimOptions, ABaseScenarioIsInheritedKeyByKey) {
  fingertrack::testing::TempDir dir;
  std::filesystem::create_directories(dir.file("base"));
  std::filesystem::create_directories(dir.file("child"));
  core::write_text_file_atomic(dir.file("base/base.toml"), base_text() + R"(
[motion]
gestures = "lib.toml"
tremor_deg = 0.5
transition_s = [0.3, 0.8]
[dataset]
train_minutes = 4.0
test_minutes = 2.0
)");
  core::write_text_file_atomic(dir.file("child/child.toml"), R"(
base = "../base/base.toml"
seed = 7
[motion]
tremor_deg = 0.25
[dataset]
test_subjects = ["S5"]
[[subjects]]
name = "S5"
length_scale = 0.84
)");
  // The child's [[subjects]] replace the base's, so its splits must name its own subjects.
  std::string msg = fingertrack::testing::error_of([&] { load_sim_options(dir.file("child/child.toml")); });
  EXPECT_NE(msg.find("dataset subject = S1: is not defined"), std::string::npos) << msg;
  core::write_text_file_atomic(dir.file("child/child.toml"), R"(
base = "../base/base.toml"
seed = 7
[motion]
tremor_deg = 0.25
[dataset]
train_minutes = 0.0
val_minutes = 0.0
train_subjects = []
val_subjects = []
test_subjects = ["S5"]
[[subjects]]
name = "S5"
length_scale = 0.84
)");
  const SimOptions o = load_sim_options(dir.file("child/child.toml"));
  EXPECT_EQ(o.seed, 7u);
  EXPECT_EQ(o.motion.tremor_deg, 0.25);       // set here
  EXPECT_EQ(o.motion.transition_s.lo, 0.3);   // inherited, from the same table
  EXPECT_EQ(o.dataset.test_minutes, 2.0);
  ASSERT_EQ(o.subjects.size(), 1u);
  EXPECT_EQ(o.subjects[0].length_scale, 0.84);
  // Each file's paths resolve against its own folder.
  EXPECT_EQ(o.hand_model_path, dir.file("base/hand.toml"));
  EXPECT_EQ(o.motion.gestures_path, dir.file("base/lib.toml"));
  ASSERT_EQ(o.bases.size(), 1u);
  EXPECT_EQ(o.bases[0], dir.file("base/base.toml"));
}

TEST(SimOptions, BadBasesAreInputErrors) {
  fingertrack::testing::TempDir dir;
  core::write_text_file_atomic(dir.file("a.toml"), "base = \"b.toml\"\n" + base_text());
  core::write_text_file_atomic(dir.file("b.toml"), "base = \"a.toml\"\n");
  std::string msg = fingertrack::testing::error_of([&] { load_sim_options(dir.file("a.toml")); });
  EXPECT_NE(msg.find("more than 8"), std::string::npos) << msg;
  core::write_text_file_atomic(dir.file("c.toml"), "base = \"missing.toml\"\n" + base_text());
  msg = fingertrack::testing::error_of([&] { load_sim_options(dir.file("c.toml")); });
  EXPECT_NE(msg.find("c.toml:1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("no such file"), std::string::npos) << msg;
  msg = error_of("base = 3\n" + base_text());
  EXPECT_NE(msg.find("'base' must be a string"), std::string::npos) << msg;
}

TEST(SimOptions, AScenarioMayHaveNoTrainSplit) {
  const std::string test_only = base_text() +
      "[dataset]\ntrain_minutes = 0\nval_minutes = 0\ntest_minutes = 2.5\ntrain_subjects = []\nval_subjects = []\n";
  const SimOptions o = parse_sim_options(test_only, "scenario.toml", "/cfg");
  EXPECT_EQ(o.dataset.train_minutes, 0.0);
  std::string msg = error_of(base_text() + "[dataset]\ntrain_minutes = 0\nval_minutes = 0\ntest_minutes = 0\n");
  EXPECT_NE(msg.find("at least one split"), std::string::npos) << msg;
  msg = error_of(base_text() + "[dataset]\ntrain_subjects = []\n");
  EXPECT_NE(msg.find("dataset.train_subjects = []: must name a subject when train_minutes > 0"), std::string::npos)
      << msg;
}

TEST(SimOptions, MotionLimitsAndJointLagAreRead) {
  const SimOptions o = parse_sim_options(
      base_text() + "[motion]\nlimits_deg = [[\"*3.y\", -30, 80.5]]\njoint_lag_s = [0.0, 0.15]\n", "scenario.toml",
      "/cfg");
  ASSERT_EQ(o.motion.limits_deg.size(), 1u);
  EXPECT_EQ(o.motion.limits_deg[0].pattern, "*3.y");
  EXPECT_EQ(o.motion.limits_deg[0].lo_deg, -30.0);
  EXPECT_EQ(o.motion.limits_deg[0].hi_deg, 80.5);
  EXPECT_EQ(o.motion.joint_lag_s.hi, 0.15);
  std::string msg = error_of(base_text() + "[motion]\nlimits_deg = [[\"*3.y\", -30]]\n");
  EXPECT_NE(msg.find("'motion.limits_deg' must be a list of"), std::string::npos) << msg;
  EXPECT_NE(msg.find("scenario.toml:"), std::string::npos) << msg;
  msg = error_of(base_text() + "[motion]\nlimits_deg = [[\"*3.y\", 10, -30]]\n");
  EXPECT_NE(msg.find("motion.limits_deg[0] ('*3.y') = [10, -30]"), std::string::npos) << msg;
  msg = error_of(base_text() + "[motion]\njoint_lag_s = 2.0\n");
  EXPECT_NE(msg.find("motion.joint_lag_s = [2, 2]"), std::string::npos) << msg;
}

}  // namespace
}  // namespace fingertrack::sim
