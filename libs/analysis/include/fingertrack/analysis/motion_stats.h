#pragma once
// Realism report of finger motion (`fingertrack motion stats A [B]`): what the joint
// angles of a source look like (per-DoF distributions, DoF correlations, velocity spectra,
// pose-space coverage) and, for two sources, a distance per item. A source is a session
// file (truth or fused angles), a motion file (io/motion_file.h), a dataset folder (its
// manifest's sessions, or the .h5 session files in it), or clips built in code. Angles in radians; the report converts
// to degrees.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::analysis {

// A contiguous run of frames (T x J row-major, radians) at one rate.
struct AngleClip {
  std::string name;  // "S1_01.h5" or "S1_01.h5[120:800]" for a valid run of a fused session
  double fps = 60.0;
  int64_t num_frames = 0;
  std::vector<float> angles;
};

struct MotionSource {
  std::string path;                      // as given
  std::string angles;                    // "truth" / "fused" (sessions), "motion" (motion file)
  std::vector<std::string> joint_names;  // shared by all clips
  std::vector<AngleClip> clips;
  int64_t num_frames() const;
  double duration_s() const;
};

struct MotionStatsOptions {
  std::string angles = "auto";   // sessions: "truth", "fused" or "auto" (truth if present)
  std::string split = "all";     // dataset folders: "train", "val", "test" or "all"
  double max_minutes = 60.0;     // sources longer than this keep an even spread of clips
  int min_clip_frames = 32;      // shorter valid runs of fused sessions are left out
  double coverage_deg = 10.0;    // a pose is covered when another is within this RMS
  int coverage_samples = 2000;   // poses compared per direction (even subsample)
  // Throws InputError("motion stats", "field = value: rule").
  void validate() const;
};

// Reads a source; InputError names the file and what is wrong (no angles of the asked
// kind, joint names that differ between sessions, no frame left).
MotionSource load_motion_source(const std::string& path, const MotionStatsOptions& options);

// Velocity spectrum bands (Hz): [0, 0.5), [0.5, 1), [1, 2), [2, 4), [4, 8), [8, fps/2].
inline constexpr int kSpectrumBands = 6;
const double* spectrum_band_edges_hz();  // kSpectrumBands + 1 edges (last: +inf)

struct DofStats {
  std::string name;
  double mean = 0, std = 0, min = 0, max = 0;  // radians
  double p05 = 0, p50 = 0, p95 = 0;
  double speed_rms = 0;                         // rad/s
  double spectrum[kSpectrumBands] = {};         // share of velocity power per band (sums to 1)
  double spectrum_centroid_hz = 0;
  std::vector<float> quantiles;                 // 101 values, 0 %, 1 %, ... 100 % (radians)
  std::vector<float> speed_quantiles;           // the same of the speed |d angle / dt| (rad/s)
};

struct NamedCorrelation {
  std::string group;  // "PIP-PIP", "PIP-DIP", "MCP-PIP", "thumb"
  std::string a, b;   // DoF names
  double r = 0.0;
};

struct MotionStats {
  std::string source, angles;
  int64_t frames = 0;
  double duration_s = 0.0;
  int clips = 0;
  std::vector<std::string> joint_names;
  std::vector<DofStats> dofs;
  Eigen::MatrixXd correlation;               // J x J Pearson over frames (0 for constant DoFs)
  std::vector<NamedCorrelation> pairs;       // the ones hand physiology cares about
  std::vector<double> pca_explained;         // cumulative variance share of the first PCs
  int pcs_for_90 = 0;                        // components for 90 % of the pose variance
  std::vector<float> sample;                 // coverage_samples x J poses (even subsample)
};

MotionStats motion_stats(const MotionSource& source, const MotionStatsOptions& options);

struct DofDistance {
  std::string name;
  double w1_deg = 0;          // Wasserstein-1 between the two angle distributions
  double speed_w1_deg_s = 0;  // Wasserstein-1 between the speed distributions (from quantiles)
  double spectrum_tv = 0;     // total variation between the band shares, in [0, 1]
  double mean_diff_deg = 0, std_ratio = 0;   // B - A, B / A
};

struct MotionComparison {
  std::vector<std::string> joint_names;   // compared (in both)
  std::vector<std::string> only_a, only_b;
  std::vector<DofDistance> dofs;
  double w1_mean_deg = 0, w1_max_deg = 0;
  double spectrum_tv_mean = 0;
  double correlation_fro = 0;   // Frobenius norm of corr(B) - corr(A) over the compared DoFs
  double correlation_cmd = 0;   // correlation matrix distance 1 - tr(AB) / (|A| |B|), in [0, 1]
  struct Pair {
    NamedCorrelation a;
    double r_b = 0.0;
  };
  std::vector<Pair> pairs;
  double pca90_a = 0, pca90_b = 0;
  // Share of A's poses with a pose of B within coverage_deg RMS over the compared DoFs
  // (how much of A the source B covers), and the reverse.
  double coverage_a_by_b = 0, coverage_b_by_a = 0;
};

// InputError when the two sources share no DoF name.
MotionComparison compare_motion(const MotionStats& a, const MotionStats& b,
                                const MotionStatsOptions& options);

struct MotionStatsReport {
  std::vector<MotionStats> stats;          // 1 or 2
  bool compared = false;
  MotionComparison comparison;
  std::vector<std::string> files;          // written, relative to out_dir
  std::vector<std::string> notes;          // e.g. figures not drawn and why
};

struct MotionStatsRun {
  std::vector<std::string> inputs;   // 1 or 2 sources
  std::string out_dir;               // empty: nothing written
  bool force = false;
  bool figures = true;
  std::string python = "/usr/bin/python3";
  std::string plot_script;           // empty: scripts/plot_motion_stats.py of the data files (core/data_files.h)
  MotionStatsOptions options;
};

// Loads, computes, compares and (with out_dir) writes stats.json, dofs.csv,
// correlation_<k>.csv, and figures/ through the plot script (fails soft: a note).
MotionStatsReport run_motion_stats(const MotionStatsRun& run);
std::string format_motion_stats(const MotionStatsReport& report);
std::string motion_stats_json(const MotionStatsReport& report);

}  // namespace fingertrack::analysis
