#pragma once
// Replay of recorded joint angles (a glove's BVH) as the simulator's finger motion, through
// a mapping config (configs/sim/replay_*.toml) from BVH joint + channel to model DoF:
//
//   [[channel]]
//   joint = "LeftHandIndex1"     # BVH joint
//   channel = "Yrotation"        # one of its rotation channels
//   dof = "index1.y"             # hand-model DoF
//   sign = -1.0                  # optional, default 1
//   offset_deg = 0.0             # optional: model angle = sign * channel angle + offset
//
// The BVH's local rotations are decomposed into each joint's own channel order, so a
// channel value is what the file holds for it. DoFs nothing maps to stay 0 (rest).
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/recording.h"
#include "fingertrack/sim/motion.h"

namespace fingertrack::sim {

struct ChannelMap {
  std::string joint, channel, dof;
  double sign = 1.0, offset_deg = 0.0;
};
struct ReplayMapping {
  std::string source;
  std::vector<ChannelMap> channels;
};
ReplayMapping load_replay_mapping(const std::string& path);
ReplayMapping parse_replay_mapping(const std::string& toml_text, const std::string& source);

// Plain angle table: one column per "<joint>.<channel>" (e.g. "LeftHandIndex1.Yrotation").
struct AngleTable {
  std::string source;
  double fps = 0.0;
  std::vector<std::string> columns;
  int64_t num_frames = 0;
  std::vector<double> values_deg;  // [T, C]
};
// The rotation channels of every joint, decomposed from the recording's rotations.
AngleTable angle_table_from_glove(const io::GloveRecording& glove);

struct MappedAngles {
  double fps = 0.0;
  int64_t num_frames = 0;
  std::vector<double> angles;   // [T, J] radians, inside the limits
  int64_t clamped_values = 0;   // samples that were outside a limit and clamped
};
// Throws InputError(mapping.source, ...) naming the entry: unknown DoF, a column the
// table lacks, a DoF mapped twice.
MappedAngles map_angles(const AngleTable& table, const ReplayMapping& mapping,
                        const hand::HandModel& model);

// Samples [T, J] angles at `t_s` seconds of a clip at `fps`, played forward then backward
// (ping-pong, so the motion never jumps), linearly interpolated; T >= 1. Shared by the
// replay and the motion-file player.
void sample_ping_pong(const double* angles, int64_t T, int J, double fps, double t_s, double* q);

// Plays mapped angles at the simulator's rate (linear interpolation), forward then
// backward so the motion never jumps, from a start offset in seconds.
class ReplaySource : public AngleGenerator {
 public:
  ReplaySource(const MappedAngles& angles, int num_dofs, double fps, double start_s);
  void next(double* angles) override;

 private:
  const MappedAngles& data_;
  int J_;
  double dt_, t_;
};

}  // namespace fingertrack::sim
