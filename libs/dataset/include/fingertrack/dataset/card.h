#pragma once
// The dataset card: per split the sessions, frames, duration and subjects, occlusion
// statistics per marker (missing %, gap length p50 / p90 / max, how many markers are hidden
// at once) and angle coverage per degree of freedom (from the fused angles of valid frames,
// or the truth when a session has no fusion). Written as DIR/card.md, DIR/card.json and
// DIR/figures/*.png (scripts/plot_dataset.py; needs python3 + matplotlib, skipped with a
// note otherwise), and DIR/view.html (a sample of each split, linked from card.md).
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/io/manifest.h"

namespace fingertrack::dataset {

struct MarkerOcclusion {
  std::string name;
  double missing_percent = 0.0;
  int64_t gaps = 0;
  double gap_p50_s = 0.0, gap_p90_s = 0.0, gap_max_s = 0.0;
};

struct DofCoverage {
  std::string name;                       // "index1.x"
  double limit_lo_deg = 0.0, limit_hi_deg = 0.0;
  double min_deg = 0.0, p5_deg = 0.0, p50_deg = 0.0, p95_deg = 0.0, max_deg = 0.0;
  // Fraction of the limit range, cut in kCoverageBins equal bins, in which some frame lies.
  double coverage = 0.0;
};
constexpr int kCoverageBins = 20;

struct SplitCard {
  std::string split;                      // train | val | test
  int sessions = 0;
  int64_t frames = 0;
  double duration_s = 0.0;
  std::vector<std::string> subjects;      // sorted
  std::vector<MarkerOcclusion> markers;   // marker order of the sessions
  double missing_percent = 0.0;           // over all markers and frames
  std::vector<int64_t> hidden_at_once;    // [k] = frames with exactly k markers hidden
  std::string angle_source;               // "fused", "truth", "mixed" or "none"
  int64_t angle_frames = 0;               // frames the coverage counts
  std::vector<DofCoverage> dofs;
};

struct DatasetCard {
  std::string name;
  std::vector<SplitCard> splits;          // train, val, test (those with sessions)
  std::string to_json() const;
  std::string to_markdown(const std::vector<std::string>& figures) const;
};

// Reads every session of the manifest (markers, truth, fused).
DatasetCard compute_card(const io::Manifest& manifest);

struct CardOptions {
  bool figures = true;
  std::string python = "/usr/bin/python3";
  std::string plot_script;                // "" = scripts/plot_dataset.py of the data files (core/data_files.h)
  bool view = true;                       // DIR/view.html, a sample of each split in 3D (view/dataset_view.h)
};

struct CardFiles {
  std::vector<std::string> files;         // relative to the folder
  std::string note;                       // why figures are missing, or ""
};

CardFiles write_card(const std::string& dir, const DatasetCard& card, const CardOptions& options = {});
// compute_card + write_card for the dataset folder `dir` (its manifest.toml).
CardFiles make_card(const std::string& dir, const CardOptions& options = {});

}  // namespace fingertrack::dataset
