#include "fingertrack/learn/search.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>

#include "fingertrack/core/files.h"
#include "fingertrack/io/manifest.h"
#include "learn_fixture.h"

namespace fingertrack::learn {
namespace {

using testing::error_of;
using testing::TempDir;

SearchSpace space_from(const TempDir& dir, const std::string& text) {
  core::write_text_file_atomic(dir.file("space.toml"), text);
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

TEST(Search, ShippedSpacesLoad) {
  const std::string dir = std::string(FT_SOURCE_DIR) + "/configs/train/search/";
  const SearchSpace grid = load_search_space(dir + "joint_grid.toml");
  EXPECT_EQ(grid.mode, "grid");
  EXPECT_EQ(grid.folds, 0);
  EXPECT_EQ(expand_search(grid, TrainOptions()).size(), 12u);
  const SearchSpace kfold = load_search_space(dir + "joint_kfold.toml");
  EXPECT_EQ(kfold.folds, 4);
  EXPECT_EQ(kfold.seed, 1u);
  ASSERT_EQ(kfold.params.size(), 3u);
  EXPECT_EQ(kfold.params[2].key, "trainer.lr");
  EXPECT_EQ(kfold.params[2].values, (std::vector<std::string>{"0.001", "0.00029999999999999997"}));
  EXPECT_EQ(expand_search(kfold, TrainOptions()).size(), 8u);
  // Type errors name the key and the value.
  TempDir tmp;
  EXPECT_NE(error_of([&] { space_from(tmp, "trials = \"many\"\n"); }).find("'trials' must be an integer, got 'many'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { space_from(tmp, "[params]\n\"trainer.lr\" = { min = 1 }\n"); })
                .find("missing required key 'trainer.lr.max'"),
            std::string::npos);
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
  for (const char* bad : {"folds = 1\n", "folds = -2\n", "folds = \"3\"\n"})
    EXPECT_NE(error_of([&] { space_from(dir, std::string(bad) + "[params]\n\"trainer.lr\" = [1e-3]\n"); })
                  .find("folds"),
              std::string::npos)
        << bad;
  EXPECT_EQ(space_from(dir, "folds = 3\n[params]\n\"trainer.lr\" = [1e-3]\n").folds, 3);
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
  EXPECT_TRUE(core::path_exists(so.out + "/best/joint/best.pt"));
  EXPECT_TRUE(core::path_exists(so.out + "/search.csv"));
  const std::string csv = core::read_text_file(so.out + "/search.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 5);
  EXPECT_EQ(csv.rfind("rank,trial,score,status,joint.width,trainer.lr,", 0), 0u) << csv;
  int checkpoints = 0;
  for (const SearchTrial& t : s.trials) checkpoints += core::path_exists(so.out + "/trials/" + t.name + "/joint/best.pt");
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
    if (t.id == 1) throw core::InputError("trial", "diverged");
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

std::vector<FoldPartition::Session> pool(const std::vector<std::pair<std::string, int64_t>>& subject_frames) {
  std::vector<FoldPartition::Session> out;
  for (size_t i = 0; i < subject_frames.size(); ++i)
    out.push_back({"/data/s" + std::to_string(i) + ".h5", subject_frames[i].first, subject_frames[i].second});
  return out;
}

TEST(SearchFolds, BySubjectIsADeterministicPartition) {
  // 4 subjects, 8 sessions of uneven length, 3 folds: whole subjects per fold.
  const auto sessions = pool({{"A", 100}, {"B", 300}, {"A", 50}, {"C", 120}, {"D", 80},
                              {"B", 10}, {"C", 200}, {"D", 90}});
  const FoldPartition p = partition_folds(sessions, 3, 7);
  ASSERT_EQ(p.folds(), 3);
  EXPECT_TRUE(p.by_subject);
  ASSERT_EQ(p.fold_of.size(), sessions.size());
  std::vector<int64_t> frames(3, 0);
  std::map<std::string, std::set<int>> folds_of_subject;
  for (size_t i = 0; i < sessions.size(); ++i) {
    ASSERT_GE(p.fold_of[i], 0);
    ASSERT_LT(p.fold_of[i], 3);
    frames[size_t(p.fold_of[i])] += sessions[i].frames;
    folds_of_subject[sessions[i].subject].insert(p.fold_of[i]);
  }
  EXPECT_EQ(frames, p.fold_frames);
  for (int64_t f : frames) EXPECT_GT(f, 0);  // no empty fold
  // A subject in one fold only: a fold's val subjects never appear in its train split.
  for (const auto& [subject, folds] : folds_of_subject) EXPECT_EQ(folds.size(), 1u) << subject;
  const FoldPartition again = partition_folds(sessions, 3, 7);
  EXPECT_EQ(again.fold_of, p.fold_of);
  // The manifest order does not matter with whole subjects (they are sorted by name).
  std::vector<FoldPartition::Session> reversed(sessions.rbegin(), sessions.rend());
  const FoldPartition r = partition_folds(reversed, 3, 7);
  for (size_t i = 0; i < sessions.size(); ++i)
    EXPECT_EQ(r.fold_of[sessions.size() - 1 - i], p.fold_of[i]);
}

TEST(SearchFolds, BySessionWhenTooFewSubjects) {
  const auto sessions = pool({{"A", 100}, {"A", 100}, {"B", 100}, {"B", 100}, {"A", 40}});
  const FoldPartition p = partition_folds(sessions, 3, 1);
  EXPECT_FALSE(p.by_subject);
  std::vector<int> count(3, 0);
  for (int f : p.fold_of) {
    ASSERT_GE(f, 0);
    ASSERT_LT(f, 3);
    ++count[size_t(f)];
  }
  for (int c : count) EXPECT_GE(c, 1);
  // Balanced by frames: the three 100-frame units take one fold each before any doubles.
  const int64_t mx = *std::max_element(p.fold_frames.begin(), p.fold_frames.end());
  const int64_t mn = *std::min_element(p.fold_frames.begin(), p.fold_frames.end());
  EXPECT_LE(mx - mn, 100);
  EXPECT_EQ(partition_folds(sessions, 3, 1).fold_of, p.fold_of);
  EXPECT_NE(error_of([&] { partition_folds(pool({{"A", 1}, {"B", 1}}), 3, 1); }).find("at least 3"),
            std::string::npos);
}

TEST(SearchFolds, FoldManifestsLeaveTheTestSplitOut) {
  TempDir tmp;
  testing::SynthOptions o;
  o.frames = 60;
  const std::string manifest = testing::write_synth_dataset(
      tmp.file(""), {{"S1", "train", o}, {"S2", "train", o}, {"S3", "val", o}, {"S4", "test", o},
                     {"S1", "val", o}});
  const FoldPartition p = partition_folds(manifest, 2, 3);
  ASSERT_EQ(p.sessions.size(), 4u);  // the test session is not pooled
  EXPECT_TRUE(p.by_subject);
  for (const auto& s : p.sessions) {
    EXPECT_NE(s.subject, "S4");
    EXPECT_TRUE(std::filesystem::path(s.path).is_absolute()) << s.path;
    EXPECT_EQ(s.frames, 60);
  }
  std::vector<int> seen(p.sessions.size(), 0);
  for (int k = 0; k < 2; ++k) {
    const std::string path = tmp.file("fold_" + std::to_string(k) + ".manifest.toml");
    write_fold_manifest(p, k, "f", path);
    const io::Manifest m = io::read_manifest(path);
    EXPECT_TRUE(m.split("test").empty());
    ASSERT_EQ(m.sessions.size(), p.sessions.size());
    std::set<std::string> train_subjects;
    for (const io::ManifestEntry* e : m.split("train")) train_subjects.insert(e->subject);
    EXPECT_FALSE(m.split("val").empty());
    EXPECT_FALSE(m.split("train").empty());
    for (const io::ManifestEntry* e : m.split("val")) {
      EXPECT_EQ(train_subjects.count(e->subject), 0u) << e->subject;
      for (size_t i = 0; i < p.sessions.size(); ++i) seen[i] += p.sessions[i].path == e->path;
    }
  }
  for (int n : seen) EXPECT_EQ(n, 1);  // each pooled session is val in exactly one fold
}

TEST(SearchFolds, TwoFoldSearchScoresTheMeanOfItsFolds) {
  TempDir tmp;
  const std::string manifest = testing::write_small_dataset(tmp.file(""), 120);
  const SearchSpace space = space_from(tmp, "folds = 2\n[params]\n\"trainer.lr\" = [3e-3]\n");
  TrainOptions base = testing::tiny_options();
  base.trainer.max_epochs = 2;
  SearchOptions so;
  so.out = tmp.file("search");
  so.dataset = manifest;
  so.progress = false;
  const SearchSummary s = run_search(space, base, so, in_process_trial_runner(manifest, "joint"));
  ASSERT_EQ(s.outcomes.size(), 1u);
  const TrialOutcome& o = s.outcomes[0];
  ASSERT_TRUE(o.ok) << o.error;
  ASSERT_EQ(o.fold_scores.size(), 2u);
  EXPECT_NEAR(o.score, 0.5 * (o.fold_scores[0] + o.fold_scores[1]), 1e-12);
  EXPECT_NEAR(o.score_std, std::abs(o.fold_scores[0] - o.fold_scores[1]) / std::sqrt(2.0), 1e-12);
  const std::string trial = so.out + "/trials/trial_001";
  EXPECT_EQ(s.best_dir, trial + "/fold_0");
  EXPECT_TRUE(core::path_exists(so.out + "/best/joint/best.pt"));
  EXPECT_FALSE(core::path_exists(trial + "/fold_1/joint/best.pt"));  // only fold 0 keeps checkpoints
  EXPECT_TRUE(core::path_exists(trial + "/fold_1/summary.toml"));
  for (int k = 0; k < 2; ++k) {
    const io::Manifest m = io::read_manifest(trial + "/fold_" + std::to_string(k) + ".manifest.toml");
    EXPECT_TRUE(m.split("test").empty());
    EXPECT_EQ(m.sessions.size(), 3u);
  }
  const std::string csv = core::read_text_file(so.out + "/search.csv");
  EXPECT_EQ(csv.rfind("rank,trial,score,status,trainer.lr,score_std,fold_scores,", 0), 0u) << csv;
  EXPECT_NE(csv.find(std::to_string(o.fold_scores[0]) + ";" + std::to_string(o.fold_scores[1])),
            std::string::npos)
      << csv;
  EXPECT_TRUE(core::path_exists(so.out + "/folds.csv"));
  EXPECT_NE(s.table().find("over 2 folds"), std::string::npos);
}

}  // namespace
}  // namespace fingertrack::learn
