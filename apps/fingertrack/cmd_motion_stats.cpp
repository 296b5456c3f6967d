// fingertrack motion stats A [B]: realism report of finger motion (distributions,
// correlations, velocity spectra, pose coverage) and, for two sources, distances per item.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands.h"
#include "fingertrack/analysis/motion_stats.h"
#include "fingertrack/core/log.h"

namespace fingertrack::cli {

void add_motion_stats_command(CLI::App& app) {
  auto run = std::make_shared<analysis::MotionStatsRun>();
  CLI::App* sub = motion_command(app).add_subcommand(
      "stats", "Motion statistics of one source, or of two with a distance per item (B vs A)");
  sub->add_option("sources", run->inputs,
                  "A [B]: session or motion files (.h5), or dataset folders (manifest.toml or .h5 sessions)")
      ->required()
      ->expected(1, 2);
  sub->add_option("--out", run->out_dir, "Folder for stats.json, CSV tables and figures/ (optional)");
  sub->add_flag("--force", run->force, "Write into a folder that already holds files");
  sub->add_option("--angles", run->options.angles, "Session angles: auto (truth if present), truth, fused")
      ->capture_default_str();
  sub->add_option("--split", run->options.split, "Dataset folders: all, train, val or test")
      ->capture_default_str();
  sub->add_option("--max-minutes", run->options.max_minutes,
                  "Longer sources keep this many minutes, evenly spread")
      ->capture_default_str();
  sub->add_option("--coverage-deg", run->options.coverage_deg,
                  "A pose is covered when the other source has one within this RMS")
      ->capture_default_str();
  sub->add_flag("!--no-figures", run->figures, "Do not draw figures");
  sub->add_option("--python", run->python, "Interpreter with matplotlib for the figures")
      ->capture_default_str();
  sub->callback([run] {
    const analysis::MotionStatsReport report = analysis::run_motion_stats(*run);
    if (core::log_level() <= core::LogLevel::kInfo) std::fputs(analysis::format_motion_stats(report).c_str(), stdout);
  });
}

}  // namespace fingertrack::cli
