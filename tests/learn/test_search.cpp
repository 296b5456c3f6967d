#include "fingertrack/learn/search.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "fingertrack/core/files.h"
#include "learn_fixture.h"

namespace fingertrack {
namespace {

using testing::error_of;
using testing::TempDir;

SearchSpace space_from(const TempDir& dir, const std::string& text) {
  write_text_file_atomic(dir.file("space.toml"), text);
  return load_search_space(dir.file("space.toml"));
}

TEST(Search, GridExpandsEveryCombination) {
  TempDir dir;
  const SearchSpace s = space_from(dir,
                                   "mode = \"grid\"\n[params]\n\"trainer.lr\" = [1e-3, 3e-4]\n"
                                   "\"joint.width\" = [64, 128]\n\"joint.depth\" = [2, 3, 4]\n");
  const std::vector<SearchTrial> trials = expand_search(s, TrainOptions());
  ASSERT_EQ(trials.size(), 12u);
  EXPECT_EQ(trials[0].name, "trial_001");
  // Depth 4 without a dropout key: the reference pattern (rate after all but the last).
  const SearchTrial& last = trials.back();
  EXPECT_EQ(last.options.joint.hidden, (std::vector<int>{128, 128, 128, 128}));
  EXPECT_EQ(last.options.joint.dropout, (std::vector<double>{0.1, 0.1, 0.1, 0.0}));
  EXPECT_DOUBLE_EQ(last.options.trainer.lr, 3e-4);
  EXPECT_EQ(trials[0].options.joint.hidden, (std::vector<int>{64, 64}));
}

TEST(Search, NestedTablesListsAndDropoutShorthand) {
  TempDir dir;
  const SearchSpace s = space_from(dir,
                                   "[params.marker]\nhidden = [[32, 16, 32], [64]]\n"
                                   "dropout_rate = [0.0, 0.2]\n[params.trainer]\nbatch_size = 64\n");
  const std::vector<SearchTrial> t = expand_search(s, TrainOptions());
  ASSERT_EQ(t.size(), 4u);
  int deep_with_dropout = 0;
  for (const SearchTrial& trial : t) {
    const NetOptions& m = trial.options.marker;
    EXPECT_EQ(trial.options.trainer.batch_size, 64);
    if (m.hidden.size() == 1) {
      EXPECT_EQ(m.hidden, (std::vector<int>{64}));
      EXPECT_EQ(m.dropout, (std::vector<double>{0.0}));  // the last hidden layer: none
      continue;
    }
    EXPECT_EQ(m.hidden, (std::vector<int>{32, 16, 32}));
    const double r = m.dropout[0];
    EXPECT_EQ(m.dropout, (std::vector<double>{r, r, 0.0}));
    deep_with_dropout += r == 0.2;
  }
  EXPECT_EQ(deep_with_dropout, 1);
}

TEST(Search, RandomDrawsAreSeededAndInRange) {
  TempDir dir;
  const std::string text =
      "mode = \"random\"\ntrials = 15\nseed = 4\n[params]\n"
      "\"trainer.lr\" = { min = 1e-4, max = 1e-2, log = true }\n"
      "\"joint.width\" = { min = 16, max = 64, integer = true }\n\"trainer.batch_size\" = [32, 64]\n";
  const SearchSpace s = space_from(dir, text);
  const auto a = expand_search(s, TrainOptions()), b = expand_search(s, TrainOptions());
  ASSERT_EQ(a.size(), 15u);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].values, b[i].values);
    EXPECT_GE(a[i].options.trainer.lr, 1e-4 * 0.999);
    EXPECT_LE(a[i].options.trainer.lr, 1e-2 * 1.001);
    EXPECT_GE(a[i].options.joint.hidden[0], 16);
    EXPECT_LE(a[i].options.joint.hidden[0], 64);
  }
}

TEST(Search, BadSpacesAreRejected) {
  TempDir dir;
  EXPECT_NE(error_of([&] { space_from(dir, "[params]\n\"trainer.nope\" = [1]\n"); }).find("trainer.nope"),
            std::string::npos);
  EXPECT_NE(error_of([&] { space_from(dir, "[params]\n\"trainer.lr\" = { min = 1, max = 2 }\n"); })
                .find("random"),
            std::string::npos);
  EXPECT_NE(error_of([&] { space_from(dir, "[params]\n\"trainer.lr\" = []\n"); }).find("empty"),
            std::string::npos);
  EXPECT_NE(error_of([&] { space_from(dir, "[params]\n\"trainer.lr\" = [\"x\"]\n"); }).find("trainer.lr"),
            std::string::npos);
  EXPECT_NE(error_of([&] { space_from(dir, "mode = \"random\"\n[params]\n\"trainer.lr\" = [1e-3]\n"); })
                .find("trials"),
            std::string::npos);
  EXPECT_NE(error_of([&] { space_from(dir, "folds = 3\n[params]\n\"trainer.lr\" = [1e-3]\n"); })
                .find("folds"),
            std::string::npos);
  EXPECT_NE(error_of([&] { space_from(dir, "mode = \"grid\"\n"); }).find("no [params]"), std::string::npos);
}

TEST(Search, RunsRanksAndKeepsTheBestRun) {
  TempDir tmp;
  const std::string manifest = testing::write_small_dataset(tmp.file(""));
  const SearchSpace space =
      space_from(tmp, "[params]\n\"joint.width\" = [4, 32]\n\"trainer.lr\" = [1e-5, 3e-3]\n");
  TrainOptions base = testing::tiny_options();
  base.trainer.max_epochs = 3;
  SearchOptions so;
  so.out = tmp.file("search");
  so.progress = false;
  const SearchSummary s = run_search(space, base, so, in_process_trial_runner(manifest, "joint"));
  ASSERT_EQ(s.outcomes.size(), 4u);
  for (const TrialOutcome& o : s.outcomes) EXPECT_TRUE(o.ok) << o.error;
  for (size_t i = 1; i < s.ranking.size(); ++i)
    EXPECT_LE(s.outcomes[size_t(s.ranking[i - 1])].score, s.outcomes[size_t(s.ranking[i])].score);
  // lr 1e-5 for 3 epochs barely moves: a 3e-3 trial wins.
  EXPECT_DOUBLE_EQ(s.trials[size_t(s.ranking.front())].options.trainer.lr, 3e-3);
  EXPECT_EQ(s.best_dir, so.out + "/trials/" + s.trials[size_t(s.ranking.front())].name);
  EXPECT_TRUE(path_exists(so.out + "/best/joint/best.pt"));
  EXPECT_TRUE(path_exists(so.out + "/search.csv"));
  const std::string csv = read_text_file(so.out + "/search.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_EQ(csv.rfind("rank,trial,score,status,joint.width,trainer.lr,", 0), 0u) << csv;
  int checkpoints = 0;
  for (const SearchTrial& t : s.trials) checkpoints += path_exists(so.out + "/trials/" + t.name + "/joint/best.pt");
  EXPECT_EQ(checkpoints, 1);  // only the best trial keeps its checkpoints
  EXPECT_NE(s.table().find("trial_00"), std::string::npos);
}

TEST(Search, FailedTrialsAreRankedLast) {
  TempDir tmp;
  const SearchSpace space = space_from(tmp, "[params]\n\"trainer.lr\" = [1e-3, 2e-3]\n");
  SearchOptions so;
  so.out = tmp.file("search");
  so.progress = false;
  int calls = 0;
  const TrialRunner runner = [&](const SearchTrial& t, const std::string&) {
    ++calls;
    if (t.id == 1) throw InputError("trial", "diverged");
    TrialOutcome o;
    o.ok = true;
    o.score = 0.5;
    return o;
  };
  const SearchSummary s = run_search(space, TrainOptions(), so, runner);
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(s.ranking.front(), 1);
  EXPECT_FALSE(s.outcomes[0].ok);
  EXPECT_NE(s.outcomes[0].error.find("diverged"), std::string::npos);
}

}  // namespace
}  // namespace fingertrack
