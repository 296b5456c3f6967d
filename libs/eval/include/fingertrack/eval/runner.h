#pragma once
// Runs a method through occluded streams and scores it.
//
// For every frame of every sequence the method sees the recorded markers minus the ones the
// scenario hides (NaN position AND visible = 0), in time order, causally. Marker outputs are
// scored on complete frames (where every marker's truth is recorded); joint outputs on frames
// whose true angles are valid.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fingertrack/eval/baselines.h"
#include "fingertrack/eval/metrics.h"
#include "fingertrack/occlusion/scenario.h"
#include "fingertrack/eval/sequence.h"

namespace fingertrack::eval {

// A streaming method: fills markers, estimates joint angles, or both.
class StreamMethod {
 public:
  virtual ~StreamMethod() = default;
  virtual std::string name() const = 0;
  virtual bool outputs_markers() const = 0;
  virtual bool outputs_joints() const = 0;
  // New stream. Throws InputError when the sequence's layout does not fit the method (naming
  // the marker / joint names that differ).
  virtual void reset(const EvalSequence& sequence) = 0;
  // One frame. out_p_W: 3M in the sequence's marker order (when outputs_markers);
  // out_angles: J radians in the sequence's joint order (when outputs_joints). NaN = no
  // estimate for that value.
  virtual void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W,
                    double* out_angles) = 0;
};

// Wraps a MarkerFiller (which is built for one marker count) as a StreamMethod.
class FillerMethod final : public StreamMethod {
 public:
  explicit FillerMethod(std::unique_ptr<MarkerFiller> filler, std::string label = "");
  std::string name() const override { return label_; }
  bool outputs_markers() const override { return true; }
  bool outputs_joints() const override { return false; }
  void reset(const EvalSequence& sequence) override;
  void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W,
            double* out_angles) override;

 private:
  std::unique_ptr<MarkerFiller> filler_;
  std::string label_;
};

struct RunOptions {
  double tso_bin_s = 0.1;   // width of the time-since-occlusion bins
  double tso_max_s = 3.0;   // last bin collects everything at or beyond this
  bool keep_samples = true; // keep error samples for CDFs and percentiles
  void validate() const;
};

struct MethodResult {
  std::string method;
  std::string scenario;
  // evaluate: 1 on the --model's tracker row (with temporal offsets), N on the N-th model's
  // (--compare: 2, 3, ...); 0 on every other row (baselines, variants).
  int model = 0;
  // evaluate: the model every row of a model runs (1 = --model, N = the N-th; its variants
  // too); 0 on the baselines and the reference row.
  int run = 0;
  // evaluate: the dataset (EvaluationSummary::datasets; 0 = --dataset, then --shifted).
  int dataset = 0;
  bool has_markers = false, has_joints = false;
  int64_t frames = 0;             // frames stepped
  int64_t scored_frames = 0;      // complete frames scored for markers
  int64_t occluded_frames = 0;    // scored frames with at least one hidden marker
  MarkerErrorAccumulator occluded{true};  // hidden markers only
  MarkerErrorAccumulator all{false};      // every marker of the scored frames (visible too)
  std::vector<std::string> marker_names;
  std::vector<MarkerErrorAccumulator> per_marker;  // hidden samples of each marker
  double tso_bin_s = 0.1;
  std::vector<MarkerErrorAccumulator> by_time_since_occlusion;  // hidden samples per bin
  int64_t unpredicted_markers = 0;  // hidden samples the method left NaN (not scored)
  // With RunOptions::keep_samples: the 3D error of every hidden sample of the scored frames
  // in stream order (metres; NaN = not predicted), for score_common_samples(), which clears it.
  std::vector<float> hidden_errors;
  // The hidden samples every marker method of the same dataset and scenario predicted, 3D
  // error (score_common_samples): methods compared on one sample set. common_of = the
  // scenario's hidden samples (scored or not).
  ErrorAccumulator common;
  int64_t common_of = 0;
  int64_t unpredicted_visible = 0;  // visible samples the method left NaN (not scored)
  // Joints: every frame with valid truth, and the subset where a marker was hidden.
  std::optional<JointErrorAccumulator> joints, joints_occluded_frames;
  int64_t unpredicted_joint_frames = 0;
  double wall_seconds = 0.0;
};

// `masks[i]` belongs to `sequences[i % sequences.size()]`: one mask per sequence, or several
// (a replay of every sequence per block of masks, scores pooled). All sequences must share
// one marker / joint layout.
MethodResult run_method(StreamMethod& method, const std::vector<EvalSequence>& sequences,
                        const std::vector<occlusion::OcclusionMask>& masks,
                        const std::string& scenario, const RunOptions& options = {});

// Fills `common` of every marker result from their hidden_errors: per (dataset, scenario), the
// hidden samples that every result with markers predicted. Results without kept errors are
// left out of the set (and get none). Clears hidden_errors.
void score_common_samples(std::vector<MethodResult>* results);

}  // namespace fingertrack::eval
