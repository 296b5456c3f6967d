// `fingertrack track`: replay a recording through exactly the runtime Tracker (the same code
// path as the C API), writing a BVH animation of the hand and optionally a session file with
// the filled markers and the predicted pose. The work is replay/track_replay.h.
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "commands.h"
#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/session.h"
#include "fingertrack/replay/track_replay.h"
#include "fingertrack/runtime/tracker.h"
#include "fingertrack/stream/listener.h"
#include "import_options_cli.h"
#include "tracker_options_cli.h"

namespace fingertrack::cli {
namespace {

struct TrackCommand {
  std::string model;
  std::string in_path;
  std::string out;       // BVH
  std::string h5;        // session with the filled markers and predictions
  std::string csv;       // marker table of the frames fed to the tracker
  std::string mapping;   // recording -> model marker names
  io::MarkerFileOptions file_options;
  std::string occlude;   // eval occlusion scenario applied on top of the recording
  uint64_t seed = 1;
  bool force = false;
  runtime::TrackerOptions tracker;
  stream::ListenOptions listen;  // --listen: live instead of a replay
  std::string unit = "m";

  void validate() const {
    FT_CHECK_INPUT(!model.empty() && !in_path.empty(), "track", "--model and --in are required");
    FT_CHECK_INPUT(!out.empty() || !h5.empty() || !csv.empty(), "track",
                   "nothing to write: give --out ANIM.bvh, --h5 PRED.h5 and / or --csv MARKERS.csv");
    // Outputs never replace the input or each other, and replace other files only on request.
    for (const std::string* o : {&out, &h5, &csv}) {
      if (o->empty()) continue;
      FT_CHECK_INPUT(!core::same_path(*o, in_path) && !core::same_path(*o, model), *o, "is an input of this command");
      core::check_output_file(*o, force);
    }
    FT_CHECK_INPUT(out.empty() || h5.empty() || !core::same_path(out, h5), out, "given as both --out and --h5");
    FT_CHECK_INPUT(csv.empty() || ((out.empty() || !core::same_path(out, csv)) && (h5.empty() || !core::same_path(h5, csv))),
                   csv, "given as --csv and as another output");
    tracker.validate();
    file_options.validate();
  }

  void execute_listen() {
    FT_CHECK_INPUT(in_path.empty() && out.empty() && h5.empty() && csv.empty() && occlude.empty() && mapping.empty(),
                   "track", "--listen tracks live: --in, --out, --h5, --csv, --occlude and --mapping are for replays");
    FT_CHECK_INPUT(!listen.send_url.empty(), "track", "--listen needs --send osc.udp://HOST:PORT");
    // --units is the replays' spelling (marker tables); live it means --unit, not nothing.
    if (!file_options.units.empty()) {
      FT_CHECK_INPUT(unit == "m" || unit == file_options.units, "--units", "'", file_options.units,
                     "' and --unit '", unit, "' disagree (live input takes one unit: --unit)");
      unit = file_options.units;
    }
    FT_CHECK_INPUT(file_options.rate_hz == 0 && !file_options.ignore_unknown_columns && !file_options.strict, "track",
                   "--marker-rate, --ignore-unknown-columns and --strict are for marker files (--in), not --listen");
    FT_CHECK_INPUT(unit == "m" || unit == "cm" || unit == "mm", "--unit", "'", unit, "' is not m, cm or mm");
    listen.model = model;
    listen.tracker = tracker;
    listen.position_scale = unit == "mm" ? 0.001 : unit == "cm" ? 0.01 : 1.0;
    const stream::ListenSummary s = stream::listen_until_signalled(listen);
    std::fputs(s.details().c_str(), stdout);
    std::printf("%s\n", s.line().c_str());
  }

  void execute() {
    if (!listen.listen_url.empty()) return execute_listen();
    validate();
    runtime::Tracker tr(model, tracker);
    FT_CHECK_INPUT(out.empty() || tr.bundle().has_joints(), model,
                   "is a marker-only model (no joint angles): cannot write a BVH (use --h5 only)");
    FT_CHECK_INPUT(out.empty() || tr.hand_model(), model,
                   "has no hand model: cannot write a BVH (use --h5 only)");
    replay::TrackInput input = replay::read_track_input(in_path, tr.bundle().marker_names, mapping, file_options);
    FT_CHECK_INPUT(input.T > 0, in_path, "has no frames");
    FT_CHECK_INPUT(std::isfinite(input.fps) && input.fps > 0, in_path, "frame rate ", input.fps,
                   " is not usable");
    if (!occlude.empty()) replay::apply_occlusion_scenario(&input, occlude, seed);
    const replay::TrackOutput result = replay::replay(tr, input, core::log_level() <= core::LogLevel::kInfo);
    std::fputs(replay::replay_report(tr, input, result).c_str(), stdout);
    if (!out.empty()) {
      io::write_bvh(out, replay::bvh_animation(*tr.hand_model(), input, result));
      std::printf("wrote %s\n", out.c_str());
    }
    if (!csv.empty()) {
      io::write_marker_csv(csv, replay::track_input_recording(input, tr.bundle().marker_names));
      std::printf("wrote %s\n", csv.c_str());
    }
    if (!h5.empty()) {
      const std::string by = "fingertrack " FT_VERSION " track --model " + model + " --in " + in_path;
      io::write_session(h5, replay::prediction_session(tr.bundle(), input, result, by));
      std::printf("wrote %s\n", h5.c_str());
    }
  }
};

}  // namespace

void add_track_command(CLI::App& app) {
  auto cmd = std::make_shared<TrackCommand>();
  CLI::App* sub = app.add_subcommand(
      "track", "Replay a recording through the real-time tracker: BVH animation and / or a "
               "session with filled markers and predicted pose");
  sub->add_option("--model", cmd->model, "Model file from `fingertrack export`")->required();
  sub->add_option("--in", cmd->in_path, "Session .h5, or a marker recording .c3d / .csv / .tsv");
  sub->add_option("--out", cmd->out, "BVH animation to write (degrees, centimetres)");
  sub->add_option("--h5", cmd->h5,
                  "Session to write: /markers = filled positions, /pred/{angles,X_WH,filled}");
  sub->add_option("--csv", cmd->csv,
                  "Marker table to write: the frames fed to the tracker (model marker order, after "
                  "--occlude; empty cells = hidden), e.g. for examples/track_session.c");
  add_import_options(sub, &cmd->mapping, &cmd->file_options);
  sub->add_option("--occlude", cmd->occlude,
                  "Occlusion scenario to apply on top of the recording (e.g. temporal-0-3s, "
                  "per-frame-k2, reference-mix)");
  sub->add_flag("--force", cmd->force, "Replace existing --out / --h5 files");
  sub->add_option("--seed", cmd->seed, "Seed of the occlusion scenario")->check(non_negative_integer())->capture_default_str();
  add_tracker_options(sub, &cmd->tracker);
  sub->add_option("--listen", cmd->listen.listen_url,
                  "Track live: receive marker frames on osc.udp://HOST:PORT (docs/streaming.md) until "
                  "Ctrl-C / SIGTERM");
  sub->add_option("--send", cmd->listen.send_url, "With --listen: send results to osc.udp://HOST:PORT");
  sub->add_option("--model-right", cmd->listen.model_right,
                  "With --listen: model of the right hand (--model is then the left one)");
  sub->add_option("--queue", cmd->listen.queue_frames,
                  "With --listen: frames waiting for the tracker at most (the oldest is dropped)")
      ->capture_default_str();
  sub->add_option("--unit", cmd->unit, "With --listen: unit of incoming positions (m, cm, mm)")
      ->capture_default_str();
  sub->callback([cmd] { cmd->execute(); });
}

}  // namespace fingertrack::cli
