// The calibrations of a build: one per subject (or take), solved over its source takes and
// applied to the others.
#include "build_steps.h"

#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/log.h"

namespace fingertrack::dataset::detail {

namespace fs = std::filesystem;

namespace {

std::string take_list(const std::vector<Work*>& takes, bool with_split) {
  std::string s;
  for (const Work* w : takes) s += (s.empty() ? "" : ", ") + w->spec.name + (with_split ? " (" + w->spec.split + ")" : "");
  return s;
}

}  // namespace

// One group per subject with something to do (or per take), its layout checked; with
// calibration = "subject", a warning when it pools train and held-out takes.
std::vector<CalibrationGroup> calibration_groups(const Recipe& recipe, const std::vector<Work*>& load,
                                                 const std::set<std::string>& todo_subjects) {
  std::vector<CalibrationGroup> groups;
  if (recipe.calibration == CalibrationScope::kTake) {
    for (Work* w : load) groups.push_back({{w}, {}});
    return groups;
  }
  for (const std::string& s : todo_subjects) {
    CalibrationGroup g;
    for (Work* w : load)
      if (w->spec.subject == s) (w->source ? g.sources : g.applied).push_back(w);
    std::vector<Work*> train, held_out;
    for (Work* w : g.sources) (w->spec.split == "train" ? train : held_out).push_back(w);
    if (!train.empty() && !held_out.empty())
      core::log_warn("dataset build: subject '", s, "' is calibrated over its train take(s) ", take_list(train, false),
               " and held-out take(s) ", take_list(held_out, true),
               ", whose frames then shape the train takes' ground truth; calibration = \"subject-train\" calibrates "
               "on the train takes only");
    groups.push_back(std::move(g));
  }
  for (const CalibrationGroup& g : groups) {
    const Work* first = g.sources.front();
    for (const std::vector<Work*>* list : {&g.sources, &g.applied})
      for (const Work* w : *list)
        FT_CHECK_INPUT(w->model->config_text() == first->model->config_text() &&
                           w->input.num_sensors == first->input.num_sensors,
                       w->spec.where, "'", w->spec.key, ".hand': take '", w->spec.name, "' of subject '", w->spec.subject,
                       "' differs from take '", first->spec.name,
                       "' in hand model or glove: one calibration per subject needs one layout (or set calibration = \"take\")");
  }
  return groups;
}

// Solves one group's calibration into its takes; returns the seconds it took.
double calibrate_group(const Recipe& recipe, const CalibrationGroup& g) {
  const auto c0 = std::chrono::steady_clock::now();
  const Work& first = *g.sources.front();
  std::vector<const fusion::FusionInput*> inputs;
  for (const Work* w : g.sources) inputs.push_back(&w->input);
  std::vector<fusion::CalibrationResult> res;
  try {
    res = fusion::calibrate_takes(inputs, *first.model, recipe.fusion);
  } catch (const core::InputError& e) {
    throw core::InputError(first.spec.where, "calibration of subject '" + first.spec.subject + "': " + e.what());
  }
  for (Work* w : g.applied) {  // the geometry and scales, none of the source takes' frames
    w->calibration = res.front();
    w->calibration.frames.clear();
    w->calibration.message += " (from the subject's train takes " + take_list(g.sources, false) + ")";
  }
  // The calibrated geometry shapes the fused angles only: the sessions, the runs trained on
  // them and their model files keep the hand model's, and the tracker's reach test rejects
  // markers beyond that hand's reach (track counts them).
  const std::string misfit = fusion::calibration_misfit(res.front());
  if (!misfit.empty() && !first.spec.markers.empty())
    core::log_warn(first.spec.where, ": the hand model does not fit subject '", first.spec.subject, "': ", misfit,
                   "; the sessions and every model trained on them keep its geometry, and the tracker rejects markers "
                   "beyond its reach: fit the subject's model (fingertrack model fit --template ", first.spec.hand,
                   " --markers ", first.spec.markers, first.spec.map.empty() ? "" : " --map " + first.spec.map,
                   " --subject ", first.spec.subject,
                   " --out H.toml) and give it as the subject's hand ([[subjects]] hand = \"H.toml\")");
  for (size_t i = 0; i < g.sources.size(); ++i) g.sources[i]->calibration = std::move(res[i]);
  core::log_info("calibrated ",
           recipe.calibration == CalibrationScope::kTake ? "take '" + first.spec.name + "'" : "subject '" + first.spec.subject + "'",
           " over ", g.sources.size(), " take(s)", g.applied.empty() ? "" : ", applied to " + take_list(g.applied, true),
           ": ", first.calibration.message);
  return seconds_since(c0);
}

}  // namespace fingertrack::dataset::detail
