#pragma once
// The steps of `dataset build` and `dataset merge` (not installed): the output folder
// (out_dir.cpp), a take's loading (take.cpp), a simulated recipe's takes (simulated.cpp),
// the incremental plan (plan.cpp), the per-subject calibration (calibrate.cpp) and the
// manifest at the end (finalize.cpp). The drivers are build.cpp and merge.cpp.
#include <chrono>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "fingertrack/dataset/build.h"
#include "fingertrack/dataset/recipe.h"
#include "fingertrack/fusion/calibration.h"
#include "fingertrack/fusion/fuse.h"
#include "fingertrack/fusion/import.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"
#include "internal.h"

namespace fingertrack::dataset::detail {

inline constexpr const char* kKeyVersion = "dataset-build-1";

inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// Creates the folder (and .build) and records which recipe owns it.
void claim_out_dir(const std::string& dir, const std::string& name);
// The output folder: new, empty, or a previous build of the same recipe (it holds .build).
void check_out_dir(const std::string& dir, const std::string& name);
// Removes what a previous build wrote for takes the recipe no longer has.
void remove_stale(const std::string& out_dir, const std::set<std::string>& names);

// One take of a build: its recipe entry and keys (plan), what loading it made (load_take).
struct Work {
  TakeSpec spec;
  std::string key, input_key;
  bool mine = false, todo = false;
  bool source = false;  // its frames calibrate its subject (always with "subject")
  // Filled when loaded.
  std::unique_ptr<hand::HandModel> model;
  io::Session session;
  std::unique_ptr<fusion::ImportResult> imported;  // a recorded take's import (its session moved out)
  fusion::FusionInput input;
  fusion::FusionSummary summary;
  fusion::CalibrationResult calibration;
  TakeState state;
  double seconds = 0.0;
  bool loaded = false;
};

// Reads or imports the take's session and prepares its fusion input (the glove offset
// estimated once, by the import); InputError naming the recipe entry.
void load_take(const Recipe& recipe, const BuildOptions& bo, Work* w);

// Takes of a simulated recipe: the simulator's sessions under DIR/raw (simulated again
// only when the scenario, its minutes or seed changed).
std::vector<TakeSpec> simulated_takes(const Recipe& recipe, const BuildOptions& bo, Recipe* with_subjects);

// Keys of every take (input key, then the subject's calibration folded in: the keys of the
// takes whose frames calibrate it).
std::vector<std::unique_ptr<Work>> plan(const Recipe& recipe, const std::vector<TakeSpec>& takes, const BuildOptions& bo);
// The take's state file holds `key` and its session and summary exist.
bool up_to_date(const std::string& out_dir, const std::string& take, const std::string& key, TakeState* st);

// One calibration: the takes whose frames it is solved on, and the takes it is applied to
// besides them ("subject-train": a subject's val and test takes).
struct CalibrationGroup {
  std::vector<Work*> sources, applied;
};

// One group per subject with something to do (or per take), its layout checked; with
// calibration = "subject", a warning when it pools train and held-out takes.
std::vector<CalibrationGroup> calibration_groups(const Recipe& recipe, const std::vector<Work*>& load,
                                                 const std::set<std::string>& todo_subjects);
// Solves one group's calibration into its takes; returns the seconds it took.
double calibrate_group(const Recipe& recipe, const CalibrationGroup& g);

// The folder's manifest is the one the recipe's takes make.
bool manifest_matches(const Recipe& recipe, const std::vector<TakeSpec>& takes, const std::string& out_dir);
// Writes the manifest (and the card, BuildOptions::card).
void finalize(const Recipe& recipe, const std::vector<TakeSpec>& takes, const BuildOptions& bo, BuildSummary* sum);

}  // namespace fingertrack::dataset::detail
