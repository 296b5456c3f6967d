#pragma once
// How well a marker layout determines each joint angle (`fingertrack model check`).
//
// Over poses drawn uniformly within the joint limits (seeded), the marker Jacobian
// J = d(marker positions in the hand frame H)/d(angles) comes from the model's forward
// kinematics (analytic: dp/dq = axis x (p - joint)). Per DoF j and pose, the sensitivity is
// the norm of J's column j after projecting out the span of the other columns: the marker
// motion that no other DoF can explain. For isotropic marker noise sigma, sigma / sensitivity
// is the angle's standard deviation of a least-squares fit (Cramer-Rao), so a DoF the markers
// cannot tell apart from other DoFs (PIP vs DIP flexion with only a fingertip marker) has
// sensitivity 0 however much it moves the markers. Columns of DoFs that share no marker are
// orthogonal, so the analysis runs per group of DoFs that share markers (a finger, as a rule).
//
// Candidates for one added marker: on every bone with DoFs and a child, on the segment from
// its joint to the child's joint, at the midpoint and at the distal end, on the dorsal side
// (opposite to where the bone's widest-range DoF moves the segment: flexion, "positive toward
// the palm") at the model's marker standoff (the median distance of its finger markers from
// their segment axes; 10 mm without any), at least 2 mm outside the segment's capsule.
// They are ranked by how much they raise the layout score, the sum over DoFs of
// min(1, sensitivity / good sensitivity) (each DoF counts 1 once it is "good").
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "fingertrack/hand/hand_model.h"

namespace fingertrack::hand {

struct ObservabilityOptions {
  int num_poses = 200;           // poses drawn uniformly within the limits
  uint64_t seed = 1;
  double marker_noise_m = 0.001;  // isotropic marker noise behind the precision figures
  double good_deg = 2.0;         // precision at that noise: <= good_deg "good",
  double poor_deg = 10.0;        //   <= poor_deg "weak", worse "poor"
  int candidates = 3;            // best added markers to report (0 = none evaluated)
  // Throws InputError("observability options", ...) naming the field: num_poses in
  // [1, 100000], marker_noise_m in (0, 0.1], 0 < good_deg <= poor_deg, candidates >= 0.
  void validate() const;
};

struct DofObservability {
  std::string name;
  double median_m_per_rad = 0.0;  // sensitivity, median over poses
  double p10_m_per_rad = 0.0;     // its 10th percentile (the worse poses)
  double unobserved_fraction = 0.0;  // poses where the sensitivity is (numerically) zero
  double precision_deg = 0.0;     // noise / median sensitivity; infinity when that is 0
  std::string grade;              // "good", "weak", "poor", "unobserved" (at most poses)
  // For weak, poor and unobserved DoFs: the DoFs whose columns explain most of its column
  // (in at least half of the poses), most often first.
  std::vector<std::string> confused_with;
};

struct DofGroupRank {
  std::vector<int> dofs;  // DoFs that share markers
  int median_rank = 0;    // rank of their Jacobian block, median over poses
  int min_rank = 0, max_rank = 0;
};

struct MarkerCandidate {
  std::string label;       // "index2 midpoint (segment index2 -> index3)"
  int bone = -1;
  Eigen::Vector3d p_BM = Eigen::Vector3d::Zero();    // in the bone frame
  Eigen::Vector3d p_H_rest = Eigen::Vector3d::Zero();  // rest position in H
  double score_gain = 0.0;  // layout score with it minus without
  std::vector<DofObservability> changed;  // DoFs whose grade improves, with the marker added
};

struct ObservabilitySummary {
  ObservabilityOptions options;
  std::vector<DofObservability> dofs;   // per DoF of the model
  std::vector<DofGroupRank> groups;
  int num_dofs = 0;
  int median_rank = 0, min_rank = 0, max_rank = 0;  // of the whole Jacobian over poses
  double median_min_singular_m_per_rad = 0.0;       // its smallest singular value, median
  double score = 0.0;                   // sum over DoFs of min(1, sensitivity / good)
  int num_candidates = 0;               // how many candidate places were tried
  double standoff_m = 0.0;              // standoff used for the candidates
  std::vector<MarkerCandidate> best;    // best first, at most options.candidates
  std::string to_text(const HandModel& model) const;  // the report printed by model check
};

ObservabilitySummary layout_observability(const HandModel& model, const ObservabilityOptions& options = {});

// The analytic marker Jacobian at one pose: 3 rows per point (p_B on bone, positions in H
// with the root at identity), one column per DoF. Exposed for tests.
Eigen::MatrixXd point_jacobian_H(const HandModel& model, const double* angles, const std::vector<int>& bones,
                                 const std::vector<Eigen::Vector3d>& p_B);

}  // namespace fingertrack::hand
