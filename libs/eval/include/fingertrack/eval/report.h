#pragma once
// The evaluation report: report.json (every figure with dataset, model, scenario and seed),
// CSV tables, PNG figures (scripts/plot_report.py) and report.md (the paper's numbers beside
// ours and the baselines').
//
//   report.json                 everything below, plus definitions and notes
//   markers.csv                 scenario, method, set (occluded|all|common), family (euclidean|
//                               per_coordinate), count, rmse_cm, mae_cm, median_cm, p95_cm, max_cm
//                               (common: the hidden samples every method of the scenario
//                               predicted; its `unpredicted` = the hidden samples outside it)
//   markers_per_marker.csv      hidden-marker errors per marker
//   joints.csv                  scenario, method, frames (all|occluded), group (overall|finger|
//                               joint|dof), name, count, rmse_deg, mae_deg, max_deg
//   time_since_occlusion.csv    hidden-marker error per 0.1 s bin of time since occlusion
//   cdf.csv                     error quantiles (0..1 step 0.01) per method: marker_cm, joint_deg
//   shift.csv                   with shifted sets: scenario, method, quantity (hidden_markers_cm|
//                               joints_deg), role (in_distribution|shifted|shifted_pooled), data,
//                               count, rmse, mae
//   figures/*.png, report.md
// Every table's rows carry their dataset; with shifted sets the tables hold every dataset's
// rows (the in-distribution one first), report.md's per-scenario tables the first dataset's.
#include <string>
#include <vector>

#include "fingertrack/eval/evaluate.h"

namespace fingertrack::eval {

// The paper's figures (Pavllo et al. 2018) quoted in the report.
struct PaperFigures {
  double joint_rmse_deg = 5.55, joint_mae_deg = 3.82;
  double marker_rmse_cm = 0.38, marker_mae_cm = 0.15;             // pessimistic 0-3 s
  double last_known_rmse_cm = 12.88, last_known_mae_cm = 7.07;    // same scenario
};

// One figure of the in-distribution vs shifted comparison.
struct ShiftRow {
  std::string scenario, method;
  std::string quantity;  // "hidden_markers_cm" (3D, hidden samples) | "joints_deg"
  std::string role;      // "in_distribution" | "shifted" | "shifted_pooled"
  std::string data;      // the dataset's name; "shifted, pooled" for the pool
  int64_t count = 0;     // samples (marker samples or angle values)
  double rmse = 0.0, mae = 0.0;
};
// Per scenario and method of the first dataset: its figures there, on each shifted set and
// pooled over them (every sample counted once). Empty without shifted sets.
std::vector<ShiftRow> shift_rows(const EvaluationSummary& s);

// Text of each file (exposed for tests).
std::string report_json(const EvaluationSummary& s);
std::string markers_csv(const EvaluationSummary& s);
std::string markers_per_marker_csv(const EvaluationSummary& s);
std::string joints_csv(const EvaluationSummary& s);
std::string time_since_occlusion_csv(const EvaluationSummary& s);
std::string cdf_csv(const EvaluationSummary& s);
std::string shift_csv(const EvaluationSummary& s);
// figures: PNG file names present under figures/ (linked from the markdown).
std::string report_markdown(const EvaluationSummary& s, const std::vector<std::string>& figures);

// Writes every file into out_dir (prepared by the caller) atomically; runs the plot script
// unless figures are off. Adds the written files (and a note when plotting failed) to *s.
void write_report(EvaluationSummary* s, const std::string& out_dir, bool figures,
                  const std::string& python, const std::string& plot_script);

}  // namespace fingertrack::eval
