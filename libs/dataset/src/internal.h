#pragma once
// Pieces shared by build, merge, verify and split (not installed).
#include <cmath>
#include <cstdint>
#include <functional>
#include <string>

#include "fingertrack/dataset/recipe.h"

namespace fingertrack::dataset::detail {

// What made one take's session: DIR/.build/takes/<take>.toml.
struct TakeState {
  std::string take, key, subject, split;
  std::string session;        // relative to the dataset folder: "sessions/<take>.h5"
  std::string session_hash;   // file_hash of the written session
  std::string source;         // marker (or session) file it came from, as resolved
  std::string source_hash;
  double range_begin_s = kNaN, range_end_s = kNaN;  // frames taken, on the source's clock
  int64_t frames = 0, valid_frames = 0;
  double seconds = 0.0;       // import + fusion wall time
};

std::string state_dir(const std::string& out_dir);
std::string state_path(const std::string& out_dir, const std::string& take);
std::string session_rel(const std::string& take);
bool read_state(const std::string& path, TakeState* state);  // false when absent
TakeState load_state(const std::string& path);               // InputError when unreadable
void write_state(const std::string& path, const TakeState& state);

// Runs fn(i) for i in [0, n) on up to `jobs` threads (0 = all cores); rethrows the first
// error after all workers stopped.
void parallel_for(int n, int jobs, const std::function<void(int)>& fn);

}  // namespace fingertrack::dataset::detail
