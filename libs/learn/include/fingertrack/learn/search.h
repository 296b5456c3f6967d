#pragma once
// Hyperparameter search over training options, scored on the validation split or by
// k-fold cross-validation over sessions.
//
// Search space file (TOML):
//   mode = "grid"            # "grid" (every combination) or "random"
//   trials = 20              # random: number of draws
//   seed = 1                 # random: draw seed; also seeds the fold partition
//   folds = 0                # 0: score on the manifest's val split; K >= 2: k-fold (below)
//   [params]                 # any training option key (train_option_keys()), e.g.
//   "trainer.lr" = [1e-3, 3e-4]
//   "joint.hidden" = [[200, 200, 200], [256, 256]]
//   "trainer.batch_size" = [32, 64]
//   # shorthands: <net>.width and <net>.depth set <net>.hidden = [width] * depth;
//   # <net>.dropout_rate sets that rate after every hidden layer but the last.
//   "joint.width" = [128, 256]
//   "joint.depth" = [2, 3]
//   # random mode also takes ranges: { min = 1e-4, max = 1e-2, log = true, integer = false }
//   "trainer.lr" = { min = 1e-4, max = 3e-3, log = true }
// When a trial changes the depth without setting dropout, the base config's largest rate
// is placed as the reference does (after every hidden layer but the last).
// A run's score is the sum of the best validation losses (MSE, normalized units) of the
// models it trains; lower is better. With folds = 0 a trial is one run on the manifest's
// own train / val split.
//
// k-fold (folds = K >= 2): the train and val sessions are pooled and partitioned into K
// folds (partition_folds; the test split is never read). Rule: when the pool has at least
// K subjects, whole subjects are the units, so a fold's validation subjects are unseen in
// its training; otherwise single sessions are. Units are shuffled with the space's seed
// (which only breaks ties), sorted by frame count, largest first, and each goes to the fold
// with the fewest frames so far (then the fewest units, then the lowest index): balanced
// by frames, deterministic, and every fold gets at least one unit. Each trial trains K runs
// into trials/<name>/fold_<k>/, run k on trials/<name>/fold_<k>.manifest.toml (fold k as
// val, the others as train, absolute session paths). The trial's score is the mean of the
// K run scores; search.csv adds score_std (sample std over folds) and fold_scores. The
// best trial's fold_0 run is what OUT/best links to and what keeps its checkpoints: it was
// trained on K-1 folds, not on all of train + val (retrain on the original split with
// `fingertrack train --config OUT/best/config.toml` when that matters).
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "fingertrack/learn/train_options.h"
#include "fingertrack/learn/train_run.h"

namespace fingertrack::learn {

struct SearchParam {
  std::string key;
  std::vector<std::string> values;  // TOML text of each value
  bool is_range = false;            // random mode: {min, max, log, integer}
  double min = 0.0, max = 0.0;
  bool log = false, integer = false;
};

struct SearchSpace {
  std::string path;
  std::string mode = "grid";
  int trials = 0;
  uint64_t seed = 1;
  int folds = 0;  // 0: the manifest's val split; >= 2: k-fold over sessions
  std::vector<SearchParam> params;
};
// Throws InputError naming the file, line and key for unknown keys, empty value lists,
// ranges in grid mode, or values the training options reject.
SearchSpace load_search_space(const std::string& path);

struct SearchTrial {
  int id = 0;
  std::string name;                                        // "trial_003"
  std::vector<std::pair<std::string, std::string>> values;  // key, TOML value
  TrainOptions options;
  // The manifest to train on; empty = the runner's own. run_search sets it (and a name
  // "<trial>_fold<k>") for each fold run of a k-fold search.
  std::string dataset;
};
// Every trial (grid: all combinations; random: `trials` draws), each validated.
std::vector<SearchTrial> expand_search(const SearchSpace& space, const TrainOptions& base);

struct TrialOutcome {
  bool ok = false;
  std::string error;       // when not ok
  double score = 0.0;      // sum of best val losses; k-fold: their mean over the folds
  std::vector<double> fold_scores;  // k-fold: each fold run's score (empty otherwise)
  double score_std = 0.0;  // k-fold: sample standard deviation of fold_scores
  RunResult result;        // k-fold: fold 0's run
  double seconds = 0.0;
};
// Trains one trial into run_dir. Must be safe to call from several threads when the
// search runs with jobs > 1 (e.g. by starting a child process per trial).
using TrialRunner = std::function<TrialOutcome(const SearchTrial&, const std::string& run_dir)>;

// Runs `run_training` in this process (not thread-safe: torch's thread settings are
// process-wide; use it with jobs = 1).
TrialRunner in_process_trial_runner(const std::string& dataset, const std::string& models);
// Fills a TrialOutcome from a finished run directory (summary.toml).
TrialOutcome outcome_from_run(const std::string& run_dir);
// One child process per trial (`EXE --quiet train --dataset D --model MODELS --config
// SEARCH/trials/<name>.toml --out RUN`), so trials can run in parallel (torch's thread
// settings are process-wide); its stderr goes to SEARCH/trials/<name>.log, whose last line
// is the trial's error when it fails. `exe` empty: this process's own executable.
TrialRunner subprocess_trial_runner(const std::string& dataset, const std::string& models,
                                    const std::string& search_dir, std::string exe = "");

// The k-fold partition of a manifest's train and val sessions (test excluded).
struct FoldPartition {
  struct Session {
    std::string path;     // absolute
    std::string subject;
    int64_t frames = 0;
  };
  bool by_subject = false;             // units were whole subjects (>= K subjects)
  std::vector<Session> sessions;       // the pooled train + val sessions, manifest order
  std::vector<int> fold_of;            // per session: its fold, 0 .. K-1
  std::vector<int64_t> fold_frames;    // per fold: total frames
  int folds() const { return int(fold_frames.size()); }
};
// The rule described at the top, on sessions given directly (frames as counted by the
// caller). Throws InputError when there are fewer than `folds` sessions or folds < 2.
FoldPartition partition_folds(std::vector<FoldPartition::Session> sessions, int folds, uint64_t seed);
// Reads the manifest and each train / val session's frame count (attributes only).
FoldPartition partition_folds(const std::string& manifest, int folds, uint64_t seed);
// Writes the manifest of fold `k` (fold k = val, the rest = train) to `path`.
void write_fold_manifest(const FoldPartition& p, int k, const std::string& name, const std::string& path);

struct SearchOptions {
  std::string out;         // search directory: trials/<name>/, search.csv, best -> trial
  std::string dataset;     // the manifest; required when the space has folds >= 2
  int jobs = 1;            // trials at the same time
  bool keep_all = false;   // keep the checkpoints of every trial (default: the best only)
  bool force = false;
  bool progress = true;
};

struct SearchSummary {
  std::string out;
  std::vector<SearchTrial> trials;
  std::vector<TrialOutcome> outcomes;  // per trial, same order
  std::vector<int> ranking;            // trial indices, best first (failed ones last)
  std::string best_dir;                // empty when every trial failed
  std::string table() const;           // the ranked table as printed
};

// Runs every trial, writes OUT/search.csv (ranked) and OUT/best (a symlink to the best
// trial's run directory; k-fold: its fold_0 run), removes the other runs' checkpoints
// unless keep_all. k-fold also writes OUT/folds.csv (fold, subject, frames, session).
SearchSummary run_search(const SearchSpace& space, const TrainOptions& base,
                         const SearchOptions& options, const TrialRunner& runner);

}  // namespace fingertrack::learn
