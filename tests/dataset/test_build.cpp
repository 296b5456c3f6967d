// build_dataset as a library call: a tiny recipe of synthetic marker takes (CSV, two
// subjects, one take per split), built, rebuilt (nothing redone), and a bad take refused
// with nothing left behind. The command line around it is in tests/cli/test_dataset.cpp.
#include "fingertrack/dataset/build.h"

#include <gmock/gmock.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/dataset/card.h"
#include "fingertrack/dataset/recipe.h"
#include "fingertrack/dataset/verify.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "kinematic_session.h"
#include "test_support.h"

namespace fingertrack::dataset {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

// Three CSV takes of the reference hand moving smoothly: a1 (A, train), a2 (A, val), b1 (B, test).
struct Takes {
  TempDir dir;
  Takes() {
    fs::create_directories(dir.file("raw"));
    int n = 0;
    for (const char* take : {"a1", "a2", "b1"}) {
      testing::KinematicSessionOptions ko;
      ko.subject = take[0] == 'a' ? "A" : "B";
      ko.name = take;
      ko.frames = 180;
      const double phase = 0.6 * n++;
      const hand::HandModel& hand = testing::reference_hand();
      const io::Session s = testing::make_kinematic_session(
          hand, ko,
          [&](double t, double* q) {
            for (int k = 0; k < hand.num_dofs(); ++k) q[k] = 0.2 + 0.2 * std::sin(1.5 * t + 0.4 * k + phase);
          },
          [](double t) {
            Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
            X.translation() = Eigen::Vector3d(0.02 * t, 1.0, 0.3);
            return X;
          },
          [](int64_t t, int m) { return m == 4 && t >= 60 && t < 70; });
      io::write_marker_csv(dir.file(std::string("raw/") + take + ".csv"), testing::marker_recording_of(s));
    }
  }
  std::string recipe(const std::string& extra = "") const {
    std::ostringstream o;
    o << "name = \"tiny\"\n[defaults]\nhand = \"" << testing::config_path("hand/pavllo2018.toml") << "\"\n"
      << "[fusion]\ncalib_frames = 30\n[[subjects]]\nname = \"A\"\n[[subjects]]\nname = \"B\"\n";
    const char* const split[] = {"train", "val", "test"};
    int i = 0;
    for (const char* take : {"a1", "a2", "b1"})
      o << "[[takes]]\nname = \"" << take << "\"\nmarkers = \"raw/" << take << ".csv\"\nsubject = \""
        << (take[0] == 'a' ? "A" : "B") << "\"\nsplit = \"" << split[i++] << "\"\n";
    o << extra;
    const std::string path = dir.file("dataset.toml");
    core::write_text_file_atomic(path, o.str());
    return path;
  }
};

BuildOptions options(const std::string& out) {
  BuildOptions o;
  o.out_dir = out;
  o.jobs = 1;
  o.card = false;
  o.progress = false;
  return o;
}

// The card verify asks for, without the 3D page; its figures fail soft (no interpreter).
CardFiles card_without_figures(const std::string& dir) {
  CardOptions co;
  co.python = dir + "/no-python";
  co.view = false;
  return make_card(dir, co);
}

// Files below dir whose name marks an unfinished atomic write (core/files.h: ".NAME.tmp...").
std::vector<std::string> temp_files(const std::string& dir) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::recursive_directory_iterator(dir, ec))
    if (e.path().filename().string().find(".tmp") != std::string::npos) out.push_back(e.path().string());
  return out;
}

TEST(BuildDataset, BuildsSplitsAndManifestThenRebuildsNothing) {
  Takes takes;
  const std::string out = takes.dir.file("D");
  BuildSummary sum = build_dataset(read_recipe(takes.recipe()), options(out));
  EXPECT_EQ(sum.built, 3);
  EXPECT_EQ(sum.skipped, 0);
  EXPECT_EQ(sum.calibrations, 2);  // one per subject
  EXPECT_TRUE(sum.finalized);
  EXPECT_FALSE(sum.card);
  ASSERT_EQ(sum.takes.size(), 3u);
  for (const TakeReport& t : sum.takes) {
    EXPECT_TRUE(t.built) << t.name;
    EXPECT_EQ(t.frames, 180) << t.name;
    EXPECT_GT(t.valid_frames, 150) << t.name;
  }
  EXPECT_EQ(sum.manifest_path, (fs::path(out) / "manifest.toml").string());

  const io::Manifest m = io::read_manifest(out);
  EXPECT_EQ(m.name, "tiny");
  ASSERT_EQ(m.sessions.size(), 3u);
  const char* const names[] = {"a1", "a2", "b1"};
  const char* const splits[] = {"train", "val", "test"};
  for (size_t i = 0; i < 3; ++i) {
    const io::ManifestEntry& e = m.sessions[i];
    SCOPED_TRACE(names[i]);
    EXPECT_EQ(e.file, std::string("sessions/") + names[i] + ".h5");
    EXPECT_EQ(e.split, splits[i]);
    EXPECT_EQ(e.subject, i < 2 ? "A" : "B");
    const io::Session s = io::read_session(e.path);
    EXPECT_TRUE(s.has_fused());
    EXPECT_EQ(s.num_frames, 180);
    EXPECT_TRUE(core::path_exists(out + "/.build/takes/" + names[i] + ".toml"));
    EXPECT_TRUE(core::path_exists(out + "/sessions/" + names[i] + ".fusion.json"));
  }
  EXPECT_FALSE(core::path_exists(out + "/card.md"));  // card = false
  EXPECT_TRUE(temp_files(out).empty());
  const CardFiles card = card_without_figures(out);
  EXPECT_THAT(card.note, HasSubstr("figures not drawn: python interpreter")) << card.note;
  EXPECT_TRUE(core::path_exists(out + "/card.json") && core::path_exists(out + "/card.md"));
  const VerifyReport v = verify_dataset(out);
  EXPECT_TRUE(v.ok()) << v.to_text();
  EXPECT_EQ(v.hashed, 3);

  // Nothing changed: nothing is redone and the manifest stays byte for byte.
  const std::string manifest = core::read_text_file(sum.manifest_path);
  sum = build_dataset(read_recipe(takes.recipe()), options(out));
  EXPECT_EQ(sum.built, 0);
  EXPECT_EQ(sum.skipped, 3);
  EXPECT_EQ(sum.calibrations, 0);
  EXPECT_TRUE(sum.finalized);
  EXPECT_EQ(core::read_text_file(sum.manifest_path), manifest);
}

// A take that cannot be imported fails the build with its name, before anything is
// written: a new folder is not created, an existing dataset keeps its manifest and sessions.
TEST(BuildDataset, ABadTakeIsRefusedAndLeavesNothingBehind) {
  Takes takes;
  core::write_text_file_atomic(takes.dir.file("raw/c1.csv"), "time,x X,x Y,x Z\n0,0,0,0\n");  // one frame
  const std::string bad = "[[takes]]\nname = \"c1\"\nmarkers = \"raw/c1.csv\"\nsubject = \"B\"\nsplit = \"test\"\n";
  const std::string fresh = takes.dir.file("E");
  const std::string msg = fingertrack::testing::error_of([&] { build_dataset(read_recipe(takes.recipe(bad)), options(fresh)); });
  EXPECT_THAT(msg, HasSubstr("take 'c1': ")) << msg;
  EXPECT_TRUE(!core::path_exists(fresh) || fs::is_empty(fresh)) << "a refused build wrote into " << fresh;

  const std::string out = takes.dir.file("D");
  build_dataset(read_recipe(takes.recipe()), options(out));
  card_without_figures(out);
  const std::string manifest = core::read_text_file(out + "/manifest.toml");
  EXPECT_NE(fingertrack::testing::error_of([&] { build_dataset(read_recipe(takes.recipe(bad)), options(out)); }), "(no error)");
  EXPECT_EQ(core::read_text_file(out + "/manifest.toml"), manifest);
  EXPECT_FALSE(core::path_exists(out + "/sessions/c1.h5"));
  EXPECT_FALSE(core::path_exists(out + "/.build/takes/c1.toml"));
  EXPECT_TRUE(temp_files(out).empty());
  EXPECT_TRUE(verify_dataset(out).ok());
}

TEST(BuildDataset, OptionsNameTheBadField) {
  BuildOptions o = options("");
  EXPECT_THAT(fingertrack::testing::error_of([&] { o.validate(); }), HasSubstr("--out"));
  o = options("x");
  o.shard_index = 3;
  o.shard_count = 2;
  EXPECT_THAT(fingertrack::testing::error_of([&] { o.validate(); }), HasSubstr("--shard"));
  o = options("x");
  o.jobs = -1;
  EXPECT_THAT(fingertrack::testing::error_of([&] { o.validate(); }), HasSubstr("--jobs"));
}

}  // namespace
}  // namespace fingertrack::dataset
