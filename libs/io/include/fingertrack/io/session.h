#pragma once
// Session files (HDF5, format version 2; schema in DESIGN.md; version 1 is still read). One recording session:
// markers with visibility, glove orientations, time, and optional truth / fused / pred
// groups. Arrays are row-major and flat, frame-major: markers_p_W[(t * M + m) * 3 + k].
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace fingertrack::io {

// Version 2 stores strings fixed length (version 1: variable length, in HDF5's global
// heap, which libhdf5 1.10 does not read safely from a damaged file) and checksums its
// metadata and chunks; the schema is the same.
constexpr int kSessionFormatVersion = 2;
constexpr int kOldestSessionFormatVersion = 1;

// Where a session's data came from: the simulator (it has /truth) or a recording.
enum class SessionSource { kSimulated, kRecorded };
const char* to_string(SessionSource source);  // "simulated" / "recorded", as in the file
// Throws InputError(where, ...) naming the text and the choices.
SessionSource parse_session_source(const std::string& text, const std::string& where);

struct Session {
  // Root attributes. format_version: the version of the file it was read from;
  // write_session always writes kSessionFormatVersion.
  int format_version = kSessionFormatVersion;
  std::string subject;            // "S1"
  std::string session;            // "S1_03"
  std::string hand = "left";      // "left" / "right"
  double fps = 60.0;
  SessionSource source = SessionSource::kSimulated;
  std::vector<std::string> marker_names;  // M
  std::vector<std::string> sensor_names;  // S (may be 0: markers-only recordings)
  std::vector<std::string> joint_names;   // J
  std::string hand_model;         // hand model config text it was made with
  std::string created_by;         // tool version
  // Optional: the interval (seconds, on /time) in which the subject held the calibration
  // pose, the hand model's rest pose (all angles 0: a flat hand, fingers together), as
  // glove software asks for at the start of a take. NaN = none. Fusion uses it to tell
  // apart what tracking frames alone cannot (a distal sensor's mounting from its tip
  // marker's offset).
  double calibration_pose_begin_s = std::numeric_limits<double>::quiet_NaN();
  double calibration_pose_end_s = std::numeric_limits<double>::quiet_NaN();

  int64_t num_frames = 0;         // T
  std::vector<double> time;               // [T] seconds
  std::vector<float> markers_p_W;         // [T, M, 3] metres, NaN where occluded
  std::vector<uint8_t> markers_visible;   // [T, M] 1 = observed
  std::vector<float> imu_q_WS;            // [T, S, 4] (w, x, y, z); empty when S = 0

  // Optional groups: empty vectors mean "absent from the file".
  std::vector<float> truth_angles;        // [T, J] radians
  std::vector<float> truth_X_WH;          // [T, 7] position + quaternion (w, x, y, z)
  std::vector<float> fused_angles;        // [T, J]
  std::vector<float> fused_X_WH;          // [T, 7]
  std::vector<uint8_t> fused_valid;       // [T]
  std::vector<float> fused_residual;      // [T, 2] marker RMS (m), glove RMS (rad)
  std::vector<float> pred_angles;         // [T, J] runtime output (track); empty when J = 0
  std::vector<float> pred_X_WH;           // [T, 7]
  std::vector<uint8_t> pred_filled;       // [T, M] 1 = predicted

  int num_markers() const { return int(marker_names.size()); }
  int num_sensors() const { return int(sensor_names.size()); }
  int num_joints() const { return int(joint_names.size()); }
  bool has_truth() const { return !truth_angles.empty(); }
  bool has_fused() const { return !fused_angles.empty(); }
  // /pred of a marker-only model (J = 0) has filled markers and a pose but no angles.
  bool has_pred() const { return !pred_filled.empty() || !pred_X_WH.empty() || !pred_angles.empty(); }
  bool has_calibration_pose() const {
    return !std::isnan(calibration_pose_begin_s) || !std::isnan(calibration_pose_end_s);
  }

  // Allocates the mandatory arrays for T frames from the current name lists: time t / fps,
  // markers NaN / invisible, identity IMU. Previous contents are discarded and the
  // optional groups (truth, fused, pred) are cleared, since their old layout may no
  // longer match the names.
  void resize(int64_t frames);
};

// Checks sizes and names against each other; throws InputError(where, ...) naming the
// first inconsistent field. Called by read_session and write_session. Rules:
//  - attributes: format_version 1 or 2, subject and session non-empty, hand left/right,
//    fps in (0, 10000] Hz; names non-empty and unique per list;
//    a calibration pose, when present, has finite begin < end.
//  - mandatory arrays sized for T, M, S (time [T], p_W [T,M,3], visible [T,M],
//    q_WS [T,S,4]); time finite and non-decreasing.
//  - visible is 0/1; visible 1 => all 3 coordinates finite; visible 0 => all 3 NaN
//    (the mask is the truth, NaN is its mirror: a non-NaN hidden marker is an error so
//    that no reader can mistake a stale value for an observation).
//  - q_WS finite with |q| within 1e-3 of 1.
//  - an optional group is present when any of its arrays is non-empty; then all its arrays
//    must have their full size: truth = angles [T,J] + X_WH [T,7], finite, unit quaternion;
//    fused = angles + X_WH + valid [T] 0/1 + residual [T,2], finite where valid = 1 (NaN
//    allowed where valid = 0); pred = angles + X_WH + filled [T,M] 0/1 (NaN allowed: the
//    runtime may have had too few markers); /pred/angles is [T,0], absent in the file, when
//    J = 0 (a marker-only model). /truth and /fused need J > 0.
void validate_session(const Session& s, const std::string& where);

// Which groups read_session loads; skipped groups stay empty, num_frames is always set
// (from the shape of /time). A group absent from the file is simply left empty. With pred
// skipped, /pred/filled is still consulted to validate the filled hidden markers of a
// track output.
struct SessionReadOptions {
  bool markers = true;   // /markers, /time
  bool imu = true;
  bool truth = true;
  bool fused = true;
  bool pred = true;
};

// Throws InputError(path, ...) for a missing file, a file that is not HDF5 or is truncated,
// a missing group/dataset, wrong shape or dtype, unknown format version or names that do
// not match the shapes; the message names the dataset or attribute. Also validates the
// loaded parts (validate_session rules). Mandatory: /time, /markers/*, and /imu/q_WS
// unless sensor_names is empty. Attributes hand_model and created_by may be absent
// (read as ""). Strings may be fixed or variable length; numeric dtypes must match the
// schema exactly (float32 / float64 / uint8, either byte order).
Session read_session(const std::string& path, const SessionReadOptions& options = {});
// Root attributes and num_frames only (the array vectors stay empty): cheap, for manifests
// and listings. Same errors as read_session for the attributes and the /time shape.
Session read_session_info(const std::string& path);
// The frames with start_s <= time < end_s (NaN = open), every loaded group sliced alike;
// times are kept (not shifted to 0). May hold 0 frames.
Session slice_session_time(const Session& s, double start_s, double end_s);
// Writes atomically (temporary name, then rename): chunked, shuffle + gzip. Validates
// first; an invalid session or a failed write never touches an existing file at `path`.
void write_session(const std::string& path, const Session& s);

}  // namespace fingertrack::io
