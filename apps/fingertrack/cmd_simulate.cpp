// fingertrack simulate: a simulated dataset (sessions + manifest) from a scenario config.
#include <cstdio>
#include <limits>
#include <string>

#include "commands.h"
#include "fingertrack/core/data_files.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"
#include "fingertrack/sim/dataset.h"
#include "fingertrack/sim/options.h"

namespace fingertrack::cli {
namespace {

struct SimulateCommand {
  std::string config = core::data_file("configs/sim/default.toml");
  std::string out;
  double minutes = std::numeric_limits<double>::quiet_NaN();  // unset: the config's train minutes
  int64_t seed = 0;
  CLI::Option* minutes_opt = nullptr;  // given on the command line (else the config's value)
  CLI::Option* seed_opt = nullptr;
  bool force = false;
  int jobs = 0;            // 0: all cores

  void run() const {
    sim::SimOptions options = sim::load_sim_options(config);
    if (minutes_opt->count() > 0) sim::scale_dataset(&options, minutes);
    if (seed_opt->count() > 0) {
      FT_CHECK_INPUT(seed >= 0, "--seed", "must be >= 0, not ", seed);
      options.seed = uint64_t(seed);
    }
    FT_CHECK_INPUT(jobs >= 0, "--jobs", "must be >= 0 (0 = all cores), not ", jobs);
    options.validate();
    sim::SimRunOptions run;
    run.out_dir = out;
    run.force = force;
    run.jobs = jobs;
    run.progress = core::log_level() <= core::LogLevel::kInfo;
    run.created_by = "fingertrack " FT_VERSION;
    const sim::SimSummary summary = sim::run_simulation(options, run);
    if (core::log_level() <= core::LogLevel::kInfo) std::fputs(sim::format_summary(summary).c_str(), stdout);
  }
};

}  // namespace

void add_simulate_command(CLI::App& app) {
  auto cmd = std::make_shared<SimulateCommand>();
  CLI::App* sub = app.add_subcommand(
      "simulate", "Simulate a dataset: marker + glove sessions with truth, and a manifest");
  sub->add_option("--config", cmd->config, "Scenario config (TOML)")->capture_default_str();
  sub->add_option("--out", cmd->out, "Output folder (must be empty unless --force)")->required();
  cmd->minutes_opt = sub->add_option("--minutes", cmd->minutes,
                  "Training minutes (val / test scale in proportion); default: the config's");
  cmd->seed_opt = sub->add_option("--seed", cmd->seed, "Random seed; default: the config's");
  sub->add_flag("--force", cmd->force, "Write into a folder that already holds files");
  sub->add_option("--jobs", cmd->jobs, "Sessions simulated in parallel (0 = all cores)")
      ->capture_default_str();
  sub->callback([cmd] { cmd->run(); });
}

}  // namespace fingertrack::cli
