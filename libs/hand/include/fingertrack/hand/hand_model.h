#pragma once
// The hand model: an immutable description (bone tree, degrees of freedom, limits, marker
// and glove-sensor layout) loaded from a TOML config, plus preallocated per-frame data
// for forward kinematics (Pinocchio style: Model is const, Data is reused every frame).
//
// Conventions: metres and radians. The hand (root) frame H is the wrist joint. Each bone B
// has a joint at `offset_P` in its parent's frame; its local rotation is
//   R_PB = R_PB_rest * R_{axis0}(q0) * R_{axis1}(q1) * ...
// over its degrees of freedom in the listed order, angles q taken from the model's angle
// vector starting at `first_dof`. Angle names are "<bone>.<axis>", e.g. "index1.x".
// X_WB(root) = X_WH: the root bone has no offset, rest rotation or DoF. Angles all zero
// is the rest pose. The config format is documented in configs/hand/README.md; the
// templated (autodiff) kinematics live in kinematics.h.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

namespace fingertrack::hand {

struct DofSpec {
  std::string name;     // "index1.x"
  int bone = -1;        // bone it moves
  int axis = 0;         // 0 = x, 1 = y, 2 = z, in the bone's joint frame
  double lower = 0.0;   // limits, radians
  double upper = 0.0;
};

struct BoneSpec {
  std::string name;                 // "index1"; the joint at its base has the same name
  int parent = -1;                  // -1 only for the root (the hand / wrist)
  std::string finger;               // "thumb", "index", "middle", "ring", "pinky" or "" (palm)
  Eigen::Vector3d offset_P = Eigen::Vector3d::Zero();  // joint position in the parent frame
  Eigen::Quaterniond R_PB_rest = Eigen::Quaterniond::Identity();
  int first_dof = 0;                // index of its first angle in the angle vector
  int num_dofs = 0;                 // 0 for end sites (fingertips)
  // Radius (metres) of the capsule around the link from the parent's joint to this
  // bone's joint (e.g. index2's radius is the proximal phalanx's), for occlusion tests;
  // 0 = no capsule (the root).
  double radius = 0.0;
};

struct MarkerSpec {
  std::string name;                 // recording name, e.g. "LMIF"
  int bone = -1;
  Eigen::Vector3d p_BM = Eigen::Vector3d::Zero();  // marker position in its bone frame
  bool alignment = false;           // one of the rigid back-of-hand markers
};

struct SensorSpec {
  std::string name;                 // e.g. "LeftHandIndex1"
  int bone = -1;
  Eigen::Quaterniond R_BS = Eigen::Quaterniond::Identity();  // mounting rotation
};

// Subject variation applied to a model (the simulator's subjects; calibration's unknowns).
// Geometry rule of HandModel::with_shape, with the model's unit axes `length_axis_H`
// (wrist -> fingers) and `width_axis_H` (across the palm), both in the hand frame H:
//  - offsets of the root's children (the palm: MCP and thumb CMC joints) and the
//    positions of markers on the root: the component along length_axis_H is multiplied
//    by length_scale, the component along width_axis_H by width_scale, the remaining
//    (thickness) component is unchanged;
//  - offsets of every other bone (phalanges, fingertip end sites) are multiplied as a
//    whole by length_scale * finger_scale[bone.finger] (1 when the finger is not listed);
//  - markers on non-root bones keep p_BM (their standoff from the bone): they move with
//    their bone's scaled joint, so a fingertip marker at a tip end site moves with the tip;
//  - capsule radii are multiplied by width_scale.
struct HandShape {
  double length_scale = 1.0;  // along the fingers (palm length and phalanges)
  double width_scale = 1.0;   // across the palm
  std::map<std::string, double> finger_scale;  // per finger on top of length_scale
  // Throws InputError(where, ...) for a scale outside (0.5, 2) or an unknown finger name
  // (one of thumb, index, middle, ring, pinky).
  void validate(const std::string& where) const;
};

struct HandData;

class HandModel {
 public:
  // Loads and validates a config; throws InputError naming the file, key and rule.
  static HandModel load(const std::string& path);
  // Same from text; `source` names it in errors (a file path or "session X attribute").
  static HandModel parse(const std::string& toml_text, const std::string& source);

  const std::string& name() const { return name_; }
  const std::string& hand_side() const { return hand_side_; }  // "left" or "right"
  const std::string& config_text() const { return config_text_; }  // as loaded

  const std::vector<BoneSpec>& bones() const { return bones_; }
  const std::vector<DofSpec>& dofs() const { return dofs_; }
  const std::vector<MarkerSpec>& markers() const { return markers_; }
  const std::vector<SensorSpec>& sensors() const { return sensors_; }
  int num_bones() const { return int(bones_.size()); }
  int num_dofs() const { return int(dofs_.size()); }
  int num_markers() const { return int(markers_.size()); }
  int num_sensors() const { return int(sensors_.size()); }

  std::vector<std::string> joint_names() const;   // one per angle, "index1.x"
  std::vector<std::string> marker_names() const;
  std::vector<std::string> sensor_names() const;
  std::vector<int> alignment_markers() const;     // indices of alignment markers
  std::vector<int> sensor_bones() const;          // bone of each sensor
  int root_sensor() const;                         // the sensor on the root bone (-1: none)
  int bone_index(const std::string& name) const;  // -1 when absent
  int marker_index(const std::string& name) const;
  int dof_index(const std::string& name) const;
  int sensor_index(const std::string& name) const;

  // Joint limits, radians, one per angle (lower <= 0 <= upper: the rest pose is valid).
  Eigen::VectorXd lower_limits() const;
  Eigen::VectorXd upper_limits() const;
  // Clamps num_dofs() angles in place to the limits.
  void clamp_to_limits(double* angles) const;

  // Unit axes in H used by with_shape (config [shape] table; defaults -y and +z).
  const Eigen::Vector3d& length_axis_H() const { return length_axis_H_; }
  const Eigen::Vector3d& width_axis_H() const { return width_axis_H_; }

  // Rest-pose marker positions in the hand frame (the object-space template).
  Eigen::Matrix3Xd rest_markers_H() const;
  // A copy with the subject's proportions applied to bone offsets (and the markers that
  // ride on them), by the rule documented at HandShape. config_text() stays the base
  // model's text; shape() returns the shape applied so far (composed multiplicatively).
  HandModel with_shape(const HandShape& shape) const;
  const HandShape& shape() const { return shape_; }

  HandData make_data() const;
  // Poses of every bone, markers and sensors for the root pose X_WH and angles
  // (num_dofs values, radians). No heap allocation: `data` comes from make_data().
  void forward_kinematics(const Eigen::Isometry3d& X_WH, const double* angles,
                          HandData* data) const;

 private:
  friend class HandModelBuilder;
  std::string name_, hand_side_, config_text_;
  std::vector<BoneSpec> bones_;  // parents come before children
  std::vector<DofSpec> dofs_;
  std::vector<MarkerSpec> markers_;
  std::vector<SensorSpec> sensors_;
  Eigen::Vector3d length_axis_H_ = -Eigen::Vector3d::UnitY();
  Eigen::Vector3d width_axis_H_ = Eigen::Vector3d::UnitZ();
  HandShape shape_;
};

struct HandData {
  std::vector<Eigen::Isometry3d> X_WB;      // per bone, joint frame in world
  Eigen::Matrix3Xd p_WM;                    // 3 x markers
  std::vector<Eigen::Quaterniond> R_WS;     // per sensor
};

}  // namespace fingertrack::hand
