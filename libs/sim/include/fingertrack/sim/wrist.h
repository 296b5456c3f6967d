#pragma once
// Wrist (hand root) trajectory through the capture volume: random waypoints (position
// uniform in the volume box, orientation from realistic heading / pitch / pronation
// ranges) joined by minimum-jerk segments, plus low-frequency sinusoidal wobble so the
// hand never stands perfectly still. World frame: z up.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include "fingertrack/sim/hand_axes.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/random.h"

namespace fingertrack::sim {

// Hand orientation from anatomical angles (degrees): yaw = fingers' heading about world z,
// pitch = fingers up (+), roll = pronation/supination, 0 palm down, 90 palm sideways with
// the thumb up, 180 palm up.
Eigen::Matrix3d hand_orientation(const HandAxes& axes, double yaw_deg, double pitch_deg,
                                 double roll_deg);

class WristTrajectory {
 public:
  WristTrajectory(const WristOptions& options, const HandAxes& axes, uint64_t seed);
  // Pose at the next frame (t advances by dt each call; the first call returns t = 0).
  Eigen::Isometry3d next(double dt);

 private:
  void new_waypoint();
  WristOptions options_;
  HandAxes axes_;
  Rng rng_;
  double t_ = 0.0, seg_t_ = 0.0, seg_len_ = 1.0;
  bool started_ = false;
  Eigen::Vector3d p0_ = Eigen::Vector3d::Zero(), p1_ = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q0_ = Eigen::Quaterniond::Identity(), q1_ = Eigen::Quaterniond::Identity();
  // Wobble: two sinusoids per position axis and per rotation axis.
  double freq_[12], phase_[12];
};

}  // namespace fingertrack::sim
