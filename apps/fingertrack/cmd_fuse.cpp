// fingertrack fuse: Ceres fusion of markers (+ glove) into fused angles and poses.
//   fingertrack fuse SESSION.h5            fuse a session in place (+ SESSION.fusion.json)
//   fingertrack fuse DIR                   every session of DIR/manifest.toml (--jobs)
//   fingertrack fuse --markers REC --hand CONFIG --map MAP --out SESSION.h5 [--glove REC.bvh]
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "commands.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/core/units.h"
#include "fingertrack/fusion/fuse.h"
#include "fingertrack/fusion/import.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/manifest.h"
#include "fingertrack/io/mapping.h"

namespace fingertrack::cli {
namespace {

namespace fs = std::filesystem;

// "BEGIN:END" in seconds, both finite, BEGIN < END.
void parse_interval(const std::string& text, double* begin, double* end) {
  const size_t colon = text.find(':');
  const std::string a = text.substr(0, colon);
  const std::string b = colon == std::string::npos ? std::string() : text.substr(colon + 1);
  const bool plain = text.find_first_not_of("0123456789+-.eE:") == std::string::npos;
  char* end_a = nullptr;
  char* end_b = nullptr;
  *begin = std::strtod(a.c_str(), &end_a);
  *end = std::strtod(b.c_str(), &end_b);
  FT_CHECK_INPUT(plain && !a.empty() && !b.empty() && *end_a == '\0' && *end_b == '\0' && std::isfinite(*begin) &&
                     std::isfinite(*end) && *begin < *end,
                 "--calibration-pose", "expected BEGIN:END in seconds with BEGIN < END, not '", text, "'");
}

struct FuseCommand {
  std::string input;  // SESSION.h5 or DIR
  std::string markers, glove, hand, map, out;
  std::string subject = "S1", session;
  double fps = 0.0;
  double offset_ms = NAN;
  int jobs = 0;
  bool force = false;
  // Fusion options bound to the command line, defaults from FusionOptions (others keep
  // their documented defaults).
  double marker_sigma_mm = fusion::FusionOptions{}.marker_sigma_m * kMmPerM;
  double glove_sigma_deg = fusion::FusionOptions{}.glove_sigma_rad * kDegPerRad;
  double marker_loss_mm = fusion::FusionOptions{}.marker_loss_scale_m * kMmPerM;
  std::string solver = fusion::to_string(fusion::FusionOptions{}.linear_solver);
  std::string scale_mode = fusion::to_string(fusion::FusionOptions{}.calibration.scale_mode);
  int iterations = fusion::FusionOptions{}.max_iterations;
  int calib_frames = fusion::FusionOptions{}.calibration.num_frames;
  bool no_calibration = false, no_compare = false, no_offset = false, no_pose = false;
  std::string calibration_pose;  // "BEGIN:END" seconds, imports only
  std::string units;             // CSV marker units (imports)
  double marker_rate = 0.0;      // table rate when the file has none (imports)

  fusion::FusionOptions options() const {
    fusion::FusionOptions o;
    o.marker_sigma_m = marker_sigma_mm / kMmPerM;
    o.glove_sigma_rad = glove_sigma_deg * kRadPerDeg;
    o.marker_loss_scale_m = marker_loss_mm / kMmPerM;
    o.linear_solver = fusion::parse_linear_solver(solver, "--solver");
    o.calibration.scale_mode = fusion::parse_scale_mode(scale_mode, "--scale-mode");
    o.max_iterations = iterations;
    o.calibration.num_frames = calib_frames;
    o.calibration.min_frames = std::min(o.calibration.min_frames, calib_frames);
    o.calibration.enabled = !no_calibration;
    o.calibration.use_pose = !no_pose;
    o.compare = !no_compare;
    o.estimate_offset = !no_offset;
    o.validate();
    return o;
  }

  void run() const {
    const fusion::FusionOptions o = options();
    FT_CHECK_INPUT(jobs >= 0, "--jobs", "must be >= 0 (0 = all cores), not ", jobs);
    if (!markers.empty()) {
      FT_CHECK_INPUT(input.empty(), input, "give either a session / dataset or --markers, not both");
      run_import(o);
    } else {
      FT_CHECK_INPUT(!input.empty(), "fuse", "give a session file, a dataset folder or --markers");
      FT_CHECK_INPUT(glove.empty() && map.empty() && out.empty() && calibration_pose.empty() && units.empty() &&
                         marker_rate == 0.0,
                     "fuse", "--glove, --map, --out, --calibration-pose, --units and --marker-rate go with --markers");
      if (fs::is_directory(input)) {
        run_dataset(o);
      } else {
        run_session(o);
      }
    }
  }

  void print(const fusion::FusionSummary& s) const {
    if (log_level() <= LogLevel::kInfo) std::fputs(s.to_text().c_str(), stdout);
  }

  void run_session(const fusion::FusionOptions& o) const {
    FT_CHECK_INPUT(path_exists(input), input, "no such session file");
    const Session info = read_session_info(input);
    Progress::Options po;
    po.enabled = log_level() <= LogLevel::kInfo;
    // The attributes do not say whether there is truth (which adds the IK pass): simulated
    // sessions have it.
    const bool ik = o.compare && info.source == SessionSource::kSimulated;
    Progress progress("fuse", info.num_frames * (ik ? 2 : 1), po);
    fusion::FuseFileOptions fo;
    fo.hand_config = hand;
    const fusion::FusionSummary s =
        fusion::fuse_session_file(input, o, fo, [&](int64_t n) { progress.add(n); });
    progress.finish();
    print(s);
  }

  void run_dataset(const fusion::FusionOptions& o) const {
    const Manifest manifest = read_manifest(input);
    FT_CHECK_INPUT(!manifest.sessions.empty(), manifest.path, "the manifest lists no sessions");
    int64_t total = 0;
    for (const ManifestEntry& e : manifest.sessions) {
      FT_CHECK_INPUT(path_exists(e.path), manifest.path, "session file ", e.path, " does not exist");
      const Session info = read_session_info(e.path);
      total += info.num_frames * (o.compare && info.source == SessionSource::kSimulated ? 2 : 1);
    }
    const int n = int(manifest.sessions.size());
    const int workers = std::max(1, std::min(n, jobs > 0 ? jobs : int(std::thread::hardware_concurrency())));
    Progress::Options po;
    po.enabled = log_level() <= LogLevel::kInfo;
    Progress progress("fuse " + std::to_string(n) + " sessions", total, po);
    std::mutex mu;
    std::atomic<int> next{0};
    std::vector<fusion::FusionSummary> summaries(static_cast<size_t>(n));
    std::vector<std::exception_ptr> errors(static_cast<size_t>(n));
    std::atomic<bool> failed{false};
    fusion::FuseFileOptions fo;
    fo.hand_config = hand;
    auto work = [&] {
      for (int i = next++; i < n && !failed; i = next++) {
        try {
          summaries[size_t(i)] = fusion::fuse_session_file(
              manifest.sessions[size_t(i)].path, o, fo, [&](int64_t k) {
                std::lock_guard<std::mutex> lock(mu);
                progress.add(k);
              });
        } catch (...) {
          errors[size_t(i)] = std::current_exception();
          failed = true;
        }
      }
    };
    std::vector<std::thread> threads;
    for (int w = 0; w < workers; ++w) threads.emplace_back(work);
    for (std::thread& t : threads) t.join();
    progress.finish();
    for (const std::exception_ptr& e : errors)
      if (e) std::rethrow_exception(e);
    // Frame-weighted over the sessions: squared errors for the RMSE, errors for the MAE.
    double se_f = 0, se_g = 0, se_i = 0, ae_f = 0, ae_g = 0, ae_i = 0;
    int64_t nf = 0, ng = 0, ni = 0, frames = 0, valid = 0;
    double track_cpu_s = 0, calib_max_s = 0;
    for (const fusion::FusionSummary& s : summaries) {
      print(s);
      frames += s.frames;
      valid += s.valid_frames;
      track_cpu_s += s.tracking_time_s;
      calib_max_s = std::max(calib_max_s, s.calibration.time_s);
      auto acc = [](const fusion::AngleError& e, double* se, double* ae, int64_t* cnt) {
        if (!e.available) return;
        *se += e.rmse_deg * e.rmse_deg * double(e.frames);
        *ae += e.mae_deg * double(e.frames);
        *cnt += e.frames;
      };
      acc(s.fused, &se_f, &ae_f, &nf);
      acc(s.glove_only, &se_g, &ae_g, &ng);
      acc(s.ik, &se_i, &ae_i, &ni);
    }
    if (log_level() <= LogLevel::kInfo) {
      std::printf("dataset %s: %d sessions, %lld frames, %lld valid\n", manifest.name.c_str(), n,
                  (long long)frames, (long long)valid);
      if (track_cpu_s > 0)
        std::printf("  fused tracking %.0f frames/s per core; calibration at most %.1f s\n",
                    double(frames) / track_cpu_s, calib_max_s);
      auto line = [](const char* what, double se, double ae, int64_t cnt) {
        if (cnt > 0)
          std::printf("  %-16s RMSE %.2f deg, MAE %.2f deg vs truth\n", what, std::sqrt(se / double(cnt)),
                      ae / double(cnt));
      };
      line("fused", se_f, ae_f, nf);
      line("glove only", se_g, ae_g, ng);
      line("markers-only IK", se_i, ae_i, ni);
    }
  }

  void run_import(const fusion::FusionOptions& o) const {
    FT_CHECK_INPUT(!hand.empty(), "--hand", "importing --markers needs the hand model config");
    FT_CHECK_INPUT(!map.empty(), "--map", "importing --markers needs the mapping config");
    FT_CHECK_INPUT(!out.empty(), "--out", "importing --markers needs the output session path");
    check_output_file(out, force);
    check_output_file(fusion::summary_path(out), force);
    FT_CHECK_INPUT(std::isnan(offset_ms) || std::isfinite(offset_ms), "--offset-ms", "must be finite, not ", offset_ms);
    double pose_begin = NAN, pose_end = NAN;
    if (!calibration_pose.empty()) parse_interval(calibration_pose, &pose_begin, &pose_end);
    const HandModel model = HandModel::load(hand);
    const RecordingMapping mapping = read_mapping(map);
    MarkerFileOptions mo;
    mo.units = units;
    mo.rate_hz = marker_rate;
    const MarkerRecording rec = read_marker_file(markers, mo);
    GloveRecording g;
    if (!glove.empty()) g = read_bvh(glove);
    fusion::ImportOptions io;
    io.fps = fps;
    if (!std::isnan(offset_ms)) io.offset_s = offset_ms / 1000.0;
    io.subject = subject;
    io.session = session;
    io.created_by = "fingertrack " FT_VERSION;
    io.calibration_pose_begin_s = pose_begin;
    io.calibration_pose_end_s = pose_end;
    fusion::ImportResult imp = fusion::import_recordings(rec, glove.empty() ? nullptr : &g, mapping, model, io);
    if (log_level() <= LogLevel::kInfo) {
      std::printf("imported %s: %lld frames at %.1f Hz (markers %.1f Hz", markers.c_str(),
                  (long long)imp.session.num_frames, imp.session.fps, imp.marker_rate_hz);
      if (!glove.empty()) {
        std::printf(", glove %.1f Hz, offset %.1f ms%s", imp.glove_rate_hz, imp.offset_used_s * 1000.0,
                    imp.offset_estimated ? " estimated" : " given");
        if (imp.offset_estimated) std::printf(" (correlation %.2f)", imp.offset.correlation);
      }
      std::printf(")\n");
    }
    Progress::Options po;
    po.enabled = log_level() <= LogLevel::kInfo;
    Progress progress("fuse", fusion::fusion_work_frames(imp.session, o), po);
    fusion::FusionSummary s =
        fusion::fuse_session(&imp.session, model, o, out, [&](int64_t n) { progress.add(n); });
    progress.finish();
    fusion::write_fused_session(out, imp.session, &s);
    print(s);
  }
};

}  // namespace

void add_fuse_command(CLI::App& app) {
  auto cmd = std::make_shared<FuseCommand>();
  CLI::App* sub = app.add_subcommand(
      "fuse", "Fuse markers (+ glove) into joint angles: a session, a dataset, or a recording");
  sub->add_option("input", cmd->input, "Session file (fused in place) or dataset folder (manifest)");
  sub->add_option("--markers", cmd->markers, "Optical recording to import (.c3d, .csv, .tsv)");
  sub->add_option("--glove", cmd->glove, "Glove recording to import with it (.bvh)");
  sub->add_option("--hand", cmd->hand, "Hand model config (default for sessions: the stored one)");
  sub->add_option("--map", cmd->map, "Mapping config: recording names -> model names");
  sub->add_option("--out", cmd->out, "Session file written by an import");
  sub->add_flag("--force", cmd->force, "Replace an existing --out file");
  sub->add_option("--subject", cmd->subject, "Subject name of an imported session")->capture_default_str();
  sub->add_option("--session", cmd->session, "Session name of an import (default: the file's stem)");
  sub->add_option("--fps", cmd->fps, "Session rate of an import (default: the marker rate)");
  sub->add_option("--units", cmd->units, "Import: units of a CSV marker table: mm, cm or m (default m)");
  sub->add_option("--marker-rate", cmd->marker_rate,
                  "Import: frame rate of a marker table without a time column / FREQUENCY (Hz)");
  sub->add_option("--offset-ms", cmd->offset_ms, "Glove -> marker clock offset, ms (default: estimated)");
  sub->add_option("--jobs", cmd->jobs, "Sessions fused in parallel (0 = all cores)")->capture_default_str();
  sub->add_option("--marker-sigma-mm", cmd->marker_sigma_mm, "Marker noise (std per axis)")
      ->capture_default_str();
  sub->add_option("--glove-sigma-deg", cmd->glove_sigma_deg, "Glove orientation noise (std per axis)")
      ->capture_default_str();
  sub->add_option("--marker-loss-mm", cmd->marker_loss_mm, "Huber scale of the marker residuals")
      ->capture_default_str();
  sub->add_option("--solver", cmd->solver, "Per-frame linear solver: sparse, cholesky, qr")
      ->capture_default_str();
  sub->add_option("--iterations", cmd->iterations, "Ceres iterations per frame")->capture_default_str();
  sub->add_option("--scale-mode", cmd->scale_mode, "Calibrated lengths: none, finger, segment")
      ->capture_default_str();
  sub->add_option("--calib-frames", cmd->calib_frames, "Frames used by the calibration")
      ->capture_default_str();
  sub->add_flag("--no-calibration", cmd->no_calibration, "Use the hand model's geometry as is");
  sub->add_option("--calibration-pose", cmd->calibration_pose,
                  "Import: BEGIN:END seconds (marker file clock) in which the subject held the model's rest pose (flat hand)");
  sub->add_flag("--no-calibration-pose", cmd->no_pose, "Ignore a session's declared calibration pose");
  sub->add_flag("--no-compare", cmd->no_compare, "Skip the glove-only and markers-only comparisons");
  sub->add_flag("--no-offset", cmd->no_offset, "Do not estimate a glove time offset inside sessions");
  sub->callback([cmd] { cmd->run(); });
}

}  // namespace fingertrack::cli
