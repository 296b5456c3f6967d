#include "fingertrack/learn/train_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <toml++/toml.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/core/toml_reader.h"
#include "fingertrack/learn/augmentation.h"
#include "fingertrack/learn/classical_blend.h"
#include "fingertrack/learn/export.h"
#include "fingertrack/learn/sequence.h"

namespace fingertrack::learn {

namespace {

constexpr int64_t kRunFormatVersion = 1;

toml::array string_array(const std::vector<std::string>& v) {
  toml::array a;
  for (const std::string& s : v) a.push_back(s);
  return a;
}

std::string toml_text(const toml::table& t) {
  std::ostringstream os;
  os << t << "\n";
  return os.str();
}

toml::table read_toml(const std::string& path) {
  FT_CHECK_INPUT(core::path_exists(path), path, "does not exist (not a training run directory?)");
  return core::parse_toml_file(path);
}

void write_run_files(const std::string& dir, const TrainingSet& ds, const TrainOptions& o,
                     const std::vector<ModelRole>& models, const std::string& created_by) {
  core::write_text_file_atomic(dir + "/config.toml", to_toml(o));
  toml::table t;
  t.insert("format_version", kRunFormatVersion);
  t.insert("created_by", created_by);
  t.insert("dataset", std::filesystem::absolute(ds.manifest_path).string());
  t.insert("dataset_name", ds.name);
  toml::array m;
  for (ModelRole k : models) m.push_back(std::string(to_string(k)));
  t.insert("models", m);
  t.insert("fingerprint", ds.fingerprint());
  t.insert("hand", ds.hand);
  t.insert("marker_names", string_array(ds.marker_names));
  t.insert("joint_names", string_array(ds.joint_names));
  toml::array align;
  for (int a : ds.alignment_markers) align.push_back(int64_t(a));
  t.insert("alignment_markers", align);
  toml::array tmpl;
  for (int i = 0; i < ds.template_H.cols(); ++i)
    tmpl.push_back(toml::array{double(ds.template_H(0, i)), double(ds.template_H(1, i)),
                               double(ds.template_H(2, i))});
  t.insert("template_H", tmpl);
  core::write_text_file_atomic(dir + "/run.toml", toml_text(t));
  core::write_text_file_atomic(dir + "/hand_model.toml", ds.hand_model_text);
  core::write_text_file_atomic(dir + "/dataset_manifest.toml", ds.manifest_text);
}

void write_summary(const std::string& dir, const TrainRunSummary& s) {
  toml::table t;
  t.insert("seconds", s.seconds);
  toml::array models;
  for (const ModelTrainSummary& m : s.models) {
    toml::table e;
    e.insert("kind", std::string(to_string(m.kind)));
    e.insert("architecture", m.architecture);
    e.insert("parameters", m.parameters);
    e.insert("epochs", int64_t(m.epochs));
    e.insert("best_epoch", int64_t(m.best_epoch));
    e.insert("best_val_loss", m.best_val_loss);
    e.insert("stop_reason", m.stop_reason);
    e.insert("finished", m.finished);
    e.insert("train_samples", m.train_samples);
    e.insert("val_samples", m.val_samples);
    e.insert("samples_per_second", m.samples_per_second);
    toml::table f;
    f.insert("what", m.figures.what);
    f.insert("unit", m.figures.unit);
    f.insert("count", m.figures.count);
    f.insert("rmse", std::isfinite(m.figures.rmse) ? m.figures.rmse : -1.0);
    f.insert("mae", std::isfinite(m.figures.mae) ? m.figures.mae : -1.0);
    e.insert("figures", f);
    models.push_back(e);
  }
  t.insert("models", models);
  core::write_text_file_atomic(dir + "/summary.toml", toml_text(t));
}

// The classical blend of the run's marker predictor (learn/classical_blend.h), written to
// RUN/marker/classical_blend.toml; with marker.blend.enabled = false any earlier one is removed.
std::string fit_run_blend(const std::string& run_dir, const TrainingSet& ds, const TrainOptions& options) {
  const std::string path = run_dir + "/marker/classical_blend.toml";
  std::error_code ec;
  std::filesystem::remove(path, ec);
  if (!options.marker.blend.enabled) return "";
  // The networks are trained and saved by now: a blend that cannot be fitted (a val split
  // too short for it) leaves a model without one, said loudly, rather than a failed run.
  try {
    runtime::ModelBundle b = bundle_from_run(run_dir);
    SequenceOptions whole = options.marker.sequence;
    whole.length = 2;
    whole.burn_in = 0;
    whole.length_s = whole.burn_in_s = 0.0;
    const SequenceSplit val = load_sequence_split(ds, "val", whole);
    BlendCalibrationSummary s;
    write_classical_blend(path, calibrate_classical_blend(b, val, options.marker.blend, runtime::TrackerOptions{}, &s));
    return s.report();  // printed with the run's summary (TrainRunSummary::report)
  } catch (const core::InputError& e) {
    const std::string note = std::string("classical blend NOT fitted (hidden markers are the network's "
                                         "estimate alone): ") + e.what();
    return note;
  }
}

bool resume_override_allowed(const std::string& assignment) {
  const std::string key = assignment.substr(0, assignment.find('='));
  auto trimmed = key.substr(0, key.find_last_not_of(" \t") + 1);
  return trimmed == "threads" || trimmed == "trainer.max_epochs" || trimmed.rfind("output.", 0) == 0;
}

}  // namespace

std::vector<ModelRole> parse_model_selection(const std::string& text, const std::string& where) {
  if (text == "both") return {ModelRole::kMarker, ModelRole::kJoint};
  if (text == "marker") return {ModelRole::kMarker};
  if (text == "joint") return {ModelRole::kJoint};
  throw core::InputError(where, "model '" + text + "': expected marker, joint or both");
}

std::string TrainRunSummary::report() const {
  std::ostringstream os;
  char buf[512];
  for (const ModelTrainSummary& m : models) {
    std::snprintf(buf, sizeof buf,
                  "%s predictor %s: %d epochs (%s), best epoch %d, val loss %.5g, %.0f samples/s\n",
                  to_string(m.kind), m.architecture.c_str(), m.epochs,
                  m.stop_reason.empty() ? "not finished" : m.stop_reason.c_str(), m.best_epoch,
                  m.best_val_loss, m.samples_per_second);
    os << buf;
    if (!m.init.empty())
      os << "  fine-tuned from " << m.init << " (" << m.frozen_layers << " dense layers frozen)\n";
    if (m.figures.count > 0) {
      std::snprintf(buf, sizeof buf, "  validation, %s (%lld values): RMSE %.3f %s, MAE %.3f %s\n",
                    m.figures.what.c_str(), static_cast<long long>(m.figures.count), m.figures.rmse,
                    m.figures.unit.c_str(), m.figures.mae, m.figures.unit.c_str());
      os << buf;
    }
  }
  if (!blend_report.empty()) os << blend_report << "\n";
  os << "run " << run_dir << " (" << core::Progress::format_duration(seconds) << ")\n";
  return os.str();
}

TrainRunSummary run_training(const TrainRequest& request, const TrainHooks& hooks) {
  const auto t0 = std::chrono::steady_clock::now();
  TrainRunSummary summary;
  TrainOptions options = request.options;
  std::string dataset_path = request.dataset;
  std::vector<ModelRole> models;
  const bool resume = !request.resume.empty();
  if (resume) {
    summary.run_dir = request.resume;
    const toml::table run_table = read_toml(request.resume + "/run.toml");
    core::TomlReader run(run_table, request.resume + "/run.toml", "");
    options = load_train_options(request.resume + "/config.toml");
    for (const std::string& a : request.resume_overrides) {
      FT_CHECK_INPUT(resume_override_allowed(a), "--resume",
                     "'", a, "' would change the result of the run; on resume only threads, "
                     "trainer.max_epochs and output.* may be changed");
      set_train_option_assignment(&options, a, "--resume");
    }
    options.validate(request.resume + "/config.toml");
    if (dataset_path.empty()) dataset_path = run.get_string("dataset", "");
    FT_CHECK_INPUT(!dataset_path.empty(), request.resume + "/run.toml", "has no dataset entry");
    const std::vector<std::string> kinds = run.get_strings("models", {});
    FT_CHECK_INPUT(!kinds.empty(), request.resume + "/run.toml", "has no models entry");
    for (const std::string& k : kinds) models.push_back(parse_model_role(k, run.where("models")));
  } else {
    FT_CHECK_INPUT(!request.out.empty(), "train", "no output directory (--out) given");
    FT_CHECK_INPUT(!dataset_path.empty(), "train", "no dataset (--dataset) given");
    if (!options.fine_tune.init.empty()) {
      // Stored absolute, so --resume finds it from any working directory.
      options.fine_tune.init = std::filesystem::absolute(options.fine_tune.init).lexically_normal().string();
      FT_CHECK_INPUT(!core::same_path(options.fine_tune.init, request.out), request.out,
                     "is the run given to fine-tune from (--init): choose another --out");
    }
    options.validate("training options");
    models = parse_model_selection(request.models, "--model");
    summary.run_dir = request.out;
  }

  const bool joint = std::find(models.begin(), models.end(), ModelRole::kJoint) != models.end();
  FT_CHECK_INPUT(!joint || options.data.targets != TargetSource::kNone, "--model",
                 "the joint predictor needs angles: data.targets = \"none\" (a marker-only "
                 "dataset) trains the marker predictor only (--model marker)");
  TrainingSet ds = load_training_set(dataset_path, options.data);
  summary.dataset_description = ds.describe();
  core::log_info(summary.dataset_description.substr(0, summary.dataset_description.find('\n')));
  core::log_debug(summary.dataset_description);
  // Settings that only the dataset can refute (occlusion counts, named markers) are checked
  // before the run directory exists, so a refused run leaves nothing behind.
  if (std::find(models.begin(), models.end(), ModelRole::kMarker) != models.end()) {
    MarkerSampleLayout layout;
    layout.template_H = ds.template_H;
    layout.alignment_markers = ds.alignment_markers;
    layout.inputs = options.marker.inputs;
    const OcclusionSampler check(options.marker.occlusion, layout, ds.marker_names, ds.train_visibility,
                                 "training config");
  }
  if (!resume && !options.fine_tune.init.empty())
    check_init_run(options.fine_tune.init, ds, options, models);
  bool created = false;
  if (!resume) {
    created = !core::path_exists(request.out);
    core::prepare_output_dir(request.out, request.force);
    write_run_files(request.out, ds, options, models, request.created_by);
  } else {
    core::write_text_file_atomic(summary.run_dir + "/config.toml", to_toml(options));
  }
  for (ModelRole kind : models) {
    const std::string model_dir = summary.run_dir + "/" + to_string(kind);
    ModelTrainSummary m;
    try {
      m = train_model(kind, ds, options, model_dir, resume, hooks);
    } catch (const core::InputError&) {
      // Refused before its first checkpoint (a sequence window longer than every val piece):
      // a run folder this call made holds nothing to resume or export, so it goes, and the
      // same command can run again without --force.
      std::error_code ec;
      if (created && summary.models.empty() && !core::path_exists(model_dir + "/last.pt"))
        std::filesystem::remove_all(request.out, ec);
      throw;
    }
    const bool stop = !m.finished;
    summary.models.push_back(std::move(m));
    summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    write_summary(summary.run_dir, summary);
    if (stop) break;  // interrupted: the next model starts on --resume
  }
  const bool all_finished = std::all_of(summary.models.begin(), summary.models.end(),
                                        [](const ModelTrainSummary& m) { return m.finished; });
  if (all_finished && std::find(models.begin(), models.end(), ModelRole::kMarker) != models.end())
    summary.blend_report = fit_run_blend(summary.run_dir, ds, options);
  return summary;
}

RunResult read_run_summary(const std::string& run_dir) {
  const std::string path = run_dir + "/summary.toml";
  const toml::table t = read_toml(path);
  core::TomlReader file(t, path, "");
  RunResult r;
  r.seconds = file.get_double("seconds", 0.0);
  const toml::array* models = file.array("models");
  FT_CHECK_INPUT(models, path, "has no models");
  for (const toml::node& n : *models) {
    const toml::table* e = n.as_table();
    if (!e) file.fail_at(&n, "models", "entries must be tables");
    core::TomlReader entry(*e, path, "models");
    RunResult::Model m;
    m.kind = parse_model_role(entry.get_string("kind", ""), entry.where("kind"));
    m.epochs = entry.get_int32("epochs", 0);
    m.best_epoch = entry.get_int32("best_epoch", 0);
    m.best_val_loss = entry.get_double("best_val_loss", 0.0);
    m.stop_reason = entry.get_string("stop_reason", "");
    m.samples_per_second = entry.get_double("samples_per_second", 0.0);
    if (const toml::table* f = entry.table("figures")) {
      core::TomlReader figures(*f, path, "models.figures");
      m.figures.what = figures.get_string("what", "");
      m.figures.unit = figures.get_string("unit", "");
      m.figures.count = figures.get_int("count", 0);
      m.figures.rmse = figures.get_double("rmse", -1.0);
      m.figures.mae = figures.get_double("mae", -1.0);
    }
    r.models.push_back(m);
  }
  return r;
}

}  // namespace fingertrack::learn
