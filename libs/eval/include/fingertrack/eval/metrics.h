#pragma once
// Error metrics of the evaluation, as pure functions and accumulators.
//
// Joint angles (radians in, degrees out): for every scored (frame, angle) pair the error is
// the difference wrapped to (-pi, pi]; RMSE = sqrt(mean e^2), MAE = mean |e|, pooled over
// the samples of the group (overall, one DoF, one joint = all DoFs of one bone, one finger).
// Pooling over the 26 angles is what the reference's Keras figure was (mean over outputs
// and frames of the squared error in units of 180 degrees, then sqrt * 180).
//
// Markers (metres in, centimetres out), e = p_pred - p_true, two families, both reported:
//  - Euclidean (ours, the headline): RMSE = sqrt(mean over samples of |e|^2),
//    MAE = mean over samples of |e| (the 3D distance).
//  - Per coordinate (the reference's Keras figure): RMSE = sqrt(mean over samples and the
//    x,y,z coordinates of e_k^2) = Euclidean RMSE / sqrt(3); MAE = mean |e_k|.
// and over two sample sets: occluded markers only (the honest figure: what the predictor
// had to fill) and all markers including the visible ones (what the reference printed: its
// autoencoder re-predicts visible markers too; methods that pass visible markers through
// score 0 there, which dilutes the figure).
#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace fingertrack::eval {

// Summary of a set of non-negative errors (already in report units).
struct ErrorStats {
  int64_t count = 0;
  double rmse = 0.0;
  double mae = 0.0;
  double max = 0.0;
  double median = 0.0;  // only when samples were kept, else NaN
  double p95 = 0.0;     // likewise
};

// Running sums of |e| and e^2; optionally keeps the samples for percentiles / CDFs.
class ErrorAccumulator {
 public:
  explicit ErrorAccumulator(bool keep_samples = false) : keep_(keep_samples) {}
  void add(double error);  // |error| is used
  void merge(const ErrorAccumulator& other);
  int64_t count() const { return count_; }
  // `scale` converts to report units (e.g. kDegPerRad, kCmPerM).
  ErrorStats stats(double scale = 1.0) const;
  const std::vector<float>& samples() const { return samples_; }
  bool keeps_samples() const { return keep_; }

 private:
  bool keep_;
  int64_t count_ = 0;
  double sum_abs_ = 0.0, sum_sq_ = 0.0, max_ = 0.0;
  std::vector<float> samples_;
};

// Both marker error families over one sample set.
class MarkerErrorAccumulator {
 public:
  explicit MarkerErrorAccumulator(bool keep_samples = false)
      : euclid_(keep_samples), coord_(false) {}
  // e: the 3D error p_pred - p_true, metres.
  void add(const double* e);
  void merge(const MarkerErrorAccumulator& other);
  int64_t count() const { return euclid_.count(); }
  ErrorStats euclidean(double scale = 1.0) const { return euclid_.stats(scale); }
  ErrorStats per_coordinate(double scale = 1.0) const { return coord_.stats(scale); }
  const std::vector<float>& distance_samples() const { return euclid_.samples(); }

 private:
  ErrorAccumulator euclid_;  // one sample per marker: |e|
  ErrorAccumulator coord_;   // three samples per marker: e_x, e_y, e_z
};

// "index1.x" -> "index1"; a name without '.' is its own joint.
std::string joint_of_dof(const std::string& dof_name);
// Finger of a joint name by its prefix: the leading letters, lower-cased, after an optional
// side prefix ("l_", "r_", "left", "right"): "index1" -> "index", "l_thumb2" -> "thumb",
// "wrist" -> "wrist". Used when no hand model supplies BoneSpec::finger.
std::string finger_of_joint(const std::string& joint_name);

struct JointErrorBreakdown {
  ErrorStats overall;                      // degrees
  std::vector<std::string> dof_names;
  std::vector<ErrorStats> per_dof;         // in dof_names order
  std::vector<std::string> joint_names;    // first-appearance order
  std::vector<ErrorStats> per_joint;
  std::vector<std::string> finger_names;   // first-appearance order
  std::vector<ErrorStats> per_finger;
};

// Per-angle, per-joint and per-finger accumulation of joint angle errors.
class JointErrorAccumulator {
 public:
  // dof_names: J angle names; finger_of_dof: J finger names, or empty to derive them from
  // the names (finger_of_joint). keep_samples keeps the overall samples (CDF).
  JointErrorAccumulator(std::vector<std::string> dof_names,
                        std::vector<std::string> finger_of_dof = {}, bool keep_samples = false);
  // One frame: J predicted and true angles (radians); valid (J values, or nullptr for all)
  // says which angles are scored.
  void add_frame(const double* pred, const double* truth, const uint8_t* valid = nullptr);
  void merge(const JointErrorAccumulator& other);
  int64_t count() const { return overall_.count(); }
  int num_dofs() const { return int(dof_names_.size()); }
  JointErrorBreakdown breakdown() const;  // degrees
  const ErrorAccumulator& overall() const { return overall_; }

 private:
  std::vector<std::string> dof_names_;
  std::vector<int> joint_of_, finger_of_;
  std::vector<std::string> joints_, fingers_;
  ErrorAccumulator overall_;
  std::vector<ErrorAccumulator> per_dof_, per_joint_, per_finger_;
};

// Convenience for tests and small inputs: T frames of J angles, frame-major.
JointErrorBreakdown joint_errors(const std::vector<double>& pred, const std::vector<double>& truth,
                                 const std::vector<std::string>& dof_names);

// Marker error of T frames of M markers (frame-major, [T, M, 3], metres).
// occluded: [T, M], 1 = the method had to fill this sample. Samples whose prediction is not
// finite are not scored and counted in `unpredicted`.
struct MarkerErrorSummary {
  ErrorStats occluded_euclidean, occluded_per_coordinate;  // centimetres
  ErrorStats all_euclidean, all_per_coordinate;            // centimetres
  int64_t unpredicted = 0;
};
MarkerErrorSummary marker_errors(const std::vector<double>& pred, const std::vector<double>& truth,
                                 const std::vector<uint8_t>& occluded, int num_markers);

// Fractions of samples at or below each threshold (empirical CDF at given points).
std::vector<double> empirical_cdf(std::vector<float> samples, const std::vector<double>& at);

}  // namespace fingertrack::eval
