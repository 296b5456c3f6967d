#pragma once
// The evaluation report: report.json (every figure with dataset, model, scenario and seed),
// CSV tables, PNG figures (scripts/plot_report.py) and report.md (the paper's numbers beside
// ours and the baselines').
//
//   report.json                 everything below, plus definitions and notes
//   markers.csv                 scenario, method, set (occluded|all), family (euclidean|
//                               per_coordinate), count, rmse_cm, mae_cm, median_cm, p95_cm, max_cm
//   markers_per_marker.csv      hidden-marker errors per marker
//   joints.csv                  scenario, method, frames (all|occluded), group (overall|finger|
//                               joint|dof), name, count, rmse_deg, mae_deg, max_deg
//   time_since_occlusion.csv    hidden-marker error per 0.1 s bin of time since occlusion
//   cdf.csv                     error quantiles (0..1 step 0.01) per method: marker_cm, joint_deg
//   figures/*.png, report.md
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

// Text of each file (exposed for tests).
std::string report_json(const EvaluationSummary& s);
std::string markers_csv(const EvaluationSummary& s);
std::string markers_per_marker_csv(const EvaluationSummary& s);
std::string joints_csv(const EvaluationSummary& s);
std::string time_since_occlusion_csv(const EvaluationSummary& s);
std::string cdf_csv(const EvaluationSummary& s);
// figures: PNG file names present under figures/ (linked from the markdown).
std::string report_markdown(const EvaluationSummary& s, const std::vector<std::string>& figures);

// Writes every file into out_dir (prepared by the caller) atomically; runs the plot script
// unless figures are off. Adds the written files (and a note when plotting failed) to *s.
void write_report(EvaluationSummary* s, const std::string& out_dir, bool figures,
                  const std::string& python, const std::string& plot_script);

}  // namespace fingertrack::eval
