#include "fingertrack/learn/export.h"

#include <algorithm>
#include <filesystem>
#include <toml++/toml.h>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/learn/trainer.h"
#include "fingertrack/learn/classical_blend.h"
#include "fingertrack/core/toml_reader.h"

namespace fingertrack {

namespace {

std::vector<std::string> strings_of(const toml::table& t, const char* key, const std::string& path) {
  const toml::array* a = t[key].as_array();
  FT_CHECK_INPUT(a, path, "has no '", key, "' array");
  std::vector<std::string> out;
  for (const toml::node& n : *a) {
    FT_CHECK_INPUT(n.is_string(), path, "'", key, "' must hold strings");
    out.push_back(n.as_string()->get());
  }
  return out;
}

}  // namespace

ModelBundle bundle_from_run(const std::string& run_dir) {
  const std::string run_path = run_dir + "/run.toml";
  FT_CHECK_INPUT(path_exists(run_path), run_dir, "not a training run (no run.toml)");
  toml::table run = parse_toml_file(run_path);
  ModelBundle b;
  b.hand = run["hand"].value_or(std::string("left"));
  b.marker_names = strings_of(run, "marker_names", run_path);
  b.joint_names = strings_of(run, "joint_names", run_path);
  const int M = b.num_markers();
  const toml::array* align = run["alignment_markers"].as_array();
  FT_CHECK_INPUT(align, run_path, "has no 'alignment_markers' array");
  for (const toml::node& n : *align) {
    FT_CHECK_INPUT(n.is_integer(), run_path, "'alignment_markers' must hold integers");
    b.alignment_markers.push_back(int(n.as_integer()->get()));
  }
  const toml::array* tmpl = run["template_H"].as_array();
  FT_CHECK_INPUT(tmpl && int(tmpl->size()) == M, run_path, "'template_H' must hold ", M,
                 " [x, y, z] entries (one per marker)");
  b.template_H.resize(3, M);
  for (int m = 0; m < M; ++m) {
    const toml::array* p = (*tmpl)[size_t(m)].as_array();
    FT_CHECK_INPUT(p && p->size() == 3, run_path, "'template_H' entry ", m, " is not [x, y, z]");
    for (int k = 0; k < 3; ++k) {
      const auto v = (*p)[size_t(k)].value<double>();
      FT_CHECK_INPUT(v.has_value(), run_path, "'template_H' entry ", m, " is not numeric");
      b.template_H(k, m) = float(*v);
    }
  }
  const std::string fingerprint = run["fingerprint"].value_or(std::string());
  // A run trained with --model marker gives a marker-only model (no joint net, no angles).
  std::vector<std::string> kinds = {"marker", "joint"};
  if (run["models"].as_array()) kinds = strings_of(run, "models", run_path);
  FT_CHECK_INPUT(std::find(kinds.begin(), kinds.end(), "marker") != kinds.end(), run_path,
                 "the run trained no marker predictor: a model file needs one (train --model "
                 "marker or both)");
  if (std::find(kinds.begin(), kinds.end(), "joint") == kinds.end()) b.joint_names.clear();
  for (const std::string& kind : kinds) {
    const std::string path = run_dir + "/" + kind + "/best.pt";
    FT_CHECK_INPUT(path_exists(path), run_dir, "has no trained ", kind, " predictor (", path,
                   " is missing: the run has not finished that model; --resume it)");
    ModelCheckpoint c = read_model_checkpoint(path);
    FT_CHECK_INPUT(c.kind == parse_model_kind(kind, path), path, "holds a ", to_string(c.kind),
                   " predictor");
    FT_CHECK_INPUT(fingerprint.empty() || c.dataset_fingerprint == fingerprint, path,
                   "was trained on another dataset than the run's run.toml describes");
    if (c.kind == ModelKind::kMarker) {
      b.marker_net = std::move(c.net);
      b.marker_norm = std::move(c.norm);
      b.marker_options = c.marker_options;
    } else {
      Mlp* joint = std::get_if<Mlp>(&c.net);
      FT_CHECK_INPUT(joint, path, "holds a ", to_string(kind_of(c.net)),
                     " joint predictor (the joint predictor is an mlp)");
      b.joint_net = std::move(*joint);
      b.joint_norm = std::move(c.norm);
    }
  }
  b.train_config = read_text_file(run_dir + "/config.toml");
  b.hand_model = read_text_file(run_dir + "/hand_model.toml");
  const std::string name = run["dataset_name"].value_or(std::string());
  const std::string manifest = path_exists(run_dir + "/dataset_manifest.toml")
                                   ? read_text_file(run_dir + "/dataset_manifest.toml")
                                   : std::string();
  b.dataset = "# dataset '" + name + "' (" + run["dataset"].value_or(std::string()) + ")\n" + manifest;
  // Older runs and marker.blend.enabled = false have none: hidden markers are the network's.
  const std::string blend = run_dir + "/marker/classical_blend.toml";
  if (path_exists(blend)) b.classical_blend = read_classical_blend(blend, M);
  b.validate(run_dir);
  return b;
}

ModelBundle load_model_path(const std::string& path) {
  FT_CHECK_INPUT(path_exists(path), path, "no such model file or run directory");
  if (std::filesystem::is_directory(path)) return bundle_from_run(path);
  return load_model_file(path);
}

}  // namespace fingertrack
