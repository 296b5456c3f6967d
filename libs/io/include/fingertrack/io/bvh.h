#pragma once
// BVH (Biovision hierarchy) motion files as inertial gloves export them (Axis Neuron /
// Perception Neuron: joints such as LeftHandIndex1): HIERARCHY with ROOT / JOINT / End Site,
// OFFSET, CHANNELS with any order of X/Y/Zrotation and optional X/Y/Zposition, then MOTION
// with Frames, Frame Time and one line of channel values per frame.
//
// Angles are degrees in the file; a joint's local rotation is the product of its channel
// rotations in listed order (Zrotation Xrotation Yrotation -> R = Rz Rx Ry, EulerOrder::ZXY).
// Lengths are converted with metres_per_unit (BVH does not say its unit; Axis Neuron writes
// centimetres). Errors name the file and line.
#include <string>

#include "fingertrack/io/recording.h"

namespace fingertrack::io {

struct BvhReadOptions {
  double metres_per_unit = 0.01;  // length unit of OFFSET and position channels (cm)
  // Throws InputError("BvhReadOptions", ...) naming the field, value and rule.
  void validate() const;
};

GloveRecording read_bvh(const std::string& path, const BvhReadOptions& options = {});
// Parses BVH text held in memory; `source` names it in errors.
GloveRecording bvh_from_string(const std::string& text, const std::string& source,
                               const BvhReadOptions& options = {});

struct BvhWriteOptions {
  double metres_per_unit = 0.01;  // unit written for OFFSET and position channels (cm)
  int decimals = 6;               // digits after the point for channel values, 1..12
  void validate() const;
};

// Writes the skeleton and every frame. Rotations are decomposed into each joint's channel
// order; a rotation a joint's channels cannot express (fewer than three rotation channels)
// or a translation differing from the OFFSET on a joint without position channels is an
// InputError, never a silent loss. Writes atomically.
void write_bvh(const std::string& path, const GloveRecording& g, const BvhWriteOptions& options = {});
std::string bvh_to_string(const GloveRecording& g, const BvhWriteOptions& options = {},
                          const std::string& where = "bvh");

}  // namespace fingertrack::io
