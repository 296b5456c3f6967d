#pragma once
// In-memory recordings as the importers produce them, before mapping onto a hand model:
//  - MarkerRecording: optical markers (C3D, Qualisys TSV, CSV), metres, world frame.
//  - GloveRecording: an inertial glove's skeleton and per-frame local rotations (BVH).
// Arrays are flat and frame-major like the session file: p[(t * M + m) * 3 + k].
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::io {

struct MarkerRecording {
  std::vector<std::string> names;  // M, unique
  double rate_hz = 0.0;            // frames per second (> 0)
  std::vector<double> time;        // [T] seconds: the file's time column, else t / rate_hz
  std::vector<float> p;            // [T, M, 3] p_WM, metres; NaN where not visible
  std::vector<uint8_t> visible;    // [T, M] 1 = observed; 0 <=> p is NaN
  std::string source;              // file (or buffer label) it was read from

  int num_markers() const { return int(names.size()); }
  int64_t num_frames() const { return int64_t(time.size()); }
  int marker_index(const std::string& name) const;  // -1 when absent
  // Allocates T frames for the current names: every marker invisible (NaN) and
  // time[t] = t / rate_hz (rate_hz must be set).
  void resize(int64_t frames);
  // Marks marker m at frame t observed at p_W (metres) or missing.
  void set(int64_t t, int m, const Eigen::Vector3f& p_W);
  void set_missing(int64_t t, int m);
  Eigen::Vector3f position(int64_t t, int m) const;
  bool is_visible(int64_t t, int m) const { return visible[size_t(t * num_markers() + m)] != 0; }
};

// Checks sizes, unique non-empty names, rate, finite increasing time, and that NaN and
// visibility agree; throws InputError(where, ...) naming the first broken rule.
void validate_marker_recording(const MarkerRecording& r, const std::string& where);

// The frames with start_s <= time < end_s (NaN = open; both NaN: the recording as it is),
// times kept; the recording's counterpart of slice_session_time (io/session.h). Unlike a
// session, a piece of a recording must hold at least 2 frames: InputError(where, range ...)
// otherwise, where `range` names the fields that set the bounds ("start_s / end_s").
MarkerRecording slice_recording(const MarkerRecording& rec, double start_s, double end_s,
                                const std::string& where, const std::string& range = "start_s / end_s");

// BVH channels as the file names them.
enum class BvhChannel { kXposition, kYposition, kZposition, kXrotation, kYrotation, kZrotation };
const char* to_string(BvhChannel c);
inline bool is_rotation(BvhChannel c) { return c >= BvhChannel::kXrotation; }
inline int channel_axis(BvhChannel c) { return int(c) % 3; }

struct GloveJoint {
  std::string name;            // as in the file, e.g. "LeftHandIndex1"
  int parent = -1;             // index into GloveRecording::joints; -1 for a root
  Eigen::Vector3d offset_P = Eigen::Vector3d::Zero();  // OFFSET, metres, in the parent frame
  std::vector<BvhChannel> channels;                    // CHANNELS in file order
  std::vector<Eigen::Vector3d> end_sites_P;            // End Site OFFSETs, metres

  bool has_position_channels() const;
  int num_rotation_channels() const;
};

struct GloveRecording {
  std::vector<GloveJoint> joints;  // J, parents before children (file order)
  double frame_time_s = 0.0;       // "Frame Time"
  std::vector<double> time;        // [T] seconds, t * frame_time_s
  // Local rotation of each joint in its parent, R_PJ = product of the channel rotations in
  // listed order; identity for joints without rotation channels. (w, x, y, z), w >= 0.
  std::vector<double> q_PJ;        // [T, J, 4]
  // Local translation, metres: the OFFSET, with components replaced by the position
  // channels where the joint has them.
  std::vector<double> p_PJ;        // [T, J, 3]
  std::string source;

  int num_joints() const { return int(joints.size()); }
  int64_t num_frames() const { return int64_t(time.size()); }
  double rate_hz() const { return frame_time_s > 0 ? 1.0 / frame_time_s : 0.0; }
  int joint_index(const std::string& name) const;  // -1 when absent
  std::vector<std::string> joint_names() const;
  // Allocates T frames: identity rotations, translations = offsets, time = t * frame_time.
  void resize(int64_t frames);
  Eigen::Quaterniond rotation(int64_t t, int j) const;
  Eigen::Vector3d translation(int64_t t, int j) const;
};

// Checks the hierarchy (parents before children, unique names, valid channels), sizes,
// finite values and unit quaternions; throws InputError(where, ...).
void validate_glove_recording(const GloveRecording& g, const std::string& where);

// World orientation of every joint, q_WJ = q_W(root) ... q_PJ, (w, x, y, z): [T, J, 4].
std::vector<double> glove_world_rotations(const GloveRecording& g);

}  // namespace fingertrack::io
