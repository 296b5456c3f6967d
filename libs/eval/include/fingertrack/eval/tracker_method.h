#pragma once
// The runtime's Tracker (the one per-frame pipeline: object space, marker predictor,
// temporal offsets, joint predictor, finger post-processing) as an evaluation method. The
// adapter only reorders names and converts double <-> float; it computes nothing itself.
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/eval/runner.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/tracker.h"

namespace fingertrack::eval {

// Compares a model's names with a dataset's; empty when they hold the same set, else a
// message naming what is missing on each side ("model expects markers the dataset lacks:
// A, B; dataset markers the model does not know: C").
std::string compare_names(const std::vector<std::string>& model,
                          const std::vector<std::string>& dataset, const std::string& what);

class TrackerMethod final : public StreamMethod {
 public:
  // score_joints = false: only the filled markers are scored (e.g. a model whose joint
  // layout differs from the dataset's); always so for a marker-only model.
  TrackerMethod(std::string label, const runtime::ModelBundle& bundle, const runtime::TrackerOptions& options,
                bool score_joints = true);
  std::string name() const override { return label_; }
  bool outputs_markers() const override { return true; }
  bool outputs_joints() const override { return score_joints_; }
  // InputError naming the differing marker / joint names when the session does not fit.
  void reset(const EvalSequence& sequence) override;
  void step(double t, const double* p_W, const uint8_t* visible, double* out_p_W,
            double* out_angles) override;

  const runtime::Tracker& tracker() const { return *tracker_; }
  int64_t frames_without_pose() const { return no_pose_; }
  int64_t frames_held() const { return held_; }

 private:
  std::string label_;
  std::unique_ptr<runtime::Tracker> tracker_;
  bool score_joints_;
  std::vector<int> marker_from_model_;  // dataset marker index of each model marker
  std::vector<int> joint_to_model_;     // model joint index of each dataset joint
  std::vector<float> in_;
  std::vector<uint8_t> vis_;
  int64_t no_pose_ = 0, held_ = 0;
};

}  // namespace fingertrack::eval
