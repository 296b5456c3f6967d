// fingertrack evaluate: the model, the baselines and the reference models through seeded
// occlusion scenarios on a dataset split; writes report.json, CSV tables, figures, report.md.
#include <memory>
#include <sstream>

#include "commands.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/strings.h"
#include "fingertrack/core/units.h"
#include "fingertrack/eval/evaluate.h"
#include "fingertrack/learn/export.h"
#include "fingertrack/view/page.h"
#include "tracker_options_cli.h"

namespace fingertrack::cli {

namespace {

void run(eval::EvaluateOptions o, bool no_reference) {
  if (no_reference) o.reference_dir.clear();
  // --scenario a,b and repeated --scenario both work.
  std::vector<std::string> split;
  for (const auto& s : o.scenarios) {
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
      if (!item.empty()) split.push_back(item);
  }
  o.scenarios = split;
  if (o.view) view::check_page_assets();  // before the work, not after it
  const eval::EvaluationSummary s = eval::run_evaluation(o);
  core::log_info("evaluate: ", s.sessions.size(), " sessions, ", s.frames, " frames (", s.complete_frames,
           " complete), scenarios ", core::join(s.scenarios), ", ", s.results.size(), " runs in ",
           int(s.seconds * 10) / 10.0, " s");
  // The tracker rows of --model and of every --compare model ("gru (gru, tracker)"), on every
  // dataset.
  for (const auto& r : s.results) {
    if (r.model == 0) continue;
    std::ostringstream line;
    line << "  " << r.scenario << (r.dataset == 0 ? "" : " on " + s.datasets[size_t(r.dataset)].name)
         << (r.model == 1 ? "" : ", " + r.method) << ": ";
    if (r.has_markers && r.occluded.count() > 0)
      line << "hidden markers RMSE " << r.occluded.euclidean(core::kCmPerM).rmse << " cm";
    if (r.joints && r.joints->count() > 0)
      line << (r.occluded.count() > 0 ? ", " : "") << "joints RMSE "
           << r.joints->breakdown().overall.rmse << " deg";
    core::log_info(line.str());
  }
  for (const auto& n : s.notes) core::log_info("  note: ", n);
  core::log_info("evaluate: report in ", o.out_dir, "/report.md");
}

}  // namespace

void add_evaluate_command(CLI::App& app) {
  auto opt = std::make_shared<eval::EvaluateOptions>();
  auto no_reference = std::make_shared<bool>(false);
  opt->reference_dir = eval::default_reference_dir();
  CLI::App* c = app.add_subcommand(
      "evaluate",
      "Evaluate a model against baselines under occlusion scenarios; writes a report");
  c->add_option("--model", opt->model,
                "Training run directory, exported model .pt, or a folder with the reference "
                "marker_model.bin / joint_model.bin / hand.csv")
      ->required();
  c->add_option("--compare", opt->compare,
                "More models (run directory or .pt, same layout) scored side by side, e.g. a "
                "recurrent marker predictor beside a per-frame one; repeat for several");
  c->add_option("--dataset", opt->dataset, "Dataset manifest (file or folder): the in-distribution data")->required();
  c->add_option("--shifted", opt->shifted,
                "Datasets of unfamiliar motion (same layout; e.g. data/shift-*), scored on the same split "
                "by the same methods: the report adds rows in distribution vs shifted (each set, pooled)");
  c->add_option("--out", opt->out_dir, "Report folder (new or empty)")->required();
  c->add_option("--scenario", opt->scenarios,
                "Occlusion scenario(s), repeat or comma-separate; default: " +
                    core::join(eval::default_scenarios()) +
                    ". Valid: " + core::join(occlusion::scenario_names()));
  c->add_option("--seed", opt->seed, "Seed of the occlusion masks")->check(non_negative_integer())->capture_default_str();
  c->add_option("--split", opt->split, "Split to evaluate: train | val | test")
      ->capture_default_str();
  c->add_option("--angles", opt->angles, "Joint truth: auto | truth | fused")->capture_default_str();
  c->add_option("--reference", opt->reference_dir,
                "Folder with the reference's pretrained .bin models (external row)")
      ->capture_default_str();
  c->add_flag("--no-reference", *no_reference, "Do not evaluate the reference models");
  c->add_option("--threads", opt->threads, "Methods evaluated in parallel")->capture_default_str();
  c->add_option("--ma-window", opt->ma_window, "Moving-average baseline window (frames)")
      ->capture_default_str();
  c->add_option("--min-visible", opt->scenario.min_visible,
                "Alignment-capable markers every scenario keeps visible")
      ->capture_default_str();
  c->add_option("--mean-visible-s", opt->scenario.temporal_mean_visible_s,
                "Temporal scenarios: mean visible gap between occlusions of a marker (s)")
      ->capture_default_str();
  c->add_option("--recorded-shifts", opt->recorded_shifts,
                "Scenario recorded: replays of each session, each with its own time shift, pooled; "
                "0 = enough for 10000 hidden samples, at most 64 (a short take may have one long gap)")
      ->capture_default_str();
  c->add_flag("!--no-ik", opt->ik, "Skip the markers-only IK joint baseline");
  c->add_flag("!--no-ik-calibration", opt->ik_calibrate,
              "Markers-only IK without the per-session subject calibration");
  c->add_flag("!--no-figures", opt->figures, "Do not draw the PNG figures");
  c->add_option("--plot-script", opt->plot_script, "Plotting script (default: scripts/plot_report.py)");
  c->add_option("--python", opt->python, "Python interpreter for the figures")->capture_default_str();
  c->add_flag("--force", opt->force, "Write into an existing non-empty report folder");
  c->add_flag("--view", opt->view, "Also write view.html: the worst windows of each scenario in 3D (fingertrack view)");
  add_tracker_options(c, &opt->tracker);
  c->callback([opt, no_reference] {
    eval::EvaluateOptions o = *opt;
    o.load_model = learn::load_model_path;  // --model / --compare may be training run folders
    o.quiet = core::log_level() > core::LogLevel::kInfo;
    run(o, *no_reference);
  });
}

}  // namespace fingertrack::cli
