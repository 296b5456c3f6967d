// fingertrack fuse: Ceres fusion of markers (+ glove) into fused angles and poses.
//   fingertrack fuse SESSION.h5            fuse a session in place (+ SESSION.fusion.json)
//   fingertrack fuse DIR                   every session of DIR/manifest.toml (--jobs)
//   fingertrack fuse --markers REC --hand CONFIG [--map MAP] --out SESSION.h5 [--glove REC.bvh]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>

#include "commands.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/fusion/fuse.h"
#include "fingertrack/fusion/fuse_dataset.h"
#include "fingertrack/fusion/import.h"
#include "fusion_options_cli.h"
#include "import_options_cli.h"

namespace fingertrack::cli {
namespace {

namespace fs = std::filesystem;

struct FuseCommand {
  std::string input;  // SESSION.h5 or DIR
  fusion::RecordingFiles files;
  std::string hand, out;
  fusion::ImportOptions import;
  double offset_ms = NAN;
  int jobs = 0;
  bool force = false;
  FusionOptionsCli fusion_cli;
  std::string calibration_pose;  // "BEGIN:END" seconds, imports only

  void run() {
    const fusion::FusionOptions o = fusion_cli.options();
    FT_CHECK_INPUT(jobs >= 0, "--jobs", "must be >= 0 (0 = all cores), not ", jobs);
    const bool show = core::log_level() <= core::LogLevel::kInfo;
    if (!files.markers.empty()) {
      FT_CHECK_INPUT(input.empty(), input, "give either a session / dataset or --markers, not both");
      run_import(o, show);
      return;
    }
    FT_CHECK_INPUT(!input.empty(), "fuse", "give a session file, a dataset folder or --markers");
    FT_CHECK_INPUT(files.glove.empty() && out.empty() && calibration_pose.empty() &&
                       !import_options_given(files.mapping, import.marker_file),
                   "fuse", "--glove, --map, --out, --calibration-pose and the marker file options go with --markers");
    if (fs::is_directory(input)) {
      fusion::DatasetFuseOptions d;
      d.jobs = jobs;
      d.progress = show;
      d.hand_config = hand;
      const fusion::DatasetFusionSummary s = fusion::fuse_dataset(input, o, d);
      if (show) std::fputs(s.to_text().c_str(), stdout);
      return;
    }
    FT_CHECK_INPUT(core::path_exists(input), input, "no such session file");
    const io::Session info = io::read_session_info(input);
    // The attributes do not say whether there is truth (which adds the IK pass): simulated
    // sessions have it.
    const bool ik = o.compare && info.source == io::SessionSource::kSimulated;
    core::Progress progress("fuse", info.num_frames * (ik ? 2 : 1), progress_options(show));
    fusion::FuseFileOptions fo;
    fo.hand_config = hand;
    const fusion::FusionSummary s = fusion::fuse_session_file(input, o, fo, [&](int64_t n) { progress.add(n); });
    progress.finish();
    if (show) std::fputs(s.to_text().c_str(), stdout);
  }

  static core::Progress::Options progress_options(bool show) {
    core::Progress::Options po;
    po.enabled = show;
    return po;
  }

  void run_import(const fusion::FusionOptions& o, bool show) {
    FT_CHECK_INPUT(!hand.empty(), "--hand", "importing --markers needs the hand model config");
    FT_CHECK_INPUT(!out.empty(), "--out", "importing --markers needs the output session path");
    core::check_output_file(out, force);
    core::check_output_file(fusion::summary_path(out), force);
    FT_CHECK_INPUT(std::isnan(offset_ms) || std::isfinite(offset_ms), "--offset-ms", "must be finite, not ", offset_ms);
    if (!calibration_pose.empty())
      fusion::parse_time_interval(calibration_pose, "--calibration-pose", &import.calibration_pose_begin_s,
                                  &import.calibration_pose_end_s);
    if (!std::isnan(offset_ms)) import.offset_s = offset_ms / 1000.0;
    import.created_by = "fingertrack " FT_VERSION;
    const hand::HandModel model = hand::HandModel::load(hand);
    fusion::ImportResult imp = fusion::import_files(files, model, import);
    if (show) std::fputs(imp.to_text().c_str(), stdout);
    core::Progress progress("fuse", fusion::fusion_work_frames(imp.session, o), progress_options(show));
    fusion::FusionSummary s = fusion::fuse_session(&imp.session, model, o, out, [&](int64_t n) { progress.add(n); }, &imp);
    progress.finish();
    fusion::write_fused_session(out, imp.session, &s);
    if (show) std::fputs(s.to_text().c_str(), stdout);
  }
};

}  // namespace

void add_fuse_command(CLI::App& app) {
  auto cmd = std::make_shared<FuseCommand>();
  CLI::App* sub = app.add_subcommand(
      "fuse", "Fuse markers (+ glove) into joint angles: a session, a dataset, or a recording");
  sub->add_option("input", cmd->input, "Session file (fused in place) or dataset folder (manifest)");
  sub->add_option("--markers", cmd->files.markers, "Optical recording to import (.c3d, .csv, .tsv)");
  sub->add_option("--glove", cmd->files.glove, "Glove recording to import with it (.bvh)");
  sub->add_option("--hand", cmd->hand, "Hand model config (default for sessions: the stored one)");
  sub->add_option("--out", cmd->out, "Session file written by an import");
  sub->add_flag("--force", cmd->force, "Replace an existing --out file");
  sub->add_option("--subject", cmd->import.subject, "Subject name of an imported session")->capture_default_str();
  sub->add_option("--session", cmd->import.session, "Session name of an import (default: the file's stem)");
  sub->add_option("--fps", cmd->import.fps, "Session rate of an import (default: the marker rate)");
  add_import_options(sub, &cmd->files.mapping, &cmd->import.marker_file);
  sub->add_option("--offset-ms", cmd->offset_ms, "Glove -> marker clock offset, ms (default: estimated)");
  sub->add_option("--jobs", cmd->jobs, "Sessions fused in parallel (0 = all cores)")->capture_default_str();
  add_fusion_options(sub, &cmd->fusion_cli);
  sub->add_option("--calibration-pose", cmd->calibration_pose,
                  "Import: BEGIN:END seconds (marker file clock) in which the subject held the model's rest pose (flat hand)");
  sub->callback([cmd] { cmd->run(); });
}

}  // namespace fingertrack::cli
