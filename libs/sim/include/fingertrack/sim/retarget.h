#pragma once
// Retargeting by geometry: recorded hand motion (a BVH skeleton, a session of another hand
// model, an angle table of a hand model) -> the angles of a hand model. The only input
// besides the recording is a bone correspondence (model bone <- source joint):
//
//   hand = "right"            # optional: the source's chirality when it is a bare skeleton
//                             # (BVH); by default told from the motion (fingers flex palmar)
//   [bones]
//   hand = "RightHand"        # the model's root (wrist) <- the source's wrist joint
//   index1 = "RightHandIndex1"
//   index_tip = "RightHandIndex3/end"   # "<joint>/end": that joint's (first) End Site
//
// Angles come from joint positions only: the source's forward kinematics gives where its
// joints are, so rest rotations baked into channels, channel orders, Euler wrap and length
// units do not matter. Per frame, both hands get an anatomical frame built the same way
// from corresponding joints (wrist -> mean knuckle = length, little -> index knuckle =
// width, their cross product); a source of the other chirality is mirrored through its
// palm plane. Then each finger chain's DoFs are solved (least squares, warm-started) so
// that the model's segments between mapped joints point where the source's do; twist-like
// DoFs are told by how the chain bends (a straight chain leaves them at 0 by a tiny
// regularization). Palm DoFs and DoFs of unmapped chains stay 0. Results are clamped into
// the model's limits and the clamps counted.
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/motion_file.h"
#include "fingertrack/io/recording.h"
#include "fingertrack/io/session.h"

namespace fingertrack::sim {

struct BoneCorrespondence {
  std::string source;                       // file, for messages
  std::string hand;                         // "", "left", "right": source chirality override
  std::map<std::string, std::string> bones; // model bone -> source joint
};
BoneCorrespondence load_bone_correspondence(const std::string& path);
BoneCorrespondence parse_bone_correspondence(const std::string& toml_text, const std::string& source);
// Model bone name -> the same name, for every bone both models have (sessions of a hand
// model with the same bone names need no file).
BoneCorrespondence same_name_correspondence(const hand::HandModel& model, const hand::HandModel& source_model);

// Recorded motion as joint positions (any unit, any frame).
struct SourceMotion {
  std::string source;                    // file, for messages and provenance
  double fps = 0;
  std::vector<double> time;              // [T] seconds
  std::vector<std::string> joint_names;  // N
  std::vector<double> p;                 // [T, N, 3]
  std::string hand;                      // label of the recording ("" unknown)
  // +1 right, -1 left chirality (from a hand model's geometry), 0: unknown (a skeleton).
  int chirality = 0;
  // BVH End Sites of zero length (game-engine exports) that were placed along their joint's
  // own offset instead ("<joint>/end" names).
  std::vector<std::string> zero_length_end_sites;

  int num_joints() const { return int(joint_names.size()); }
  int64_t num_frames() const { return int64_t(time.size()); }
  int joint_index(const std::string& name) const;
};

// BVH: world positions of every joint by its channels' FK, plus "<joint>/end" for the
// first End Site of each joint that has one. An End Site of zero length (shorter than
// kZeroEndSiteM) tells no direction; it is placed at the joint's own OFFSET in the joint's
// frame, so the leaf segment turns with the joint's own rotation and continues the incoming
// segment when that rotation is zero (the skeleton's offset pose, or exporters whose bones
// run along one local axis).
constexpr double kZeroEndSiteM = 1e-6;
SourceMotion source_motion_from_glove(const io::GloveRecording& glove);
// Bone positions of `model` (root at the origin) for angles [T, J]; frames where
// valid[t] == 0 are left out (empty valid: all frames).
SourceMotion source_motion_from_angles(const hand::HandModel& model, const std::vector<double>& time,
                                       const std::vector<float>& angles, const std::vector<uint8_t>& valid,
                                       const std::string& source, int flexion_axis);
// A session's fused angles (truth when it has no fused group) through its own hand model
// (attribute hand_model); InputError naming the file and attribute when it has neither.
SourceMotion source_motion_from_session(const io::Session& session, const std::string& path, int flexion_axis,
                                        hand::HandModel* source_model = nullptr);
// An angle table (CSV: a header of DoF names of `model`, optional first column "time" in
// seconds, one row per frame, radians unless `degrees`).
SourceMotion source_motion_from_angle_table(const std::string& path, const hand::HandModel& model, double fps,
                                            bool degrees, int flexion_axis);

struct RetargetOptions {
  std::string flexion_axis = "y";  // model's finger flexion axis (positive toward the palm)
  // Throws InputError("RetargetOptions", ...) naming the field.
  void validate() const;
};

struct RetargetSummary {
  int64_t frames = 0;
  int mapped_bones = 0;
  bool mirrored = false;          // source and model of other chiralities
  int source_chirality = 0;       // +1 right, -1 left
  int64_t clamped_values = 0;     // samples more than 2e-4 rad outside a limit (all are clamped)
  std::vector<int64_t> clamped_per_dof;  // [J]
  std::vector<std::string> unobserved_dofs;  // DoFs no mapped joint constrains (left at 0)
  double max_direction_error_deg = 0;  // worst segment direction mismatch after solving
  double rms_direction_error_deg = 0;  // over all segments and frames
  // The segment (model bones "a -> b") with the largest RMS mismatch over the frames: one
  // segment the model cannot follow hides in the overall RMS of a dozen.
  std::string worst_segment;
  double worst_segment_rms_deg = 0;
};

// Throws InputError(correspondence.source, ...) naming the bone for an unknown model bone
// or a source joint the recording lacks, and when the mapping cannot define the hand frame
// (the root and the first joints of two fingers other than the thumb must be mapped).
io::MotionClip retarget(const SourceMotion& motion, const BoneCorrespondence& correspondence,
                    const hand::HandModel& model, const RetargetOptions& options, RetargetSummary* summary);

}  // namespace fingertrack::sim

namespace fingertrack::sim {

// `fingertrack motion import`: one recording -> one motion file for `model`.
struct MotionImportOptions {
  std::string input;              // .bvh, a session .h5, or a .csv angle table
  std::string hand_model_path;    // the model the motion is for
  std::string bones_path;         // correspondence TOML; "" for a session whose model has the same bone names
  std::string source_hand_model_path;  // angle tables: the model whose DoFs the columns name
  std::string output;             // motion file (.h5)
  double metres_per_unit = 0.01;  // BVH length unit (only directions are used; any > 0 works)
  double fps = 0.0;               // angle tables without a time column
  bool degrees = false;           // angle tables in degrees
  // Refuse (InputError naming the input, nothing written) when a retargeted segment points
  // further than this from the source's, RMS over the frames (RetargetSummary::
  // worst_segment_rms_deg): a wrong correspondence, or a skeleton whose joints do not say
  // where its bones point. Faithful imports measure below 0.1 deg
  // (docs/results/observability.md).
  double max_rms_direction_error_deg = 10.0;
  RetargetOptions retarget;
  bool force = false;             // overwrite the output
  // Throws InputError("motion import", ...) naming the option.
  void validate() const;
};

struct MotionImportSummary {
  std::string kind;               // "bvh", "session", "angle table"
  RetargetSummary retarget;
  double duration_s = 0.0;
  std::vector<std::string> joint_names;
  std::vector<float> min_angles, max_angles;  // [J] over the clip, radians
  std::vector<std::string> zero_length_end_sites;  // SourceMotion's, for the report
};

// Reads the input by its kind (extension; .h5 = session), retargets and writes the motion
// file atomically (checked before any work: check_output_file).
MotionImportSummary import_motion(const MotionImportOptions& options);

}  // namespace fingertrack::sim
