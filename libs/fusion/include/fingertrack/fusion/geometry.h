#pragma once
// The numbers fusion works with for one subject: the hand model's topology (bones, degrees
// of freedom, limits) with the subject's calibrated bone offsets, marker positions on
// their bones and glove sensor mountings. HandModel stays the immutable description; a
// HandGeometry starts as a copy of its numbers and calibration refines it.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::fusion {

struct HandGeometry {
  std::vector<Eigen::Vector3d> offset_P;   // per bone: joint position in the parent frame
  std::vector<Eigen::Vector3d> p_BM;       // per marker: position in its bone frame
  std::vector<Eigen::Quaterniond> R_BS;    // per sensor: mounting rotation

  static HandGeometry from_model(const hand::HandModel& model);
};

// Forward kinematics with a geometry (no heap allocation once the outputs are sized).
// Any output may be nullptr. R_WB: num_bones entries; p_WM: 3 x num_markers;
// R_WS: num_sensors entries.
void geometry_fk(const hand::HandModel& model, const HandGeometry& g, const Eigen::Isometry3d& X_WH,
                 const double* angles, std::vector<Eigen::Matrix3d>* R_WB,
                 Eigen::Matrix3Xd* p_WM, std::vector<Eigen::Quaterniond>* R_WS);

// Heading (rotation about world axis `up_axis`) of R: the twist of R about that axis.
double heading_of(const Eigen::Quaterniond& R, int up_axis);

// Glove headings that bring the predicted sensor orientations (pose X_WH, angles) onto
// the observed ones q_obs (num_sensors x (w, x, y, z)) about world up: *shared from the
// root's sensor (the first sensor when none is on the root), head[s] the rest per sensor.
void estimate_headings(const hand::HandModel& model, const HandGeometry& g, int up_axis,
                       const Eigen::Isometry3d& X_WH, const double* angles, const double* q_obs,
                       double* shared, double* head);

}  // namespace fingertrack::fusion
