#include "fingertrack/learn/export.h"

#include <algorithm>
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/learn/trainer.h"
#include "fingertrack/learn/classical_blend.h"
#include "fingertrack/core/toml_reader.h"

namespace fingertrack::learn {

namespace {

// A key run.toml must have ("missing required key '<key>'" otherwise).
std::vector<std::string> strings_of(core::TomlReader& r, const char* key) {
  r.require(key);
  return r.get_strings(key, {});
}

}  // namespace

runtime::ModelBundle bundle_from_run(const std::string& run_dir) {
  const std::string run_path = run_dir + "/run.toml";
  FT_CHECK_INPUT(core::path_exists(run_path), run_dir, "not a training run (no run.toml)");
  const toml::table run_table = core::parse_toml_file(run_path);
  core::TomlReader run(run_table, run_path, "");
  runtime::ModelBundle b;
  b.hand = run.get_string("hand", "left");
  b.marker_names = strings_of(run, "marker_names");
  b.joint_names = strings_of(run, "joint_names");
  const int M = b.num_markers();
  run.require("alignment_markers");
  b.alignment_markers = run.get_ints("alignment_markers", {});
  run.require("template_H");
  const toml::array* tmpl = run.array("template_H");
  if (int(tmpl->size()) != M)
    run.fail("template_H", "must hold " + std::to_string(M) + " [x, y, z] entries (one per marker)");
  b.template_H.resize(3, M);
  for (int m = 0; m < M; ++m) {
    const toml::array* p = (*tmpl)[size_t(m)].as_array();
    if (!p || p->size() != 3)
      run.fail_at(tmpl->get(size_t(m)), "template_H", "entry " + std::to_string(m) + " is not [x, y, z]");
    for (int k = 0; k < 3; ++k) b.template_H(k, m) = float(run.element_double(*p->get(size_t(k)), "template_H"));
  }
  const std::string fingerprint = run.get_string("fingerprint", "");
  // A run trained with --model marker gives a marker-only model (no joint net, no angles).
  std::vector<std::string> kinds = {"marker", "joint"};
  if (run.has("models")) kinds = strings_of(run, "models");
  FT_CHECK_INPUT(std::find(kinds.begin(), kinds.end(), "marker") != kinds.end(), run_path,
                 "the run trained no marker predictor: a model file needs one (train --model "
                 "marker or both)");
  if (std::find(kinds.begin(), kinds.end(), "joint") == kinds.end()) b.joint_names.clear();
  for (const std::string& kind : kinds) {
    const std::string path = run_dir + "/" + kind + "/best.pt";
    FT_CHECK_INPUT(core::path_exists(path), run_dir, "has no trained ", kind, " predictor (", path,
                   " is missing: the run has not finished that model; --resume it)");
    ModelCheckpoint c = read_model_checkpoint(path);
    FT_CHECK_INPUT(c.kind == parse_model_role(kind, path), path, "holds a ", to_string(c.kind),
                   " predictor");
    FT_CHECK_INPUT(fingerprint.empty() || c.dataset_fingerprint == fingerprint, path,
                   "was trained on another dataset than the run's run.toml describes");
    if (c.kind == ModelRole::kMarker) {
      b.marker_net = std::move(c.net);
      b.marker_norm = std::move(c.norm);
      b.marker_options = c.marker_options;
    } else {
      runtime::Mlp* joint = std::get_if<runtime::Mlp>(&c.net);
      FT_CHECK_INPUT(joint, path, "holds a ", to_string(runtime::kind_of(c.net)),
                     " joint predictor (the joint predictor is an mlp)");
      b.joint_net = std::move(*joint);
      b.joint_norm = std::move(c.norm);
    }
  }
  b.train_config = core::read_text_file(run_dir + "/config.toml");
  b.hand_model = core::read_text_file(run_dir + "/hand_model.toml");
  const std::string name = run.get_string("dataset_name", "");
  const std::string manifest = core::path_exists(run_dir + "/dataset_manifest.toml")
                                   ? core::read_text_file(run_dir + "/dataset_manifest.toml")
                                   : std::string();
  b.dataset = "# dataset '" + name + "' (" + run.get_string("dataset", "") + ")\n" + manifest;
  // Older runs and marker.blend.enabled = false have none: hidden markers are the network's.
  const std::string blend = run_dir + "/marker/classical_blend.toml";
  if (core::path_exists(blend)) b.classical_blend = read_classical_blend(blend, M);
  b.validate(run_dir);
  return b;
}

std::string unfinished_run_note(const std::string& run_dir) {
  const std::string path = run_dir + "/summary.toml";
  std::string why;
  if (!core::path_exists(path)) {
    why = "no summary.toml: stopped during its first model";
  } else {
    const toml::table t = core::parse_toml_file(path);
    const toml::array* models = t["models"].as_array();
    if (models)
      for (const toml::node& n : *models) {
        const toml::table* e = n.as_table();
        if (e && !(*e)["finished"].value_or(true))
          why = std::string("its ") + (*e)["kind"].value_or(std::string("?")) + " predictor stopped at epoch " +
                std::to_string((*e)["epochs"].value_or(int64_t(0)));
      }
    // A second model that never started (interrupted between the two) has no entry.
    if (why.empty() && core::path_exists(run_dir + "/run.toml")) {
      const toml::table rt = core::parse_toml_file(run_dir + "/run.toml");
      core::TomlReader run(rt, run_dir + "/run.toml", "");
      if (run.has("models") && models && run.get_strings("models", {}).size() > models->size())
        why = "a model it trains has not started";
    }
  }
  if (why.empty()) return "";
  return run_dir + " has not finished training (" + why +
         "): its model is the best checkpoint so far, without the classical blend fitted at the end; `fingertrack "
         "train --dataset D --resume " + run_dir + "` finishes it";
}

runtime::ModelBundle load_model_path(const std::string& path) {
  FT_CHECK_INPUT(core::path_exists(path), path, "no such model file or run directory");
  if (std::filesystem::is_directory(path)) {
    runtime::ModelBundle b = bundle_from_run(path);
    const std::string note = unfinished_run_note(path);
    if (!note.empty()) core::log_warn(note);
    return b;
  }
  return runtime::load_model_file(path);
}

}  // namespace fingertrack::learn
