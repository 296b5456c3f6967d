// `fingertrack fuse`: the calibration-pose option of imports, and its misuse as one-line
// errors that leave nothing behind.
#include <gmock/gmock.h>

#include <fstream>
#include <iterator>

#include "fingertrack/core/files.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing::run_cli;
using testing::TempDir;

std::string import_args(const std::string& out) {
  return "-q fuse --markers " + testing::shared_data("qualisys-glove/recording.tsv") + " --hand " +
         testing::config_path("hand/qualisys-glove13.toml") + " --map " +
         testing::config_path("map/qualisys-glove13.toml") + " --out " + out + " --no-compare";
}

TEST(FuseCommand, ImportStoresTheDeclaredCalibrationPose) {
  TempDir dir;
  const std::string out = dir.file("take.h5");
  const testing::CommandResult r = run_cli(import_args(out) + " --calibration-pose 0.5:2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const io::Session s = io::read_session_info(out);
  ASSERT_TRUE(s.has_calibration_pose());
  EXPECT_EQ(s.calibration_pose_begin_s, 0.5);
  EXPECT_EQ(s.calibration_pose_end_s, 2.0);
  // ... and calibration used it (the summary beside the session counts its frames).
  std::ifstream summary(dir.file("take.fusion.json"));
  const std::string json((std::istreambuf_iterator<char>(summary)), std::istreambuf_iterator<char>());
  EXPECT_NE(json.find("\"calibration_pose_frames\": 12"), std::string::npos) << json.substr(0, 400);
}

TEST(FuseCommand, BadCalibrationPoseIsAOneLineErrorAndWritesNothing) {
  TempDir dir;
  const std::string out = dir.file("take.h5");
  // (CLI11 trims spaces, so " 1:2" is 1:2 and fine.)
  for (const std::string bad : {"2:1", "1", "a:2", "1:2x", "0:inf", "1:2:3", "0x1:2"}) {
    const testing::CommandResult r = run_cli(import_args(out) + " --calibration-pose " + bad);
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_THAT(r.output, StartsWith("fingertrack: error: --calibration-pose: expected BEGIN:END"));
    EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
    EXPECT_FALSE(core::path_exists(out)) << bad;
  }
  const testing::CommandResult r = run_cli("-q fuse " + out + " --calibration-pose 0:1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--calibration-pose and the marker file options go with --markers"));
}

TEST(FuseCommand, ImportRefusesExistingSummaryMissingFolderAndUnusableFusion) {
  TempDir dir;
  const std::string out = dir.file("take.h5");
  core::write_text_file_atomic(dir.file("take.fusion.json"), "precious");
  testing::CommandResult r = run_cli(import_args(out));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("take.fusion.json: exists already"));
  EXPECT_EQ(core::read_text_file(dir.file("take.fusion.json")), "precious");
  r = run_cli(import_args(dir.file("nodir/take.h5")));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("does not exist"));
  // The real recording as a CSV in metres, read as mm: a hand 1000x too small, which the
  // calibration can only fit with scales on their bounds: refused, nothing written.
  io::write_marker_csv(dir.file("take.csv"), io::read_qualisys_tsv(testing::shared_data("qualisys-glove/recording.tsv")));
  const std::string csv_args = "-q fuse --markers " + dir.file("take.csv") + " --hand " +
                               testing::config_path("hand/qualisys-glove13.toml") + " --map " +
                               testing::config_path("map/qualisys-glove13.toml") + " --no-compare --out ";
  r = run_cli(csv_args + dir.file("mm.h5") + " --units mm");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("calibration put a bone scale on its bound"));
  EXPECT_FALSE(core::path_exists(dir.file("mm.h5")));
  r = run_cli(import_args(dir.file("tsv.h5")) + " --units mm");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--units applies to CSV tables only"));
}

TEST(FuseCommand, ImportWithoutMapWhenTheNamesMatch) {
  // The recording names its 13 hand markers as the model does; its other markers (arm,
  // back, pillow) are left out without a mapping file.
  TempDir dir;
  const std::string out = dir.file("take.h5");
  const testing::CommandResult r =
      run_cli("fuse --markers " + testing::shared_data("qualisys-glove/recording.tsv") + " --hand " +
              testing::config_path("hand/qualisys-glove13.toml") + " --out " + out + " --no-compare");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // The unfitted template is far from this hand (palm 1.29 x as long): said, with the remedy.
  EXPECT_THAT(r.output, HasSubstr("the hand model 'qualisys-glove13' does not fit this hand: palm length x1."));
  EXPECT_THAT(r.output, HasSubstr("fingertrack model fit"));
  const io::Session s = io::read_session_info(out);
  EXPECT_EQ(s.num_markers(), 13);
  // A model whose marker names the recording lacks: one line naming them and --map.
  const std::string pavllo = testing::config_path("hand/pavllo2018.toml");
  const testing::CommandResult bad = run_cli("-q fuse --markers " + testing::shared_data("qualisys-glove/recording.tsv") +
                                             " --hand " + pavllo + " --out " + dir.file("b.h5") + " --no-compare");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.output, HasSubstr("hand-model markers the recording lacks (9): LEHAR"));
  EXPECT_THAT(bad.output, HasSubstr("--map MAP.toml"));
  EXPECT_EQ(bad.output.find('\n'), bad.output.size() - 1) << bad.output;
  EXPECT_FALSE(core::path_exists(dir.file("b.h5")));
}

}  // namespace
}  // namespace fingertrack
