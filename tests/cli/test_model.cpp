// `fingertrack model check | show | fit`: a hand model listed, drawn and fitted to the real
// Qualisys recording, the fitted model read back by the other commands.
#include <gmock/gmock.h>

#include <filesystem>

#include "fingertrack/core/files.h"
#include "fingertrack/hand/hand_model.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using testing::run_cli;
using testing::TempDir;

TEST(ModelCommand, CheckListsTheModel) {
  const auto r = run_cli("model check " + testing::config_path("hand/qualisys-glove13.toml"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("model qualisys-glove13 (right hand): 21 bones, 26 DoFs, 13 markers"));
  EXPECT_THAT(r.output, HasSubstr("little_middle"));
  EXPECT_THAT(r.output, HasSubstr("checks: ok"));
  // The observability report: every DoF, the Jacobian's rank, the best added markers.
  EXPECT_THAT(r.output, HasSubstr("observability (200 poses drawn within the limits, seed 1)"));
  EXPECT_THAT(r.output, HasSubstr("  thumb3.x "));
  EXPECT_THAT(r.output, HasSubstr("rank of the marker Jacobian: 26 of 26"));
  EXPECT_THAT(r.output, HasSubstr("best added marker (of "));
  const auto p = run_cli("model check " + testing::config_path("hand/pavllo2018.toml") + " --poses 20 --candidates 1");
  ASSERT_EQ(p.exit_code, 0) << p.output;
  EXPECT_THAT(p.output, HasSubstr("rank of the marker Jacobian: 18 of 26"));
  EXPECT_THAT(p.output, HasSubstr("2 of 5 combinations unobserved among index1.x"));
  EXPECT_THAT(p.output, HasSubstr("  1. "));
  EXPECT_THAT(p.output, ::testing::Not(HasSubstr("  2. ")));
  const auto q = run_cli("model check " + testing::config_path("hand/pavllo2018.toml") + " --no-observability");
  EXPECT_THAT(q.output, ::testing::Not(HasSubstr("observability")));
  const auto bad = run_cli("model check " + testing::config_path("hand/pavllo2018.toml") + " --poses 0");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_THAT(bad.output, HasSubstr("num_poses = 0"));
  EXPECT_EQ(bad.output.find('\n'), bad.output.size() - 1) << bad.output;
  TempDir dir;
  core::write_text_file_atomic(dir.file("bad.toml"), "[model]\nname = \"x\"\nhand = \"left\"\n[[bone]]\nname = \"hand\"\nlength = 3\n");
  const auto b = run_cli("model check " + dir.file("bad.toml"));
  EXPECT_EQ(b.exit_code, 1);
  EXPECT_THAT(b.output, HasSubstr("bad.toml"));
  EXPECT_EQ(b.output.find('\n'), b.output.size() - 1) << b.output;
}

TEST(ModelCommand, MirrorWritesTheOtherHand) {
  TempDir dir;
  const std::string out = dir.file("left.toml");
  auto r = run_cli("model mirror " + testing::config_path("hand/qualisys-glove13.toml") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("mirrored into qualisys-glove13-left (left hand)"));
  const hand::HandModel left = hand::HandModel::load(out);
  EXPECT_EQ(left.hand_side(), "left");
  const auto c = run_cli("model check " + out + " --no-observability");
  EXPECT_THAT(c.output, HasSubstr("checks: ok"));
  r = run_cli("model mirror " + testing::config_path("hand/qualisys-glove13.toml") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("exists"));
  r = run_cli("model mirror " + out + " --out " + dir.file("right.toml") + " --name back");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(hand::HandModel::load(dir.file("right.toml")).name(), "back");
}

TEST(ModelCommand, ShowWritesAPng) {
  TempDir dir;
  const std::string out = dir.file("rest.png");
  auto r = run_cli("model show " + testing::config_path("hand/pavllo2018.toml") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string png = core::read_text_file(out);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  EXPECT_GT(png.size(), size_t(3 * 420 * 444 * 3));  // stored blocks: at least the raw pixels
  r = run_cli("model show " + testing::config_path("hand/pavllo2018.toml") + " --out " + out);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("exists"));
}

TEST(ModelCommand, FitTheRealRecordingAndUseTheResult) {
  TempDir dir;
  const std::string out = dir.file("S1.toml");
  const auto r = run_cli("model fit --template " + testing::config_path("hand/qualisys-glove13.toml") + " --markers " +
                         testing::shared_data("qualisys-glove/recording.tsv") + " --subject S1 --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::printf("%s", r.output.c_str());  // the fitted scales, for the record
  EXPECT_THAT(r.output, HasSubstr("bone scales: index"));
  EXPECT_THAT(r.output, HasSubstr("handedness: right hand"));
  // The take holds no flat hand and no calibration pose is given: said, with what to do.
  EXPECT_THAT(r.output, HasSubstr("warning: no flat-hand frame in "));
  EXPECT_THAT(r.output, HasSubstr("--calibration-pose BEGIN:END"));
  const hand::HandModel fitted = hand::HandModel::load(out);
  EXPECT_EQ(fitted.name(), "qualisys-glove13-S1");
  EXPECT_EQ(fitted.num_dofs(), 26);
  const auto c = run_cli("model check " + out);
  EXPECT_EQ(c.exit_code, 0) << c.output;
  // The fitted model fuses the recording it came from.
  const auto f = run_cli("-q fuse --markers " + testing::shared_data("qualisys-glove/recording.tsv") + " --hand " + out +
                         " --out " + dir.file("take.h5") + " --no-compare");
  EXPECT_EQ(f.exit_code, 0) << f.output;
  // The left-hand model of the same layout is refused for this right hand, in one line.
  const auto m = run_cli("model mirror " + testing::config_path("hand/qualisys-glove13.toml") + " --out " +
                         dir.file("left.toml"));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  const auto w = run_cli("-q model fit --template " + dir.file("left.toml") + " --markers " +
                         testing::shared_data("qualisys-glove/recording.tsv") + " --out " + dir.file("S1-left.toml"));
  EXPECT_EQ(w.exit_code, 1) << w.output;
  EXPECT_THAT(w.output, HasSubstr("the markers show a right hand, template 'qualisys-glove13-left' is a left hand"));
  EXPECT_THAT(w.output, HasSubstr("model mirror"));
  EXPECT_EQ(w.output.find('\n'), w.output.size() - 1) << w.output;
  EXPECT_FALSE(std::filesystem::exists(dir.file("S1-left.toml")));
}

}  // namespace
}  // namespace fingertrack
