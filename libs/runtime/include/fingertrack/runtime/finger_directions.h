#pragma once
// Finger-direction post-processing (reference behaviour): after the joint predictor, each
// finger whose fingertip marker is observed is rotated at its base joint (MCP; thumb1 for the
// thumb) by the smallest rotation that makes the predicted fingertip point at the observed
// one. The rotation is written back into the base joint's angles, so angles, local rotations
// and a BVH stay consistent.
#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"

namespace fingertrack::runtime {

class FingerAligner {
 public:
  struct Finger {
    std::string name;        // "index"
    int base_bone = -1;      // rotated bone (first bone of the finger)
    int tip_marker = -1;     // index into the input marker order
    int tip_marker_model = -1;  // index into the hand model's markers
    bool correctable = false;
    std::string why_not;     // when not correctable
    core::EulerOrder order = core::EulerOrder::XYZ;  // of the base bone's 3 angles
  };

  // input_markers: marker order of the positions passed to apply(). The model must outlive
  // the aligner. Fingers are found from the bone tree: for each finger the marker on its
  // deepest bone is the tip marker; the finger's first bone must have 3 angles about distinct
  // axes to take an arbitrary rotation (otherwise the finger is listed as not correctable).
  FingerAligner(const hand::HandModel& model, const std::vector<std::string>& input_markers);

  const std::vector<Finger>& fingers() const { return fingers_; }
  int num_correctable() const;

  // X_WH, angles (model dof order, radians): the pose; data: its forward kinematics on entry,
  // updated on return. p_W_obs: 3 floats per input marker; observed: 1 per input marker.
  // max_angle_rad clamps each rotation. Returns the number of fingers rotated. No allocation.
  int apply(const Eigen::Isometry3d& X_WH, const float* p_W_obs, const uint8_t* observed,
            double max_angle_rad, double* angles, hand::HandData* data) const;

  // The model's forward kinematics (HandModel::forward_kinematics) as the runtime runs it per
  // frame: the same steps with fast_trig.h's sin / cos (within 2 ulp of libm's: the poses
  // agree to ~1e-15) and the rest rotations as matrices. apply() refreshes `data` with it.
  void forward_kinematics(const Eigen::Isometry3d& X_WH, const double* angles,
                          hand::HandData* data) const;

 private:
  // forward_kinematics of the bones with moved[b] (nullptr: all) and their markers and
  // sensors; the other bones are kept (a moved bone's parent must be current).
  void update_poses(const Eigen::Isometry3d& X_WH, const double* angles, const bool* moved,
                    hand::HandData* data) const;
  const hand::HandModel* model_;
  std::vector<Finger> fingers_;
  std::vector<Eigen::Matrix3d> R_PB_rest_;  // per bone
};

}  // namespace fingertrack::runtime
