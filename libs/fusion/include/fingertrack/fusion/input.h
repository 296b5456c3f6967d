#pragma once
// A session's measurements in the hand model's order and in double precision: what the
// calibration and the tracker consume.
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"

namespace fingertrack::fusion {

struct FusionInput {
  int64_t num_frames = 0;         // T
  int num_markers = 0;            // M = model markers
  int num_sensors = 0;            // S = model sensors, or 0 for a markers-only session
  double fps = 0.0;
  std::vector<double> time;       // [T]
  std::vector<double> p_W;        // [T, M, 3], model marker order; NaN where invisible
  std::vector<uint8_t> visible;   // [T, M]
  std::vector<double> q_WS;       // [T, S, 4] (w, x, y, z), model sensor order
  // Frames [pose_begin, pose_end) in which the calibration pose (the model's rest pose) was
  // held; empty when the session declares none.
  int64_t pose_begin = 0, pose_end = 0;
  bool has_pose() const { return pose_end > pose_begin; }

  bool has_glove() const { return num_sensors > 0; }
  const double* markers(int64_t t) const { return &p_W[size_t(t) * size_t(num_markers) * 3]; }
  const uint8_t* visibility(int64_t t) const { return &visible[size_t(t) * size_t(num_markers)]; }
  const double* glove(int64_t t) const {
    return num_sensors > 0 ? &q_WS[size_t(t) * size_t(num_sensors) * 4] : nullptr;
  }
};

// Maps the session's marker and sensor names onto the model's. Every model marker must be
// in the session; the session's sensors must cover every model sensor, or the session
// must have none (markers-only fusion). Throws InputError(where, ...) naming what is
// missing, or the first frame with a visible non-finite marker / a non-finite quaternion,
// or a declared calibration pose that covers no frame.
// with_pose = false ignores the session's calibration pose (and any error in it).
FusionInput make_fusion_input(const io::Session& s, const hand::HandModel& model, const std::string& where,
                              bool with_pose = true);

// Frames with the glove stream shifted by `shift_s` (t_marker = t_glove + shift_s),
// slerped; frames the shifted glove does not cover keep their nearest covered sample.
void shift_glove(FusionInput* in, double shift_s);

}  // namespace fingertrack::fusion
