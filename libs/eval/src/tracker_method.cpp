#include "fingertrack/eval/tracker_method.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/strings.h"

namespace fingertrack::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

std::string compare_names(const std::vector<std::string>& model,
                          const std::vector<std::string>& dataset, const std::string& what) {
  std::vector<std::string> missing, extra;
  for (const auto& n : model)
    if (std::find(dataset.begin(), dataset.end(), n) == dataset.end()) missing.push_back(n);
  for (const auto& n : dataset)
    if (std::find(model.begin(), model.end(), n) == model.end()) extra.push_back(n);
  std::string msg;
  if (!missing.empty()) msg += "model expects " + what + " the dataset lacks: " + core::join(missing);
  if (!extra.empty()) {
    if (!msg.empty()) msg += "; ";
    msg += "dataset " + what + " the model does not know: " + core::join(extra);
  }
  if (msg.empty() && model.size() != dataset.size())
    msg = "model has " + std::to_string(model.size()) + " " + what + ", dataset " +
          std::to_string(dataset.size()) + " (duplicated names)";
  return msg;
}

TrackerMethod::TrackerMethod(std::string label, const runtime::ModelBundle& bundle,
                             const runtime::TrackerOptions& options, bool score_joints)
    : label_(std::move(label)),
      tracker_(std::make_unique<runtime::Tracker>(bundle, options)),
      score_joints_(score_joints && tracker_->bundle().has_joints()) {
  in_.assign(3 * size_t(tracker_->num_markers()), 0.0f);
  vis_.assign(size_t(tracker_->num_markers()), 0);
}

void TrackerMethod::reset(const EvalSequence& q) {
  const runtime::ModelBundle& b = tracker_->bundle();
  const std::string m = compare_names(b.marker_names, q.marker_names, "markers");
  FT_CHECK_INPUT(m.empty(), q.name, label_, ": marker layout does not match: ", m);
  marker_from_model_.clear();
  for (const auto& n : b.marker_names)
    marker_from_model_.push_back(
        int(std::find(q.marker_names.begin(), q.marker_names.end(), n) - q.marker_names.begin()));
  joint_to_model_.clear();
  if (score_joints_ && q.has_angles()) {
    const std::string j = compare_names(b.joint_names, q.joint_names, "joint angles");
    FT_CHECK_INPUT(j.empty(), q.name, label_, ": joint layout does not match: ", j);
    for (const auto& n : q.joint_names)
      joint_to_model_.push_back(
          int(std::find(b.joint_names.begin(), b.joint_names.end(), n) - b.joint_names.begin()));
  }
  tracker_->reset();
}

void TrackerMethod::step(double t, const double* p_W, const uint8_t* visible, double* out_p_W,
                         double* out_angles) {
  const int M = int(marker_from_model_.size());
  for (int i = 0; i < M; ++i) {
    const int d = marker_from_model_[i];
    vis_[i] = visible[d];
    for (int k = 0; k < 3; ++k) in_[3 * i + k] = visible[d] ? float(p_W[3 * d + k]) : 0.0f;
  }
  const runtime::TrackerFrame& f = tracker_->update(t, in_.data(), vis_.data(), M);
  if (f.status == runtime::TrackStatus::kHeld) ++held_;
  const bool no_pose = f.status == runtime::TrackStatus::kNoPose;
  if (no_pose) ++no_pose_;
  if (out_p_W) {
    for (int i = 0; i < M; ++i) {
      const int d = marker_from_model_[i];
      for (int k = 0; k < 3; ++k)
        out_p_W[3 * d + k] = no_pose && !visible[d] ? kNaN : double(f.p_W[3 * i + k]);
    }
  }
  if (out_angles && !joint_to_model_.empty()) {
    for (size_t j = 0; j < joint_to_model_.size(); ++j)
      out_angles[j] = no_pose ? kNaN : double(f.angles[joint_to_model_[j]]);
  }
}

}  // namespace fingertrack::eval
