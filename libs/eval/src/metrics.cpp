#include "fingertrack/eval/metrics.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/core/rotation.h"
#include "fingertrack/core/units.h"

namespace fingertrack::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Linear interpolation between order statistics (numpy's default "linear" method).
double quantile_sorted(const std::vector<float>& sorted, double q) {
  if (sorted.empty()) return kNaN;
  const double pos = q * double(sorted.size() - 1);
  const size_t lo = size_t(std::floor(pos));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  const double f = pos - double(lo);
  return double(sorted[lo]) * (1.0 - f) + double(sorted[hi]) * f;
}
}  // namespace

void ErrorAccumulator::add(double error) {
  FT_ASSERT(std::isfinite(error), "a non-finite error reached the accumulator");
  const double a = std::abs(error);
  ++count_;
  sum_abs_ += a;
  sum_sq_ += a * a;
  max_ = std::max(max_, a);
  if (keep_) samples_.push_back(float(a));
}

void ErrorAccumulator::merge(const ErrorAccumulator& other) {
  count_ += other.count_;
  sum_abs_ += other.sum_abs_;
  sum_sq_ += other.sum_sq_;
  max_ = std::max(max_, other.max_);
  if (keep_) samples_.insert(samples_.end(), other.samples_.begin(), other.samples_.end());
}

ErrorStats ErrorAccumulator::stats(double scale) const {
  ErrorStats s;
  s.count = count_;
  if (count_ == 0) {
    s.rmse = s.mae = s.max = s.median = s.p95 = kNaN;
    return s;
  }
  s.rmse = std::sqrt(sum_sq_ / double(count_)) * scale;
  s.mae = sum_abs_ / double(count_) * scale;
  s.max = max_ * scale;
  if (keep_ && !samples_.empty()) {
    std::vector<float> sorted = samples_;
    std::sort(sorted.begin(), sorted.end());
    s.median = quantile_sorted(sorted, 0.5) * scale;
    s.p95 = quantile_sorted(sorted, 0.95) * scale;
  } else {
    s.median = s.p95 = kNaN;
  }
  return s;
}

void MarkerErrorAccumulator::add(const double* e) {
  euclid_.add(std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]));
  for (int k = 0; k < 3; ++k) coord_.add(e[k]);
}

void MarkerErrorAccumulator::merge(const MarkerErrorAccumulator& other) {
  euclid_.merge(other.euclid_);
  coord_.merge(other.coord_);
}

std::string joint_of_dof(const std::string& dof_name) {
  const size_t dot = dof_name.rfind('.');
  return dot == std::string::npos ? dof_name : dof_name.substr(0, dot);
}

std::string finger_of_joint(const std::string& joint_name) {
  std::string s;
  for (char c : joint_name) s += char(std::tolower(static_cast<unsigned char>(c)));
  for (const char* prefix : {"left_", "right_", "left", "right", "l_", "r_"}) {
    const std::string p = prefix;
    if (s.size() > p.size() && s.compare(0, p.size(), p) == 0) {
      s = s.substr(p.size());
      break;
    }
  }
  size_t n = 0;
  while (n < s.size() && std::isalpha(static_cast<unsigned char>(s[n]))) ++n;
  return n == 0 ? s : s.substr(0, n);
}

JointErrorAccumulator::JointErrorAccumulator(std::vector<std::string> dof_names,
                                             std::vector<std::string> finger_of_dof,
                                             bool keep_samples)
    : dof_names_(std::move(dof_names)), overall_(keep_samples) {
  const int J = int(dof_names_.size());
  FT_ASSERT(finger_of_dof.empty() || int(finger_of_dof.size()) == J,
            "finger_of_dof has ", finger_of_dof.size(), " names for ", J, " angles");
  auto index_of = [](std::vector<std::string>& list, const std::string& name) {
    auto it = std::find(list.begin(), list.end(), name);
    if (it != list.end()) return int(it - list.begin());
    list.push_back(name);
    return int(list.size()) - 1;
  };
  for (int j = 0; j < J; ++j) {
    const std::string joint = joint_of_dof(dof_names_[j]);
    joint_of_.push_back(index_of(joints_, joint));
    const std::string finger = finger_of_dof.empty() ? finger_of_joint(joint) : finger_of_dof[j];
    finger_of_.push_back(index_of(fingers_, finger.empty() ? std::string("palm") : finger));
  }
  per_dof_.assign(J, ErrorAccumulator());
  per_joint_.assign(joints_.size(), ErrorAccumulator());
  per_finger_.assign(fingers_.size(), ErrorAccumulator());
}

void JointErrorAccumulator::add_frame(const double* pred, const double* truth,
                                      const uint8_t* valid) {
  for (int j = 0; j < num_dofs(); ++j) {
    if (valid && !valid[j]) continue;
    const double e = core::wrap_angle(pred[j] - truth[j]);
    FT_ASSERT(std::isfinite(e), "non-finite joint angle error at angle ", dof_names_[j]);
    overall_.add(e);
    per_dof_[j].add(e);
    per_joint_[joint_of_[j]].add(e);
    per_finger_[finger_of_[j]].add(e);
  }
}

void JointErrorAccumulator::merge(const JointErrorAccumulator& other) {
  FT_ASSERT(other.dof_names_ == dof_names_, "merging joint errors of different layouts");
  overall_.merge(other.overall_);
  for (size_t i = 0; i < per_dof_.size(); ++i) per_dof_[i].merge(other.per_dof_[i]);
  for (size_t i = 0; i < per_joint_.size(); ++i) per_joint_[i].merge(other.per_joint_[i]);
  for (size_t i = 0; i < per_finger_.size(); ++i) per_finger_[i].merge(other.per_finger_[i]);
}

JointErrorBreakdown JointErrorAccumulator::breakdown() const {
  JointErrorBreakdown b;
  b.overall = overall_.stats(core::kDegPerRad);
  b.dof_names = dof_names_;
  for (const auto& a : per_dof_) b.per_dof.push_back(a.stats(core::kDegPerRad));
  b.joint_names = joints_;
  for (const auto& a : per_joint_) b.per_joint.push_back(a.stats(core::kDegPerRad));
  b.finger_names = fingers_;
  for (const auto& a : per_finger_) b.per_finger.push_back(a.stats(core::kDegPerRad));
  return b;
}

JointErrorBreakdown joint_errors(const std::vector<double>& pred, const std::vector<double>& truth,
                                 const std::vector<std::string>& dof_names) {
  const size_t J = dof_names.size();
  FT_CHECK_INPUT(J > 0 && pred.size() == truth.size() && pred.size() % J == 0, "joint_errors",
                 "predicted and true angles need T x ", J, " values, got ", pred.size(), " and ",
                 truth.size());
  JointErrorAccumulator acc(dof_names, {}, true);
  for (size_t t = 0; t < pred.size() / J; ++t) acc.add_frame(&pred[t * J], &truth[t * J]);
  return acc.breakdown();
}

MarkerErrorSummary marker_errors(const std::vector<double>& pred, const std::vector<double>& truth,
                                 const std::vector<uint8_t>& occluded, int num_markers) {
  const size_t M = size_t(num_markers);
  FT_CHECK_INPUT(M > 0 && pred.size() == truth.size() && pred.size() % (3 * M) == 0 &&
                     occluded.size() == pred.size() / 3,
                 "marker_errors", "need [T, ", M, ", 3] positions and [T, ", M,
                 "] occlusion flags, got ", pred.size(), ", ", truth.size(), " and ",
                 occluded.size(), " values");
  MarkerErrorAccumulator occ(true), all(true);
  MarkerErrorSummary s;
  for (size_t i = 0; i < occluded.size(); ++i) {
    double e[3];
    bool finite = true;
    for (int k = 0; k < 3; ++k) {
      e[k] = pred[3 * i + k] - truth[3 * i + k];
      finite = finite && std::isfinite(e[k]);
    }
    if (!finite) {
      ++s.unpredicted;
      continue;
    }
    all.add(e);
    if (occluded[i]) occ.add(e);
  }
  s.occluded_euclidean = occ.euclidean(core::kCmPerM);
  s.occluded_per_coordinate = occ.per_coordinate(core::kCmPerM);
  s.all_euclidean = all.euclidean(core::kCmPerM);
  s.all_per_coordinate = all.per_coordinate(core::kCmPerM);
  return s;
}

std::vector<double> empirical_cdf(std::vector<float> samples, const std::vector<double>& at) {
  std::sort(samples.begin(), samples.end());
  std::vector<double> out;
  out.reserve(at.size());
  for (double x : at) {
    if (samples.empty()) {
      out.push_back(kNaN);
      continue;
    }
    const auto it = std::upper_bound(samples.begin(), samples.end(), float(x));
    out.push_back(double(it - samples.begin()) / double(samples.size()));
  }
  return out;
}

}  // namespace fingertrack::eval
