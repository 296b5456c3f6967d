// Fine-tuning from a previous run: the checks made before a run directory is created
// (the weights themselves are loaded by the trainer, checkpoint.cpp).
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/toml_reader.h"
#include "fingertrack/learn/trainer.h"

namespace fingertrack::learn {

namespace {

// A names array of run.toml ("missing required key '<key>'" otherwise).
std::vector<std::string> names_of(core::TomlReader& r, const char* key) {
  r.require(key);
  return r.get_strings(key, {});
}

// "name 3 is 'X', expected 'Y'" / "12 names instead of 19", or "".
std::string difference(const std::vector<std::string>& run, const std::vector<std::string>& data) {
  if (run.size() != data.size())
    return "the dataset has " + std::to_string(data.size()) + " names, the run " +
           std::to_string(run.size());
  for (size_t i = 0; i < run.size(); ++i)
    if (run[i] != data[i])
      return "name " + std::to_string(i) + " is '" + data[i] + "' in the dataset, '" + run[i] +
             "' in the run";
  return "";
}

}  // namespace

std::string init_checkpoint_path(const std::string& run_dir, ModelRole kind) {
  return run_dir + "/" + to_string(kind) + "/best.pt";
}

void check_init_run(const std::string& run_dir, const TrainingSet& ds, const TrainOptions& o,
                    const std::vector<ModelRole>& models) {
  const std::string where = "fine_tune.init " + run_dir;
  FT_CHECK_INPUT(std::filesystem::is_directory(run_dir), where, "is not a run directory");
  const std::string run_path = run_dir + "/run.toml";
  FT_CHECK_INPUT(core::path_exists(run_path), where, "is not a training run (no run.toml)");
  const toml::table run_table = core::parse_toml_file(run_path);
  core::TomlReader run(run_table, run_path, "");
  const std::string m = difference(names_of(run, "marker_names"), ds.marker_names);
  FT_CHECK_INPUT(m.empty(), where, "has another marker layout than dataset ", ds.name, ": ", m);
  for (ModelRole kind : models) {
    if (kind == ModelRole::kJoint) {
      const std::string j = difference(names_of(run, "joint_names"), ds.joint_names);
      FT_CHECK_INPUT(j.empty(), where, "has other joint names than dataset ", ds.name, ": ", j);
    }
    const std::string path = init_checkpoint_path(run_dir, kind);
    FT_CHECK_INPUT(core::path_exists(path), where, "has no trained ", to_string(kind), " predictor (",
                   path, " is missing)");
    const ModelCheckpoint c = read_model_checkpoint(path);
    const NetSpec want = make_net_spec(kind, o, ds.num_markers(), ds.num_joints());
    FT_CHECK_INPUT(c.spec.kind() == want.kind(), where, "fine-tuning needs the same network: the run's ",
                   to_string(kind), " network is a ", to_string(c.spec.kind()), ", this config's a ",
                   to_string(want.kind()), " (train with --config ", run_dir, "/config.toml)");
    // The activation matters only between layers (a net without hidden layers has none).
    const runtime::Activation act = c.spec.hidden.empty() ? want.activation : c.spec.activation;
    FT_CHECK_INPUT(c.spec.describe() == want.describe() && act == want.activation, where,
                   "fine-tuning needs the same network: the run's ", to_string(kind), " network is ",
                   c.spec.describe(), " ", to_string(act), ", this config's ", want.describe(), " ",
                   to_string(want.activation), " (train with --config ", run_dir, "/config.toml)");
  }
}

}  // namespace fingertrack::learn
