// fingertrack train: the marker and joint predictors from a dataset manifest, into a run
// directory; --resume continues a run; --search runs a hyperparameter search.
#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/learn/search.h"
#include "fingertrack/learn/train_options.h"
#include "fingertrack/learn/train_run.h"

namespace fingertrack::cli {
namespace {

struct TrainCommand {
  std::string dataset;
  std::string model = "both";
  std::string config;  // empty: configs/train/reference.toml
  std::string out;
  std::string resume;
  std::string init;      // config key fine_tune.init
  std::string search;
  int threads = 0;       // 0: the config's
  int max_epochs = 0;    // 0: the config's
  int64_t seed = -1;     // < 0: the config's
  std::vector<std::string> sets;
  int jobs = 0;          // search: 0 = cores / threads
  bool keep_all = false;
  bool force = false;
  bool show_config = false;

  // The command-line flags as option keys: the same table the config file goes through.
  std::vector<std::string> overrides() const {
    std::vector<std::string> o;
    if (threads > 0) o.push_back("threads=" + std::to_string(threads));
    if (max_epochs > 0) o.push_back("trainer.max_epochs=" + std::to_string(max_epochs));
    if (seed >= 0) o.push_back("seed=" + std::to_string(seed));
    if (core::log_level() > core::LogLevel::kInfo) o.push_back("output.progress=false");
    if (!init.empty()) {  // as a TOML string, before the --set values that depend on it
      std::string q;
      for (char c : init) q += (c == '"' || c == '\\') ? std::string("\\") + c : std::string(1, c);
      o.push_back("fine_tune.init=\"" + q + "\"");
    }
    o.insert(o.end(), sets.begin(), sets.end());
    return o;
  }

  learn::TrainOptions options() const {
    return learn::resolve_train_options(config, overrides());
  }

  void run() const {
    const bool quiet = core::log_level() > core::LogLevel::kInfo;
    if (show_config) {
      std::fputs(learn::to_toml(options()).c_str(), stdout);
      return;
    }
    if (!resume.empty()) {
      FT_CHECK_INPUT(search.empty(), "--resume", "cannot be combined with --search");
      FT_CHECK_INPUT(init.empty(), "--resume", "a resumed run keeps its own --init; drop --init");
      FT_CHECK_INPUT(config.empty(), "--resume", "a resumed run uses its own config.toml; drop --config");
      learn::TrainRequest r;
      r.resume = resume;
      r.dataset = dataset;
      r.resume_overrides = overrides();
      const learn::TrainRunSummary s = learn::run_training(r);
      if (!quiet) std::fputs(s.report().c_str(), stdout);
      return;
    }
    FT_CHECK_INPUT(!dataset.empty(), "train", "--dataset is required (a manifest or its folder)");
    FT_CHECK_INPUT(!out.empty(), "train", "--out is required (the run directory)");
    learn::parse_model_selection(model, "--model");
    const learn::TrainOptions o = options();
    if (!search.empty()) {
      const learn::SearchSpace space = learn::load_search_space(search);
      learn::SearchOptions so;
      so.out = out;
      so.dataset = dataset;
      so.force = force;
      so.keep_all = keep_all;
      so.progress = !quiet;
      const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
      FT_CHECK_INPUT(jobs >= 0, "--jobs", "must be >= 0 (0 = cores / threads), not ", jobs);
      so.jobs = jobs > 0 ? jobs : std::max(1, cores / o.threads);
      const learn::SearchSummary s = learn::run_search(space, o, so, learn::subprocess_trial_runner(dataset, model, out));
      if (!quiet) {
        std::fputs(s.table().c_str(), stdout);
        std::printf("ranked table: %s/search.csv; best run: %s\n", out.c_str(),
                    s.best_dir.empty() ? "(none: every trial failed)" : s.best_dir.c_str());
      }
      FT_CHECK_INPUT(!s.best_dir.empty(), out, "every trial of the search failed (see search.csv)");
      return;
    }
    learn::TrainRequest r;
    r.dataset = dataset;
    r.models = model;
    r.out = out;
    r.options = o;
    r.force = force;
    r.created_by = "fingertrack " FT_VERSION " train";
    const learn::TrainRunSummary s = learn::run_training(r);
    if (!quiet) std::fputs(s.report().c_str(), stdout);
  }
};

}  // namespace

void add_train_command(CLI::App& app) {
  auto cmd = std::make_shared<TrainCommand>();
  CLI::App* sub = app.add_subcommand(
      "train", "Train the marker predictor and / or joint predictor on a dataset manifest");
  sub->add_option("--dataset", cmd->dataset, "Dataset manifest (or the folder holding manifest.toml)");
  sub->add_option("--model", cmd->model, "marker, joint or both")->capture_default_str();
  sub->add_option("--config", cmd->config,
                  "Training config (TOML); default: configs/train/reference.toml");
  sub->add_option("--out", cmd->out, "Run directory to create (or search directory)");
  sub->add_option("--resume", cmd->resume, "Continue the run in this directory");
  sub->add_option("--init", cmd->init,
                  "Fine-tune: start from this run's best weights and normalization (same layout "
                  "and networks; config keys fine_tune.*)");
  // Range-checked here: 0 is also "not given" (the config's value) in overrides().
  sub->add_option("--threads", cmd->threads, "Torch threads (config key threads)")->check(CLI::Range(1, 256));
  sub->add_option("--max-epochs", cmd->max_epochs, "Epoch limit (config key trainer.max_epochs)")
      ->check(CLI::Range(1, 1000000));
  sub->add_option("--seed", cmd->seed, "Random seed (config key seed)")->check(non_negative_integer());
  sub->add_option("--set", cmd->sets,
                  "Override a config key: --set trainer.lr=3e-4 (repeatable; keys as in "
                  "configs/train/reference.toml)");
  sub->add_option("--search", cmd->search, "Hyperparameter search space (TOML); --out is the search directory");
  sub->add_option("--jobs", cmd->jobs, "Search: trials at the same time (0 = cores / threads)");
  sub->add_flag("--keep-all", cmd->keep_all, "Search: keep every trial's checkpoints");
  sub->add_flag("--force", cmd->force, "Write into an output directory that holds files");
  sub->add_flag("--show-config", cmd->show_config, "Print the resolved config and exit");
  sub->callback([cmd] { cmd->run(); });
}

}  // namespace fingertrack::cli
