// `fingertrack inspect` on a session, a manifest / dataset folder, and bad input.
#include <gmock/gmock.h>

#include <filesystem>

#include "fingertrack/core/files.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "session_fixture.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::run_cli;
using testing::TempDir;

TEST(Inspect, SessionFile) {
  TempDir dir;
  io::write_session(dir.file("s.h5"), testing::make_fixture_session());
  const auto r = run_cli("inspect " + dir.file("s.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr(dir.file("s.h5")));
  EXPECT_THAT(r.output, HasSubstr("format version   2"));
  EXPECT_THAT(r.output, HasSubstr("subject          S1"));
  EXPECT_THAT(r.output, HasSubstr("frames           2500"));
  EXPECT_THAT(r.output, HasSubstr("at 60 fps"));
  EXPECT_THAT(r.output, HasSubstr("groups           markers imu truth fused pred"));
  EXPECT_THAT(r.output, HasSubstr("LTHF"));
  EXPECT_THAT(r.output, HasSubstr("p50 "));
  EXPECT_THAT(r.output, HasSubstr("p99 "));
  EXPECT_THAT(r.output, HasSubstr("hidden at once   0: "));
  EXPECT_THAT(r.output, HasSubstr("glove sensors    2: LeftHand, LeftHandIndex1"));
  EXPECT_THAT(r.output, HasSubstr("joints           4"));
  EXPECT_THAT(r.output, HasSubstr("valid 99.6 % (2490 / 2500 frames)"));
  EXPECT_THAT(r.output, HasSubstr("calibration pose none declared"));
}

TEST(Inspect, DeclaredCalibrationPoseIsShown) {
  TempDir dir;
  io::Session s = testing::make_fixture_session();
  s.calibration_pose_begin_s = 0.5;
  s.calibration_pose_end_s = 3.0;
  io::write_session(dir.file("s.h5"), s);
  const auto r = run_cli("inspect " + dir.file("s.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("calibration pose 0.500 .. 3.000 s"));
}

TEST(Inspect, HandModelNameComesFromTheModelTable) {
  TempDir dir;
  io::Session s = testing::make_fixture_session();
  // A bone's name earlier in the text is not the model's name.
  s.hand_model = "# names = \"no\"\n[[bone]]\nname = \"wrist\"\n[model]\nnames = 1\nname = \"mine\"\n";
  io::write_session(dir.file("s.h5"), s);
  const auto r = run_cli("inspect " + dir.file("s.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("hand model       mine ("));
}

TEST(Inspect, MarkersOnlySessionListsOnlyItsGroups) {
  TempDir dir;
  testing::FixtureOptions o;
  o.sensors = o.truth = o.fused = o.pred = false;
  o.frames = 50;
  io::write_session(dir.file("s.h5"), testing::make_fixture_session(o));
  const auto r = run_cli("inspect " + dir.file("s.h5") + " --short 0.1");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("groups           markers\n"));
  EXPECT_THAT(r.output, HasSubstr("glove sensors    none"));
  EXPECT_THAT(r.output, HasSubstr("shorter than 0.10 s"));
  EXPECT_THAT(r.output, Not(HasSubstr("fused ")));
}

class InspectDataset : public ::testing::Test {
 protected:
  void SetUp() override {
    testing::FixtureOptions o;
    o.frames = 120;
    io::Manifest m;
    m.name = "tiny";
    const char* splits[] = {"train", "val", "test"};
    for (int i = 0; i < 3; ++i) {
      io::Session s = testing::make_fixture_session(o);
      s.subject = "S" + std::to_string(i + 1);
      s.session = s.subject + "_01";
      io::write_session(dir_.file(s.session + ".h5"), s);
      m.sessions.push_back({s.session + ".h5", "", s.subject, splits[i]});
    }
    io::write_manifest(dir_.path(), m);
  }
  TempDir dir_;
};

TEST_F(InspectDataset, FolderAndManifestFile) {
  for (const std::string& arg : {dir_.path(), dir_.file("manifest.toml")}) {
    const auto r = run_cli("inspect " + arg);
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_THAT(r.output, HasSubstr("name \"tiny\""));
    EXPECT_THAT(r.output, HasSubstr("sessions         3"));
    EXPECT_THAT(r.output, HasSubstr("S2_01.h5"));
    EXPECT_THAT(r.output, HasSubstr("val              1 sessions, 120 frames"));
    EXPECT_THAT(r.output, HasSubstr("all              3 sessions, 360 frames"));
    EXPECT_THAT(r.output, HasSubstr("KiB"));
    EXPECT_THAT(r.output, HasSubstr("layout           all sessions share"));
  }
}

TEST_F(InspectDataset, BrokenSessionIsListedAndFailsTheCommand) {
  core::write_text_file_atomic(dir_.file("S2_01.h5"), "garbage");
  const auto r = run_cli("inspect " + dir_.path());
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr("ERROR " + dir_.file("S2_01.h5") + ": not an HDF5 file"));
  EXPECT_THAT(r.output, HasSubstr("S3_01.h5"));  // the others are still listed
  EXPECT_THAT(r.output, HasSubstr("fingertrack: error: "));
  EXPECT_THAT(r.output, HasSubstr("1 of 3 sessions could not be read"));
}

TEST(Inspect, BadInputIsAOneLineError) {
  TempDir dir;
  auto r = run_cli("inspect " + dir.file("missing.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.output, "fingertrack: error: " + dir.file("missing.h5") + ": file not found\n");
  core::write_text_file_atomic(dir.file("x.h5"), "not hdf5");
  r = run_cli("inspect " + dir.file("x.h5"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("not an HDF5 file"));
  r = run_cli("inspect " + dir.path());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("without a manifest.toml"));
  r = run_cli("inspect " + dir.file("x.h5") + " --short -1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--short is -1"));
  r = run_cli("inspect");
  EXPECT_NE(r.exit_code, 0);
}

}  // namespace
}  // namespace fingertrack
