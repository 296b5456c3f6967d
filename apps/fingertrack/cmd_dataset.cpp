// fingertrack dataset: datasets from recipes (datasets/<name>/dataset.toml).
//   dataset build RECIPE --out DIR [--jobs N] [--shard K/N]   import, calibrate per subject, fuse
//   dataset merge RECIPE --out DIR SHARD_DIR...                 gather a sharded build
//   dataset verify DIR                                          schema, hashes, leakage, card
//   dataset card DIR                                            (re)write card.md / card.json / figures
//   dataset split DIR --by subject|session|kfold|time ... --out FILE  another manifest of the sessions
#include <cstdio>
#include <string>
#include <vector>

#include "commands.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/dataset/build.h"
#include "fingertrack/dataset/card.h"
#include "fingertrack/dataset/verify.h"

namespace fingertrack::cli {
namespace {

void parse_shard(const std::string& text, dataset::BuildOptions* o) {
  if (text.empty()) return;
  int k = 0, n = 0;
  char tail = 0;
  FT_CHECK_INPUT(std::sscanf(text.c_str(), "%d/%d%c", &k, &n, &tail) == 2, "--shard", "expected K/N (e.g. 2/8), not '", text, "'");
  o->shard_index = k;
  o->shard_count = n;
}

void print(const std::string& text) {
  if (core::log_level() <= core::LogLevel::kInfo) std::fputs(text.c_str(), stdout);
}

struct DatasetCommand {
  std::string recipe, out, shard, dir, split_out;
  std::vector<std::string> shards;
  int jobs = 0;
  bool no_card = false;
  dataset::SplitOptions split;

  dataset::BuildOptions build_options() const {
    dataset::BuildOptions o;
    o.out_dir = out;
    o.jobs = jobs;
    o.card = !no_card;
    o.progress = core::log_level() <= core::LogLevel::kInfo;
    o.created_by = "fingertrack " FT_VERSION;
    parse_shard(shard, &o);
    o.validate();
    return o;
  }
};

}  // namespace

void add_dataset_command(CLI::App& app) {
  auto cmd = std::make_shared<DatasetCommand>();
  CLI::App* ds = app.add_subcommand("dataset", "Datasets from recipes: build, merge, verify, card, split");
  ds->require_subcommand(1);

  CLI::App* build = ds->add_subcommand(
      "build", "Build a dataset from a recipe: import every take, calibrate per subject, fuse; sessions + manifest + card. "
               "Incremental (unchanged takes are skipped) and resumable");
  build->add_option("recipe", cmd->recipe, "Recipe: datasets/<name>/dataset.toml or its folder")->required();
  build->add_option("--out", cmd->out, "Dataset folder (new, empty, or a previous build of it)")->required();
  build->add_option("--jobs", cmd->jobs, "Worker threads (0 = all cores)")->capture_default_str();
  build->add_option("--shard", cmd->shard, "K/N: build only takes i with i % N == K-1 (a job array); then `dataset merge`");
  build->add_flag("--no-card", cmd->no_card, "Skip the dataset card");
  build->callback([cmd] {
    const dataset::BuildOptions o = cmd->build_options();
    print(dataset::build_dataset(dataset::read_recipe(cmd->recipe), o).to_text());
  });

  CLI::App* merge = ds->add_subcommand("merge", "Gather the shards of a sharded build into --out; writes manifest + card");
  merge->add_option("recipe", cmd->recipe, "The recipe the shards were built from")->required();
  merge->add_option("shards", cmd->shards, "Shard output folders (may include --out itself)")->required();
  merge->add_option("--out", cmd->out, "Merged dataset folder")->required();
  merge->add_flag("--no-card", cmd->no_card, "Skip the dataset card");
  merge->callback([cmd] {
    const dataset::BuildOptions o = cmd->build_options();
    print(dataset::merge_dataset(dataset::read_recipe(cmd->recipe), cmd->shards, o).to_text());
  });

  CLI::App* verify = ds->add_subcommand("verify", "Re-check a dataset: schema, content hashes, leakage, card");
  verify->add_option("dir", cmd->dir, "Dataset folder or manifest file")->required();
  verify->callback([cmd] {
    const dataset::VerifyReport r = dataset::verify_dataset(cmd->dir);
    print(r.to_text());
    FT_CHECK_INPUT(r.ok(), cmd->dir, r.problems.size(), " problem(s); first: ", r.problems.front());
  });

  CLI::App* card = ds->add_subcommand("card", "Write the dataset card: card.md, card.json, figures/*.png");
  card->alias("stats");
  card->add_option("dir", cmd->dir, "Dataset folder")->required();
  card->callback([cmd] {
    const dataset::CardFiles f = dataset::make_card(cmd->dir);
    for (const std::string& x : f.files) print("  " + cmd->dir + "/" + x + "\n");
  });

  CLI::App* split = ds->add_subcommand(
      "split", "Write another manifest of a dataset's sessions: by subject, by session, k-fold or by time range within "
               "every take, leak-checked");
  split->add_option("dir", cmd->dir, "Dataset folder")->required();
  split->add_option("--by", cmd->split.by,
                    "subject | session | kfold | time (every take cut at fractions of its duration: "
                    "--val-range / --test-range; train is the rest; entries get start_s / end_s in seconds)")
      ->capture_default_str();
  split->add_option("--val-range", cmd->split.val_range,
                    "--by time: BEGIN:END fractions of each take for val, e.g. 0.6:0.7 (optional)");
  split->add_option("--test-range", cmd->split.test_range,
                    "--by time: BEGIN:END fractions of each take for test, e.g. 0.7:1.0; may not overlap --val-range");
  split->add_option("--gap-s", cmd->split.gap_s,
                    "--by time: seconds at each boundary between pieces that go to no split (taken from the "
                    "piece of lower rank: train < val < test), so no test frame neighbours a train frame")
      ->capture_default_str();
  split->add_option("--val", cmd->split.val, "Subjects (--by subject) or sessions (--by session) of val")->delimiter(',');
  split->add_option("--test", cmd->split.test, "Subjects or sessions of test")->delimiter(',');
  split->add_option("--folds", cmd->split.folds, "kfold: number of folds");
  split->add_option("--fold", cmd->split.fold, "kfold: which fold is test (1..K; the next one is val when K >= 3)");
  split->add_option("--group", cmd->split.group, "kfold: a fold holds whole subjects or sessions")->capture_default_str();
  split->add_flag("--allow-subject-overlap", cmd->split.allow_subject_overlap, "Allow a subject in train and test (also allowed when the dataset's manifest says allow_subject_overlap = true)");
  split->add_option("--out", cmd->split.out, "Manifest file to write (e.g. DIR/fold1.toml)")->required();
  split->add_flag("--force", cmd->split.force, "Replace an existing --out");
  split->callback([cmd] { print(dataset::split_dataset(cmd->dir, cmd->split).to_text()); });
}

}  // namespace fingertrack::cli
