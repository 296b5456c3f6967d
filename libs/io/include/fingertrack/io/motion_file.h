#pragma once
// Motion files (HDF5, format "fingertrack-motion" version 1): joint angles of one hand
// model over time, without markers, for the simulator to play (retargeted recordings,
// fused sessions). Layout:
//   /angles  float32 [T, J]  radians, finite
//   /time    float64 [T]     seconds, finite, strictly increasing
//   root attributes: format = "fingertrack-motion", format_version = 1, fps (0, 10000],
//   hand "left" / "right", joint_names [J] (DoF names of the hand model, e.g. "index1.x",
//   non-empty and unique), source (provenance, free text).
#include <cstdint>
#include <string>
#include <vector>

namespace fingertrack::io {

constexpr int kMotionFormatVersion = 1;
inline constexpr const char* kMotionFormat = "fingertrack-motion";

struct MotionClip {
  std::string source;                    // provenance ("retargeted from take.bvh ...")
  double fps = 0;                        // nominal frame rate
  std::string hand;                      // "left" / "right"
  std::vector<std::string> joint_names;  // J DoF names of the hand model
  int64_t num_frames = 0;                // T
  std::vector<float> angles;             // [T, J] radians, frame-major
  std::vector<double> time;              // [T] seconds; empty = t / fps when writing

  int num_joints() const { return int(joint_names.size()); }
};

// Checks the rules above; throws InputError(where, ...) naming the first bad item.
void validate_motion_clip(const MotionClip& clip, const std::string& where);

// Reads and validates; InputError naming the file and the dataset / attribute at fault.
MotionClip read_motion_file(const std::string& path);
// Validates, then writes atomically (an invalid clip never touches an existing file).
void write_motion_file(const std::string& path, const MotionClip& clip);

// For a player bound to a hand model: the clip's column of each of the model's DoFs
// `expected` (in that order). The clip must hold exactly that DoF set (any order);
// otherwise an InputError(where, ...) naming the first DoF that is missing or extra.
std::vector<int> motion_joint_columns(const MotionClip& clip, const std::vector<std::string>& expected,
                                      const std::string& where);

}  // namespace fingertrack::io
