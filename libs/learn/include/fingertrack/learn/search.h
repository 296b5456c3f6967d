#pragma once
// Hyperparameter search over training options, scored on the validation split.
//
// Search space file (TOML):
//   mode = "grid"            # "grid" (every combination) or "random"
//   trials = 20              # random: number of draws
//   seed = 1                 # random: draw seed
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
// A trial's score is the sum of the best validation losses (MSE, normalized units) of the
// models it trains; lower is better. k-fold over sessions is not implemented.
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "fingertrack/learn/train_options.h"
#include "fingertrack/learn/train_run.h"

namespace fingertrack {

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
};
// Every trial (grid: all combinations; random: `trials` draws), each validated.
std::vector<SearchTrial> expand_search(const SearchSpace& space, const TrainOptions& base);

struct TrialOutcome {
  bool ok = false;
  std::string error;       // when not ok
  double score = 0.0;      // sum of best val losses
  RunResult result;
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

struct SearchOptions {
  std::string out;         // search directory: trials/<name>/, search.csv, best -> trial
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
// trial's run directory), removes the other trials' checkpoints unless keep_all.
SearchSummary run_search(const SearchSpace& space, const TrainOptions& base,
                         const SearchOptions& options, const TrialRunner& runner);

}  // namespace fingertrack
