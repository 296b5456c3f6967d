#pragma once
// A simulated dataset: plan the sessions of every split from DatasetOptions, simulate them
// (in parallel; each session's randomness comes from (seed, session index) only), write
// DIR/<session>.h5 and DIR/manifest.toml, and summarise what came out.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/io/session_stats.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/simulator.h"

namespace fingertrack::sim {

// Sessions of all splits (train, val, test; subjects in listed order). A subject's
// minutes are its split's minutes divided by the split's subject count, spread over
// max(min_sessions_per_subject, ceil(minutes / session_minutes)) equal sessions.
std::vector<SessionPlan> plan_dataset(const SimOptions& options);
// Sets train minutes to `train_minutes` and scales val / test minutes by the same factor.
void scale_dataset(SimOptions* options, double train_minutes);

struct SimRunOptions {
  std::string out_dir;
  bool force = false;          // accept an output folder holding files
  int jobs = 0;                // worker threads; 0 = all cores
  bool progress = true;
  std::string created_by = "fingertrack";
  std::string manifest_name = "simulated";
};

struct SplitSummary {
  std::string split;
  int sessions = 0;
  int subjects = 0;
  int64_t frames = 0;
  double duration_s = 0.0;
};

struct SimSummary {
  std::string out_dir, manifest_path;
  std::vector<SplitSummary> splits;  // train, val, test (those with sessions)
  int sessions = 0;
  int64_t frames = 0;
  double duration_s = 0.0;
  std::vector<io::MarkerMissing> markers;  // over all sessions
  io::DurationSummary durations;           // occlusion durations over all sessions
  std::vector<int64_t> occluded_at_once;
  uint64_t bytes_on_disk = 0;
  double wall_s = 0.0;                 // whole run, including writing
  double frame_loop_cpu_s = 0.0;       // summed CPU time of the frame loops
  int jobs = 1;
  double frames_per_s_per_core() const { return frame_loop_cpu_s > 0 ? frames / frame_loop_cpu_s : 0; }
  double frames_per_s_wall() const { return wall_s > 0 ? frames / wall_s : 0; }
};

// Throws InputError for a refused output folder or bad options; rethrows the first
// error of any worker after all have stopped.
SimSummary run_simulation(const SimOptions& options, const SimRunOptions& run);
// Multi-line human-readable summary (what `fingertrack simulate` prints).
std::string format_summary(const SimSummary& summary);

}  // namespace fingertrack::sim
