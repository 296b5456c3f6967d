#pragma once
// Session files (HDF5, format version 1; schema in DESIGN.md). One recording session:
// markers with visibility, glove orientations, time, and optional truth / fused / pred
// groups. Arrays are row-major and flat, frame-major: markers_p_W[(t * M + m) * 3 + k].
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack {

constexpr int kSessionFormatVersion = 1;

struct Session {
  // Root attributes.
  int format_version = kSessionFormatVersion;
  std::string subject;            // "S1"
  std::string session;            // "S1_03"
  std::string hand = "left";      // "left" / "right"
  double fps = 60.0;
  std::string source = "simulated";  // "simulated" / "recorded"
  std::vector<std::string> marker_names;  // M
  std::vector<std::string> sensor_names;  // S (may be 0: markers-only recordings)
  std::vector<std::string> joint_names;   // J
  std::string hand_model;         // hand model config text it was made with
  std::string created_by;         // tool version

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
  std::vector<float> pred_angles;         // [T, J] runtime output (track)
  std::vector<float> pred_X_WH;           // [T, 7]
  std::vector<uint8_t> pred_filled;       // [T, M] 1 = predicted

  int num_markers() const { return int(marker_names.size()); }
  int num_sensors() const { return int(sensor_names.size()); }
  int num_joints() const { return int(joint_names.size()); }
  bool has_truth() const { return !truth_angles.empty(); }
  bool has_fused() const { return !fused_angles.empty(); }
  bool has_pred() const { return !pred_angles.empty(); }

  // Allocates the mandatory arrays for T frames (markers NaN / invisible, identity IMU).
  void resize(int64_t frames);
};

// Checks sizes and names against each other; throws InputError(where, ...) naming the
// first inconsistent field. Called by read_session and write_session.
void validate_session(const Session& s, const std::string& where);

struct SessionReadOptions {
  bool markers = true;   // /markers, /time
  bool imu = true;
  bool truth = true;
  bool fused = true;
  bool pred = true;
};

// Throws InputError(path, ...) for a missing group/dataset, wrong shape or dtype, unknown
// format version or names that do not match the shapes.
Session read_session(const std::string& path, const SessionReadOptions& options = {});
// Writes atomically (temporary name, then rename): chunked, shuffle + gzip.
void write_session(const std::string& path, const Session& s);

}  // namespace fingertrack
