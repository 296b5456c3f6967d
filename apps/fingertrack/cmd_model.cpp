// fingertrack model: hand models for new marker layouts.
//   fingertrack model check MODEL.toml               what it defines, plausibility warnings
//   fingertrack model show MODEL.toml --out rest.png the rest pose in three views
//   fingertrack model fit --markers REC --template MODEL.toml --out SUBJECT.toml
//                                                    a subject's bones and marker places
//   fingertrack model mirror MODEL.toml --out OTHER.toml  the model of the other hand
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/fusion/import.h"
#include "fingertrack/fusion/model_fit.h"
#include "fingertrack/hand/mirror.h"
#include "fingertrack/hand/model_view.h"
#include "fingertrack/hand/observability.h"
#include "fusion_options_cli.h"
#include "import_options_cli.h"

namespace fingertrack::cli {
namespace {

struct ModelCommand {
  std::string model_path, out;
  bool force = false;
  hand::RestPoseViewOptions view;
  hand::ObservabilityOptions observability;
  bool no_observability = false;
  double noise_mm = 1.0;
  hand::MirrorOptions mirror_options;
  // fit
  fusion::RecordingFiles files;
  fusion::ImportOptions import;
  FusionOptionsCli fusion_cli;
  std::string calibration_pose, name;

  void check() {
    const hand::HandModel model = hand::HandModel::load(model_path);
    observability.marker_noise_m = noise_mm * 1e-3;
    if (!no_observability) observability.validate();  // before any output
    const hand::HandModelCheck c = hand::check_hand_model(model);
    std::fputs(c.text.c_str(), stdout);
    if (!no_observability) std::fputs(hand::layout_observability(model, observability).to_text(model).c_str(), stdout);
  }

  void mirror() {
    core::check_output_file(out, force);
    mirror_options.source = model_path;
    const hand::MirroredModel mm = hand::mirror_hand_model(hand::HandModel::load(model_path), mirror_options);
    core::write_text_file_atomic(out, mm.toml);
    if (core::log_level() <= core::LogLevel::kInfo) std::fputs(mm.to_text().c_str(), stdout);
    core::log_info("wrote ", out);
  }

  void show() const {
    core::check_output_file(out, force);
    core::write_png(out, hand::render_rest_pose(hand::HandModel::load(model_path), view));
    core::log_info("wrote ", out);
  }

  void fit() {
    FT_CHECK_INPUT(!files.markers.empty(), "--markers", "model fit needs a marker recording");
    core::check_output_file(out, force);
    if (!calibration_pose.empty())
      fusion::parse_time_interval(calibration_pose, "--calibration-pose", &import.calibration_pose_begin_s,
                                  &import.calibration_pose_end_s);
    const hand::HandModel tmpl = hand::HandModel::load(model_path);
    const fusion::ImportResult imp = fusion::import_files(files, tmpl, import);
    fusion::ModelFitOptions fo;
    fo.fusion = fusion_cli.options();
    fo.name = name;
    fo.source = files.markers;
    const fusion::ModelFit fit = fusion::fit_hand_model(imp.session, tmpl, fo, files.markers);
    core::write_text_file_atomic(out, fit.toml);
    if (core::log_level() <= core::LogLevel::kInfo) std::fputs(fit.to_text().c_str(), stdout);
    std::fflush(stdout);
    for (const std::string& w : fit.warnings) core::log_warn(w);
    core::log_info("wrote ", out);
  }
};

}  // namespace

void add_model_command(CLI::App& app) {
  auto cmd = std::make_shared<ModelCommand>();
  CLI::App* model = app.add_subcommand("model", "Hand models of marker layouts: check, show, fit to a subject, mirror");
  model->require_subcommand(1);
  CLI::App* check = model->add_subcommand("check", "Validate a hand model TOML; list bones, DoFs, markers, sensors");
  check->add_option("model", cmd->model_path, "Hand model config (configs/hand/README.md)")->required();
  check->add_option("--poses", cmd->observability.num_poses, "Observability: poses drawn within the joint limits")
      ->capture_default_str();
  check->add_option("--seed", cmd->observability.seed, "Observability: seed of the pose sample")->capture_default_str();
  check->add_option("--noise-mm", cmd->noise_mm, "Observability: marker noise behind the precision figures, mm")
      ->capture_default_str();
  check->add_option("--candidates", cmd->observability.candidates,
                    "Observability: best added markers to list (0 = none)")
      ->capture_default_str();
  check->add_flag("--no-observability", cmd->no_observability, "Leave out the per-DoF observability report");
  check->callback([cmd] { cmd->check(); });

  CLI::App* mirror = model->add_subcommand(
      "mirror", "Write the model of the other hand: geometry mirrored across the palm, rest rotations, limits, "
                "markers and sensors with it");
  mirror->add_option("model", cmd->model_path, "Hand model config to mirror")->required();
  mirror->add_option("--out", cmd->out, "Hand model TOML to write")->required();
  mirror->add_option("--name", cmd->mirror_options.name,
                     "Name of the mirrored model (default: the name with -left / -right for the new side)");
  mirror->add_flag("--force", cmd->force, "Replace an existing --out file");
  mirror->callback([cmd] { cmd->mirror(); });

  CLI::App* show = model->add_subcommand("show", "Draw the rest pose (top, side, front) with marker labels as PNG");
  show->add_option("model", cmd->model_path, "Hand model config")->required();
  show->add_option("--out", cmd->out, "PNG file to write")->required();
  show->add_option("--panel-px", cmd->view.panel_px, "Size of each of the three views, pixels")->capture_default_str();
  show->add_flag("!--no-labels", cmd->view.labels, "Leave out the marker names");
  show->add_flag("--force", cmd->force, "Replace an existing --out file");
  show->callback([cmd] { cmd->show(); });

  CLI::App* fit = model->add_subcommand(
      "fit", "Estimate a subject's bone lengths and marker placements from a recording; write a hand model TOML");
  fit->add_option("--template", cmd->model_path, "Hand model config to start from (topology, markers)")->required();
  fit->add_option("--markers", cmd->files.markers, "Marker recording (.c3d, .csv, .tsv)")->required();
  fit->add_option("--glove", cmd->files.glove, "Glove recording (.bvh): also fits the sensor mountings");
  fit->add_option("--out", cmd->out, "Fitted hand model TOML to write")->required();
  fit->add_option("--name", cmd->name, "Name of the fitted model (default: <template>-<subject>)");
  fit->add_option("--subject", cmd->import.subject, "Subject name")->capture_default_str();
  fit->add_option("--calibration-pose", cmd->calibration_pose,
                  "BEGIN:END seconds (marker file clock) in which the subject held the model's rest pose");
  fit->add_flag("--force", cmd->force, "Replace an existing --out file");
  add_import_options(fit, &cmd->files.mapping, &cmd->import.marker_file);
  add_fusion_options(fit, &cmd->fusion_cli, /*calibration_only=*/true);
  fit->callback([cmd] { cmd->fit(); });
}

}  // namespace fingertrack::cli
