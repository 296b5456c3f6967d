#pragma once
// `fingertrack track` as a library: a recording (session or marker file) replayed frame by
// frame through exactly the runtime Tracker (the same code path as the C API), optionally
// with an evaluation occlusion scenario on top, and its results as a BVH animation of the
// hand and as a session with the filled markers and the predicted pose.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/marker_table.h"
#include "fingertrack/io/recording.h"
#include "fingertrack/io/session.h"
#include "fingertrack/runtime/tracker.h"

namespace fingertrack::replay {

// The markers to replay, in the model's marker order.
struct TrackInput {
  int64_t T = 0;
  int M = 0;
  double fps = 0.0;
  std::vector<double> time;
  std::vector<float> p;        // [T, M, 3]
  std::vector<uint8_t> vis;    // [T, M]
  bool from_session = false;
  io::Session session;             // the input session (markers dropped) when from_session
  std::string source;          // the file it came from
};

// A session (.h5 / .hdf5) or a marker file (read_marker_file with `file_options`, renamed by
// the mapping config when one is given) in the order of `model_markers`. InputError naming
// the model markers the input lacks; mapping and file options apply to marker files only.
TrackInput read_track_input(const std::string& path, const std::vector<std::string>& model_markers,
                            const std::string& mapping_path = "", const io::MarkerFileOptions& file_options = {});

// Hides marker samples by an evaluation occlusion scenario (occlusion/scenario.h, e.g.
// "temporal-0-3s") on top of the recording's own gaps; returns how many were hidden.
int64_t apply_occlusion_scenario(TrackInput* input, const std::string& scenario, uint64_t seed);

// The frames replayed (after the occlusion scenario) as a marker table in the model's marker
// order: what `track --csv` writes (write_marker_csv: "time,<marker>.x,..." in metres, an
// empty cell where a marker is hidden), the input of examples/track_session.c, which tracks
// it through the C API to the same results as `track --h5`.
io::MarkerRecording track_input_recording(const TrackInput& in, const std::vector<std::string>& marker_names);

struct TrackOutput {
  std::vector<float> p_W;          // [T, M, 3] filled
  std::vector<uint8_t> predicted;  // [T, M]
  std::vector<float> angles;       // [T, J]
  std::vector<float> X_WH;         // [T, 7]
  std::vector<double> R_PB;        // [T, bones, 4] (w, x, y, z)
  std::vector<uint8_t> status;     // [T] TrackStatus
  int64_t tracked = 0, held = 0, no_pose = 0, predicted_samples = 0, corrections = 0;
  // Visible input samples the tracker's outlier test rejected (filled by the predictor
  // instead), in all and per marker; and each marker's visible input samples.
  int64_t outlier_samples = 0;
  std::vector<int64_t> outliers_per_marker, visible_per_marker;  // [M]
  std::vector<double> frame_us;    // [T] wall time of each update
};

// Feeds every frame to tr.update (progress on stderr when `progress`).
TrackOutput replay(runtime::Tracker& tr, const TrackInput& in, bool progress = true);

// Frames per status, markers predicted, visible markers rejected as outliers (the markers
// rejected most, with the likely cause when one is rejected in most of its frames),
// corrections and time per frame, a few lines.
std::string replay_report(const runtime::Tracker& tr, const TrackInput& in, const TrackOutput& out);

// The hand model as a BVH skeleton: every bone a joint with ZXY rotation channels (the root
// also with positions), bones without children or angles as End Sites of their parent;
// one frame per replayed frame.
io::GloveRecording bvh_animation(const hand::HandModel& hand, const TrackInput& in, const TrackOutput& out);

// /markers/p_W holds the filled positions, /markers/visible the input visibility and
// /pred/filled marks the predicted ones (the schema allows a finite hidden position only
// there); markers without any estimate (no pose yet) stay NaN / 0. The input's truth and
// fused angles are kept when they describe the model's joints.
io::Session prediction_session(const runtime::ModelBundle& bundle, const TrackInput& in, const TrackOutput& out,
                           const std::string& created_by);

}  // namespace fingertrack::replay
