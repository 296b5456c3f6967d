#include "fingertrack/eval/ik_method.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/eval/tracker_method.h"
#include "fingertrack/fusion/calibration.h"
#include "fingertrack/fusion/geometry.h"
#include "fingertrack/fusion/input.h"
#include "fingertrack/fusion/tracker.h"

namespace fingertrack::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

IkMethod::IkMethod(hand::HandModel model, IkMethodOptions options, std::string label)
    : model_(std::move(model)), options_(std::move(options)), label_(std::move(label)) {
  options_.fusion.validate();
}

IkMethod::~IkMethod() = default;

void IkMethod::reset(const EvalSequence& q) {
  const std::string m = compare_names(model_.marker_names(), q.marker_names, "markers");
  FT_CHECK_INPUT(m.empty(), q.name, label_, ": the hand model's markers do not match: ", m);
  const std::string j = compare_names(model_.joint_names(), q.joint_names, "joint angles");
  FT_CHECK_INPUT(!q.has_angles() || j.empty(), q.name, label_,
                 ": the hand model's joint angles do not match: ", j);
  const int M = model_.num_markers();
  marker_from_model_.clear();
  for (const auto& n : model_.marker_names())
    marker_from_model_.push_back(
        int(std::find(q.marker_names.begin(), q.marker_names.end(), n) - q.marker_names.begin()));
  joint_to_model_.clear();
  for (const auto& n : q.joint_names) joint_to_model_.push_back(model_.dof_index(n));
  p_.assign(3 * size_t(M), kNaN);
  vis_.assign(size_t(M), 0);
  fps_ = q.fps > 0 ? q.fps : 60.0;

  geometry_ = std::make_unique<fusion::HandGeometry>(fusion::HandGeometry::from_model(model_));
  if (options_.calibrate) {
    std::unique_lock<std::mutex> lock;
    if (options_.cache) {
      lock = std::unique_lock<std::mutex>(options_.cache->mu);
      const auto it = options_.cache->by_session.find(q.name);
      if (it != options_.cache->by_session.end()) {
        *geometry_ = it->second.first;
        notes_.push_back(q.name + ": " + it->second.second);
        tracker_ = std::make_unique<fusion::FrameSolver>(model_, *geometry_, options_.fusion, false, fps_);
        started_ = false;
        return;
      }
    }
    // Calibration input: the recorded (not the occluded) markers, no glove.
    fusion::FusionInput in;
    in.num_frames = q.num_frames;
    in.num_markers = M;
    in.num_sensors = 0;
    in.fps = fps_;
    in.time = q.time;
    in.p_W.resize(size_t(q.num_frames) * M * 3);
    in.visible.resize(size_t(q.num_frames) * M);
    for (int64_t t = 0; t < q.num_frames; ++t) {
      for (int i = 0; i < M; ++i) {
        const int d = marker_from_model_[i];
        in.visible[size_t(t) * M + i] = q.visible[size_t(t) * q.num_markers() + d];
        for (int k = 0; k < 3; ++k)
          in.p_W[(size_t(t) * M + i) * 3 + k] = q.p_W[(size_t(t) * q.num_markers() + d) * 3 + k];
      }
    }
    fusion::FusionOptions fo = options_.fusion;
    fo.calibration.mounting = false;
    const fusion::CalibrationResult c = fusion::calibrate(in, model_, fo);
    if (c.ran) *geometry_ = c.geometry;
    const std::string note = c.ran ? c.message : "not calibrated (" + c.message + ")";
    notes_.push_back(q.name + ": " + note);
    if (options_.cache) options_.cache->by_session[q.name] = {*geometry_, note};
  }
  tracker_ = std::make_unique<fusion::FrameSolver>(model_, *geometry_, options_.fusion, false, fps_);
  started_ = false;
}

void IkMethod::step(double, const double* p_W, const uint8_t* visible, double*, double* out) {
  const int M = model_.num_markers();
  for (int i = 0; i < M; ++i) {
    const int d = marker_from_model_[i];
    vis_[i] = visible[d];
    for (int k = 0; k < 3; ++k) p_[3 * i + k] = visible[d] ? p_W[3 * d + k] : kNaN;
  }
  if (!started_) {
    Eigen::Isometry3d X_WH;
    if (!fusion::root_from_alignment(model_, *geometry_, p_.data(), vis_.data(), &X_WH)) {
      if (out)
        for (size_t j = 0; j < joint_to_model_.size(); ++j) out[j] = kNaN;
      return;
    }
    fusion::TrackState s;
    s.X_WH = X_WH;
    s.angles.assign(size_t(model_.num_dofs()), 0.0);
    tracker_->reset(s);
    started_ = true;
  }
  tracker_->solve(p_.data(), vis_.data(), nullptr);
  if (!out) return;
  const fusion::TrackState s = tracker_->state();
  for (size_t j = 0; j < joint_to_model_.size(); ++j)
    out[j] = joint_to_model_[j] >= 0 ? s.angles[size_t(joint_to_model_[j])] : kNaN;
}

}  // namespace fingertrack::eval
