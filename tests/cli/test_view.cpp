// `fingertrack view`: pages of sessions and track outputs; bad input is a one-line error.
#include <gmock/gmock.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "browser_check.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/session.h"
#include "kinematic_session.h"
#include "test_support.h"

namespace fingertrack {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;
using testing::run_cli;
namespace fs = std::filesystem;

class View : public ::testing::Test {
 protected:
  void SetUp() override {
    const hand::HandModel& hand = testing::reference_hand();
    testing::KinematicSessionOptions o;
    o.frames = 300;
    o.glove = true;
    const io::Session s = testing::make_kinematic_session(
        hand, o,
        [&](double t, double* q) {
          for (int k = 0; k < hand.num_dofs(); ++k) q[k] = 0.3 + 0.2 * std::sin(t + k);
        },
        [](double t) {
          Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
          X.translation() = Eigen::Vector3d(0.05 * t, 0.0, 1.0);
          return X;
        },
        [](int64_t t, int m) { return m == 5 && t >= 40 && t < 90; });
    io::write_session(session(), s);
    const auto r = run_cli("export --from-reference " + testing::shared_data("pavllo2018") + " --hand-model " +
                           testing::config_path("hand/pavllo2018.toml") + " --out " + dir_.file("ref.pt"));
    ASSERT_EQ(r.exit_code, 0) << r.output;
  }
  std::string session() const { return dir_.file("S1_01.h5"); }
  testing::TempDir dir_;
};

TEST_F(View, SessionAndItsTrackOutputInOneClip) {
  auto r = run_cli("track --model " + dir_.file("ref.pt") + " --in " + session() + " --occlude temporal-0-3s --h5 " +
                   dir_.file("pred.h5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cli("view " + session() + " " + dir_.file("pred.h5") + " --out " + dir_.file("v.html"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("wrote " + dir_.file("v.html") + ": 1 clip, 300 frames"));
  EXPECT_THAT(r.output, HasSubstr("MB per minute"));
  const std::string h = core::read_text_file(dir_.file("v.html"));
  EXPECT_THAT(h, HasSubstr("\"name\":\"predicted\""));
  EXPECT_THAT(h, HasSubstr("\"name\":\"glove-only\""));
  // An existing page is kept unless --force.
  r = run_cli("view " + session() + " --out " + dir_.file("v.html"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_THAT(r.output, HasSubstr("--force"));
  r = run_cli("view " + session() + " --start 1 --end 2 --force --out " + dir_.file("v.html"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("1 clip, 60 frames"));

  if (!testing::have_chromium()) GTEST_SKIP() << "chromium not found: the page is not opened";
  r = run_cli("view " + session() + " " + dir_.file("pred.h5") + " --force --out " + dir_.file("v.html"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  testing::PageCheckOptions po;
  po.eval = {"window.fingertrackView.counts()", "window.fingertrackView.sources()"};
  const nlohmann::json j = testing::check_page(dir_.file("v.html"), po);
  testing::expect_healthy(j);
  EXPECT_EQ(j["eval"][0]["markers"], 9);
  EXPECT_EQ(j["eval"][0]["filled"], 9);
  EXPECT_EQ(j["eval"][1], nlohmann::json({"truth", "glove-only", "predicted"}));
}

// The shared Qualisys take (6 s of it, fused by `dataset build`): a real recording's page.
TEST(ViewRecording, SharedQualisysTake) {
  testing::TempDir dir;
  std::ostringstream recipe;
  recipe << "name = \"qg\"\n[defaults]\nhand = \"" << testing::config_path("hand/qualisys-glove13.toml") << "\"\n"
         << "map = \"" << testing::config_path("map/qualisys-glove13.toml") << "\"\n"
         << "[fusion]\ncalib_frames = 30\n[[subjects]]\nname = \"A\"\n"
         << "[[takes]]\nname = \"t\"\nmarkers = \"" << testing::shared_data("qualisys-glove/recording.tsv") << "\"\n"
         << "subject = \"A\"\nsplit = \"test\"\nstart_s = 40.0\nend_s = 46.0\n";
  core::write_text_file_atomic(dir.file("dataset.toml"), recipe.str());
  auto r = run_cli("-q dataset build " + dir.file("dataset.toml") + " --out " + dir.file("D") + " --no-card");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = run_cli("view " + dir.file("D/sessions/t.h5") + " --out " + dir.file("t.html"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("1 clip, 600 frames"));
  if (!testing::have_chromium()) GTEST_SKIP() << "chromium not found: the page is not opened";
  testing::PageCheckOptions po;
  po.eval = {"window.fingertrackView.counts()", "window.fingertrackView.sources()",
             "window.fingertrackView.series()"};
  const nlohmann::json j = testing::check_page(dir.file("t.html"), po);
  testing::expect_healthy(j);
  EXPECT_TRUE(j["view_error"].is_null()) << j.dump();
  EXPECT_EQ(j["eval"][0]["markers"], 13);
  EXPECT_EQ(j["eval"][0]["bones"], 20);
  EXPECT_EQ(j["eval"][1], nlohmann::json({"fused"}));
  EXPECT_EQ(j["eval"][2], nlohmann::json({"fusion marker residual (RMS)"}));  // no truth: nothing else to compare
}

TEST_F(View, BadInputIsOneLineAndNoPage) {
  // A damaged session file.
  std::string bytes = core::read_text_file(session());
  bytes.resize(bytes.size() / 2);
  {
    std::ofstream f(dir_.file("cut.h5"), std::ios::binary);
    f << bytes;
  }
  auto one_line = [](const testing::CommandResult& r) {
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_THAT(r.output, HasSubstr("fingertrack: error: "));
    EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  };
  one_line(run_cli("view " + dir_.file("cut.h5") + " --out " + dir_.file("v.html")));
  one_line(run_cli("view " + dir_.file("missing.h5") + " --out " + dir_.file("v.html")));
  one_line(run_cli("view " + dir_.path() + " --out " + dir_.file("v.html")));  // a folder, no report.json
  const auto r = run_cli("view " + session() + " --three-dir /nonexistent --out " + dir_.file("v.html"));
  one_line(r);
  EXPECT_THAT(r.output, HasSubstr("libjs-three"));
  one_line(run_cli("view " + session() + " --start 50 --end 60 --out " + dir_.file("v.html")));
  EXPECT_FALSE(fs::exists(dir_.file("v.html")));
}

}  // namespace
}  // namespace fingertrack
