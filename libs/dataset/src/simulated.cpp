// The takes of a simulated recipe: the simulator's sessions, simulated again only when their
// inputs changed.
#include "build_steps.h"

#include <filesystem>
#include <sstream>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/sim/dataset.h"

namespace fingertrack::dataset::detail {

namespace fs = std::filesystem;

// Takes of a simulated recipe: the simulator's sessions under DIR/raw (simulated again
// only when the scenario, its minutes or seed changed).
std::vector<TakeSpec> simulated_takes(const Recipe& recipe, const BuildOptions& bo, Recipe* with_subjects) {
  const SimulateSpec& sp = recipe.simulate;
  sim::SimOptions so = sim::load_sim_options(sp.scenario);
  if (!std::isnan(sp.minutes)) sim::scale_dataset(&so, sp.minutes);
  if (sp.seed >= 0) so.seed = uint64_t(sp.seed);
  so.validate();
  std::ostringstream key;
  key.precision(17);
  key << kKeyVersion << "|scenario:" << file_hash(sp.scenario) << "|minutes:" << sp.minutes << "|seed:" << sp.seed
      << "|hand:" << file_hash(so.hand_model_path);
  // The files the scenario reads besides itself (its bases, the gesture library).
  for (const std::string& b : so.bases) key << "|base:" << file_hash(b);
  if (!so.motion.gestures_path.empty() && core::path_exists(so.motion.gestures_path))
    key << "|gestures:" << file_hash(so.motion.gestures_path);
  const std::string k = text_hash(key.str());
  const fs::path raw = fs::path(bo.out_dir) / "raw";
  const fs::path key_file = fs::path(bo.out_dir) / ".build" / "simulation.key";
  std::error_code ec;
  const bool fresh = core::path_exists(key_file.string()) && core::read_text_file(key_file.string()) == k &&
                     core::path_exists((raw / "manifest.toml").string());
  if (!fresh) {
    claim_out_dir(bo.out_dir, recipe.name);
    const fs::path tmp = fs::path(bo.out_dir) / ".build" / "raw.tmp";
    fs::remove_all(tmp, ec);
    sim::SimRunOptions run;
    run.out_dir = tmp.string();
    run.jobs = bo.jobs;
    run.progress = bo.progress;
    run.created_by = bo.created_by;
    run.manifest_name = recipe.name;
    sim::run_simulation(so, run);
    fs::remove_all(raw, ec);
    fs::rename(tmp, raw, ec);
    FT_CHECK_INPUT(!ec, raw.string(), "cannot move the simulated sessions into place: ", ec.message());
    core::write_text_file_atomic(key_file.string(), k);
  }
  const io::Manifest m = io::read_manifest(raw.string());
  std::vector<TakeSpec> takes;
  for (const io::ManifestEntry& e : m.sessions) {
    TakeSpec t;
    t.name = fs::path(e.file).stem().string();
    t.session = e.path;
    t.subject = e.subject;
    t.split = e.split;
    t.where = recipe.path + " (simulated session " + e.file + ")";
    t.key = "simulate";
    takes.push_back(t);
    if (!with_subjects->subject(e.subject)) with_subjects->subjects.push_back(SubjectSpec{e.subject, ""});
  }
  with_subjects->allow_subject_overlap = m.allow_subject_overlap;
  return takes;
}

}  // namespace fingertrack::dataset::detail
