#pragma once
// Inertial glove model: one world orientation per glove sensor, as the glove reports it.
//   q_WS_reported = Rz(heading_s(t)) * R_WB(glove skeleton, true angles) * R_BS * M_s * exp(n)
// M_s: mounting misalignment, constant per session (a subject part for how the glove fits
// this hand, and a per-session re-donning part); heading_s: the constant glove-world
// offset, the sensor's gyro-bias drift (bias initial value and random walk) integrated
// about the world vertical (z), and magnetic disturbances (a heading offset common to all
// sensors that builds up, holds and recovers over seconds); n: white noise per axis.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/random.h"

namespace fingertrack::sim {

class InertialModel {
 public:
  // subject_mount_deg: std (per axis) of the subject's constant glove-fit misalignment,
  // drawn from subject_rng; the per-session part and everything else from session_rng.
  InertialModel(const hand::HandModel& glove, const ImuOptions& options, double fps,
                double subject_mount_deg, Rng& subject_rng, Rng& session_rng);

  int num_sensors() const { return int(mount_.size()); }
  // One frame: `glove_data` is forward kinematics of the glove skeleton at the true root
  // pose and angles. Writes S quaternions (w, x, y, z), w >= 0, to q_out.
  void observe(const hand::HandData& glove_data, Rng& rng, float* q_out);

  // Hidden truth, for tests and diagnostics.
  const std::vector<Eigen::Quaterniond>& mount_error() const { return mount_; }  // M_s
  double heading_rad(int s) const;       // current total heading error of sensor s
  double disturbance_rad() const { return disturbance_; }

 private:
  void step_disturbance(Rng& rng);
  ImuOptions options_;
  double dt_;
  std::vector<Eigen::Quaterniond> mount_;
  std::vector<double> bias_, drift_, dist_gain_;  // rad/s, rad, per-sensor disturbance share
  double offset_ = 0.0, disturbance_ = 0.0;
  // Active disturbance: time since start and its profile.
  bool dist_active_ = false;
  double dist_t_ = 0.0, dist_amp_ = 0.0, dist_rise_ = 1.0, dist_hold_ = 0.0, dist_recover_ = 1.0;
};

}  // namespace fingertrack::sim
