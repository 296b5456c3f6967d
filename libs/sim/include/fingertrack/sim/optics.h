#pragma once
// Optical capture model: cameras around the volume, self-occlusion of the hand (a capsule
// per phalanx, a slab for the palm), the active-LED facing angle, position noise and
// Markov dropouts. A marker is reconstructed when at least `min_cameras` cameras have a
// clear line of sight to it.
//
// Line of sight from a marker to a camera is blocked by any capsule except the segments
// that carry the marker (the link ending at its bone's joint and the links starting
// there) and by the palm slab except for markers on the palm or on a bone attached to it.
// Per frame: one pass over the capsules (world end points and bounding spheres), then per
// marker the cameras in a fixed order until enough see it; no heap allocation.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "fingertrack/hand/hand_model.h"
#include "fingertrack/sim/hand_axes.h"
#include "fingertrack/sim/options.h"
#include "fingertrack/sim/random.h"

namespace fingertrack::sim {

struct Camera {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_W = Eigen::Vector3d::UnitX();  // optical axis (unit)
  double cos_half_fov = 0.5;
  double range_m = 7.0;
};

// The rig of CameraOptions: the rings first (azimuth order), then the listed cameras.
std::vector<Camera> make_cameras(const CameraOptions& options);

// Occluder geometry and per-marker exclusions precomputed from a (subject) model.
struct OcclusionGeometry {
  struct Capsule {
    int from_bone = -1, to_bone = -1;  // joint positions of these bones are the end points
    double radius = 0.0;
  };
  std::vector<Capsule> capsules;       // at most 64
  int palm_bone = -1;                  // -1: no palm slab
  Eigen::Matrix3d R_BP = Eigen::Matrix3d::Identity();  // slab axes in the palm bone frame
  Eigen::Vector3d c_BP = Eigen::Vector3d::Zero();      // slab centre in the palm bone frame
  Eigen::Vector3d half_extent = Eigen::Vector3d::Zero();
  std::vector<uint64_t> marker_excluded;  // per marker, bit i = capsule i never occludes it
  std::vector<uint8_t> marker_on_palm;    // per marker: the palm slab never occludes it
  std::vector<Eigen::Vector3d> normal_B;  // per marker, LED direction in its bone frame
  std::vector<double> cos_facing;         // per marker; <= -1 means no facing test
};
OcclusionGeometry make_occlusion_geometry(const hand::HandModel& model, const HandAxes& axes,
                                          const OpticsOptions& options);

class OpticalModel {
 public:
  // marker_offsets_B: each marker's position in its bone frame as placed this session
  // (the model's p_BM plus placement jitter); empty = the model's p_BM.
  OpticalModel(const hand::HandModel& model, const HandAxes& axes, const OpticsOptions& options,
               const CameraOptions& cameras, double fps,
               std::vector<Eigen::Vector3d> marker_offsets_B = {});

  int num_markers() const { return int(offsets_B_.size()); }
  const std::vector<Camera>& cameras() const { return cameras_; }
  const OcclusionGeometry& geometry() const { return geom_; }
  const std::vector<Eigen::Vector3d>& marker_offsets_B() const { return offsets_B_; }

  // True marker positions (3 x M) from the bone poses of a forward-kinematics pass.
  void true_markers(const hand::HandData& data, Eigen::Matrix3Xd* p_WM) const;
  // Places the occluders for this frame's bone poses; call before camera_count/visible.
  void set_pose(const hand::HandData& data);
  // Cameras with a clear view of marker m at p_W, counting up to `limit` (early out).
  int camera_count(int m, const Eigen::Vector3d& p_W, int limit) const;
  bool segment_blocked(int m, const Eigen::Vector3d& from, const Eigen::Vector3d& to) const;

  // One frame: geometric visibility (when the occlusion model is on), dropouts, noise.
  // p_out: 3 M floats (NaN where missing), visible_out: M flags. Also returns the noise-
  // free positions in p_true when non-null.
  void observe(const hand::HandData& data, Rng& rng, float* p_out, uint8_t* visible_out,
               Eigen::Matrix3Xd* p_true = nullptr);

 private:
  const hand::HandModel& model_;
  OpticsOptions options_;
  std::vector<Camera> cameras_;
  OcclusionGeometry geom_;
  std::vector<Eigen::Vector3d> offsets_B_;
  double p_drop_start_ = 0.0, p_drop_end_ = 1.0;
  // Per-frame scratch.
  std::vector<Eigen::Vector3d> cap_a_, cap_d_, sphere_c_;  // start, a->b, bounding centre
  std::vector<double> cap_len2_, sphere_r2_, cap_r2_;
  Eigen::Matrix3d R_WP_ = Eigen::Matrix3d::Identity();  // palm slab in world
  Eigen::Vector3d c_WP_ = Eigen::Vector3d::Zero();
  std::vector<Eigen::Matrix3d> R_WBm_;  // per marker: its bone's rotation this frame
  Eigen::Matrix3Xd p_true_;
  std::vector<uint8_t> dropout_;
};

}  // namespace fingertrack::sim
