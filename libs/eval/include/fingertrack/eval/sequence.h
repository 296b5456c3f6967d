#pragma once
// One session as the evaluation sees it: a stream of frames with the recorded marker
// positions (the truth where a frame is complete), the recorded visibility, and the true
// joint angles where known. Everything in double precision, metres and radians.
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::io {
struct Session;
}

namespace fingertrack::eval {

// Which angles are the joint ground truth.
enum class AngleSource {
  kAuto,   // /truth/angles when present (simulated), else /fused/angles where fused_valid
  kTruth,  // /truth/angles; a session without it is an error
  kFused,  // /fused/angles where /fused/valid; a session without it is an error
};
AngleSource parse_angle_source(const std::string& text, const std::string& where);
const char* to_string(AngleSource source);

struct EvalSequence {
  std::string name;      // session name (or file) for messages and tables
  std::string subject;
  double fps = 0.0;
  int64_t num_frames = 0;
  std::vector<std::string> marker_names;  // M
  std::vector<std::string> joint_names;   // J (may be 0 when no angles are known)
  std::string hand_model_text;            // the session's hand model config, may be empty

  std::vector<double> time;          // [T] seconds
  std::vector<double> p_W;           // [T, M, 3] recorded, NaN where not visible
  std::vector<uint8_t> visible;      // [T, M] recorded visibility
  std::vector<uint8_t> complete;     // [T] all M markers visible: the marker truth exists
  std::vector<double> angles;        // [T, J] true angles, radians; empty when unknown
  std::vector<uint8_t> angles_valid; // [T]
  std::string angle_source;          // "truth", "fused" or "" (none)
  // [J] finger of each angle from the hand model's BoneSpec::finger ("" = palm); empty when
  // the session has no (parsable) hand model: the metrics then use the name prefix.
  std::vector<std::string> joint_fingers;

  int num_markers() const { return int(marker_names.size()); }
  int num_joints() const { return int(joint_names.size()); }
  int64_t num_complete() const;
  bool has_angles() const { return !angles.empty(); }
  const double* frame_p_W(int64_t t) const { return p_W.data() + t * 3 * num_markers(); }
  const uint8_t* frame_visible(int64_t t) const { return visible.data() + t * num_markers(); }
};

// Converts a session (already validated by read_session). `where` names it in errors.
// A marker counts as visible only when its flag is 1 AND its position is finite: a file
// claiming a NaN marker is visible is an error.
EvalSequence sequence_from_session(const io::Session& session, AngleSource angles,
                                   const std::string& where);

}  // namespace fingertrack::eval
