// `fingertrack fuse`: the calibration-pose option of imports, and its misuse as one-line
// errors that leave nothing behind.
#include <gmock/gmock.h>

#include <fstream>
#include <iterator>

#include "fingertrack/core/files.h"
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
  const Session s = read_session_info(out);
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
  for (const std::string bad : {"2:1", "1", "a:2", "1:2x", "0:inf", "1:2:3"}) {
    const testing::CommandResult r = run_cli(import_args(out) + " --calibration-pose " + bad);
    EXPECT_EQ(r.exit_code, 1) << bad;
    EXPECT_THAT(r.output, StartsWith("fingertrack: error: --calibration-pose: expected BEGIN:END"));
    EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << r.output;
    EXPECT_FALSE(path_exists(out)) << bad;
  }
  const testing::CommandResult r = run_cli("-q fuse " + out + " --calibration-pose 0:1");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--calibration-pose go with --markers"));
}

}  // namespace
}  // namespace fingertrack
