#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <map>
#include <set>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/session.h"
#include "fingertrack/sim/dataset.h"
#include "sim_test_util.h"

namespace fingertrack::sim {
namespace {

using fingertrack::testing::TempDir;

TEST(Dataset, DefaultPlanHasTheReferenceSplitAndMinutes) {
  const SimOptions o = testing::default_options();
  const std::vector<SessionPlan> plans = plan_dataset(o);
  std::map<std::string, double> minutes;
  std::map<std::string, std::set<std::string>> subjects;
  std::map<std::string, int> per_subject;
  for (size_t i = 0; i < plans.size(); ++i) {
    EXPECT_EQ(plans[i].index, int(i));
    minutes[plans[i].split] += double(plans[i].num_frames) / o.fps / 60.0;
    subjects[plans[i].split].insert(plans[i].subject);
    ++per_subject[plans[i].subject];
  }
  EXPECT_NEAR(minutes["train"], 30.0, 0.01);
  EXPECT_NEAR(minutes["val"], 6.0, 0.01);
  EXPECT_NEAR(minutes["test"], 6.0, 0.01);
  EXPECT_EQ(subjects["train"], (std::set<std::string>{"S1", "S2"}));
  EXPECT_EQ(subjects["val"], (std::set<std::string>{"S3"}));
  EXPECT_EQ(subjects["test"], (std::set<std::string>{"S4"}));
  EXPECT_EQ(per_subject["S1"], 5);
  EXPECT_EQ(per_subject["S3"], 2);
  EXPECT_EQ(plans.front().session, "S1_01");
}

TEST(Dataset, MinutesScaleTheWholeDataset) {
  SimOptions o = testing::default_options();
  scale_dataset(&o, 3.0);
  EXPECT_EQ(o.dataset.train_minutes, 3.0);
  EXPECT_NEAR(o.dataset.val_minutes, 0.6, 1e-12);
  EXPECT_NEAR(o.dataset.test_minutes, 0.6, 1e-12);
  EXPECT_EQ(plan_dataset(o).size(), 8u);  // at least 2 sessions per subject
  EXPECT_THROW(scale_dataset(&o, 0.0), core::InputError);
}

template <typename T>
bool same(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0;
}

TEST(Dataset, RunWritesSessionsAndManifestIndependentOfJobs) {
  SimOptions o = testing::default_options();
  scale_dataset(&o, 0.2);  // 12 s of training data
  TempDir one, two;
  SimRunOptions run;
  run.progress = false;
  run.created_by = "fingertrack test";
  run.out_dir = one.path() + "/out";
  run.jobs = 1;
  const SimSummary a = run_simulation(o, run);
  run.out_dir = two.path() + "/out";
  run.jobs = 2;
  const SimSummary b = run_simulation(o, run);
  EXPECT_EQ(a.sessions, 8);
  EXPECT_EQ(a.frames, b.frames);
  EXPECT_GT(a.bytes_on_disk, 0u);
  ASSERT_EQ(a.markers.size(), 9u);
  const io::Manifest m = io::read_manifest(a.manifest_path);
  ASSERT_EQ(m.sessions.size(), 8u);
  EXPECT_NO_THROW(io::check_manifest_sessions(m));
  EXPECT_EQ(m.split("train").size(), 4u);
  EXPECT_EQ(m.split("test").front()->subject, "S4");
  for (const io::ManifestEntry& e : m.sessions) {
    const io::Session sa = io::read_session(e.path);
    const io::Session sb = io::read_session(two.path() + "/out/" + e.file);
    EXPECT_EQ(sa.created_by, "fingertrack test");
    EXPECT_TRUE(sa.has_truth());
    EXPECT_TRUE(same(sa.markers_p_W, sb.markers_p_W)) << e.file;
    EXPECT_TRUE(same(sa.imu_q_WS, sb.imu_q_WS)) << e.file;
    EXPECT_TRUE(same(sa.truth_angles, sb.truth_angles)) << e.file;
  }
  const std::string text = format_summary(a);
  for (const char* word : {"train", "val", "test", "LMIF", "p90", "0.36", "MB", "frames/s"})
    EXPECT_NE(text.find(word), std::string::npos) << word << "\n" << text;
}

TEST(Dataset, RefusesAFolderWithFilesUnlessForced) {
  SimOptions o = testing::default_options();
  scale_dataset(&o, 0.05);
  TempDir dir;
  core::write_text_file_atomic(dir.file("notes.txt"), "mine");
  SimRunOptions run;
  run.progress = false;
  run.out_dir = dir.path();
  EXPECT_THROW(run_simulation(o, run), core::InputError);
  EXPECT_FALSE(core::path_exists(dir.file("manifest.toml")));
  run.force = true;
  EXPECT_NO_THROW(run_simulation(o, run));
  EXPECT_TRUE(core::path_exists(dir.file("manifest.toml")));
}

}  // namespace
}  // namespace fingertrack::sim
