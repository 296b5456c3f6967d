// `fingertrack motion import`: read a recording by its kind, retarget, write a motion file.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/io/bvh.h"
#include "fingertrack/sim/hand_axes.h"
#include "fingertrack/sim/retarget.h"

namespace fingertrack::sim {

void MotionImportOptions::validate() const {
  const char* w = "motion import";
  FT_CHECK_INPUT(!input.empty(), w, "no input recording given");
  FT_CHECK_INPUT(!hand_model_path.empty(), w, "--hand: the hand model to retarget onto must be given");
  FT_CHECK_INPUT(!output.empty(), w, "--out: the motion file to write must be given");
  FT_CHECK_INPUT(std::isfinite(metres_per_unit) && metres_per_unit > 0, w, "--units ", metres_per_unit,
                 ": must be > 0 metres per unit");
  FT_CHECK_INPUT(std::isfinite(fps) && fps >= 0 && fps <= 10000, w, "--fps ", fps, ": must be in [0, 10000]");
  FT_CHECK_INPUT(std::isfinite(max_rms_direction_error_deg) && max_rms_direction_error_deg > 0 &&
                     max_rms_direction_error_deg <= 180,
                 w, "--max-direction-error-deg ", max_rms_direction_error_deg, ": must be in (0, 180]");
  FT_CHECK_INPUT(!core::same_path(input, output), w, "--out ", output, " names the input");
  retarget.validate();
}

MotionImportSummary import_motion(const MotionImportOptions& o) {
  o.validate();
  core::check_output_file(o.output, o.force);
  const hand::HandModel model = hand::HandModel::load(o.hand_model_path);
  const int flexion = axis_from_name(o.retarget.flexion_axis);
  auto ends_with = [&](const std::string& ext) {
    std::string lower = o.input;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return lower.size() >= ext.size() && lower.compare(lower.size() - ext.size(), ext.size(), ext) == 0;
  };
  MotionImportSummary out;
  SourceMotion motion;
  BoneCorrespondence corr;
  if (ends_with(".bvh")) {
    out.kind = "bvh";
    FT_CHECK_INPUT(!o.bones_path.empty(), "motion import", "--bones: a BVH needs a bone correspondence file");
    io::BvhReadOptions bvh;
    bvh.metres_per_unit = o.metres_per_unit;
    motion = source_motion_from_glove(io::read_bvh(o.input, bvh));
    corr = load_bone_correspondence(o.bones_path);
  } else if (ends_with(".h5") || ends_with(".hdf5")) {
    out.kind = "session";
    hand::HandModel source_model;
    motion = source_motion_from_session(io::read_session(o.input), o.input, flexion, &source_model);
    corr = o.bones_path.empty() ? same_name_correspondence(model, source_model) : load_bone_correspondence(o.bones_path);
  } else if (ends_with(".csv")) {
    out.kind = "angle table";
    FT_CHECK_INPUT(!o.source_hand_model_path.empty(), "motion import",
                   "--source-hand: an angle table needs the hand model whose DoFs its columns name");
    const hand::HandModel source_model = hand::HandModel::load(o.source_hand_model_path);
    motion = source_motion_from_angle_table(o.input, source_model, o.fps, o.degrees, flexion);
    corr = o.bones_path.empty() ? same_name_correspondence(model, source_model) : load_bone_correspondence(o.bones_path);
  } else {
    throw core::InputError(o.input, "unknown kind of recording: expected .bvh, a session .h5 or an angle table .csv");
  }
  FT_CHECK_INPUT(motion.fps > 0, o.input, "cannot tell the frame rate (fewer than 2 frames?)");
  io::MotionClip clip = retarget(motion, corr, model, o.retarget, &out.retarget);
  out.zero_length_end_sites = motion.zero_length_end_sites;
  if (out.retarget.worst_segment_rms_deg > o.max_rms_direction_error_deg) {
    char buf[160];
    std::snprintf(buf, sizeof buf, " %.1f deg RMS over the frames (all segments %.1f deg), above the %.1f deg limit",
                  out.retarget.worst_segment_rms_deg, out.retarget.rms_direction_error_deg,
                  o.max_rms_direction_error_deg);
    throw core::InputError(o.input, "the model's segments cannot follow the recording's: " + out.retarget.worst_segment +
                                  buf +
                                  (motion.zero_length_end_sites.empty()
                                       ? std::string()
                                       : "; " + std::to_string(motion.zero_length_end_sites.size()) +
                                             " End Sites have zero length and were placed along their joint's offset") +
                                  "; check the bone correspondence (" + corr.source + ")");
  }
  io::write_motion_file(o.output, clip);
  const size_t J = size_t(clip.num_joints());
  out.joint_names = clip.joint_names;
  out.duration_s = clip.time.empty() ? 0.0 : clip.time.back() - clip.time.front();
  out.min_angles.assign(J, 0.0f);
  out.max_angles.assign(J, 0.0f);
  for (int64_t t = 0; t < clip.num_frames; ++t)
    for (size_t j = 0; j < J; ++j) {
      const float v = clip.angles[size_t(t) * J + j];
      out.min_angles[j] = t == 0 ? v : std::min(out.min_angles[j], v);
      out.max_angles[j] = t == 0 ? v : std::max(out.max_angles[j], v);
    }
  return out;
}

}  // namespace fingertrack::sim
