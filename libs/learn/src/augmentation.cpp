#include "fingertrack/learn/augmentation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "fingertrack/core/error.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/runtime/object_space.h"

namespace fingertrack::learn {

void shuffle_indices(Rng& rng, std::vector<int64_t>* order, int64_t n) {
  order->resize(size_t(n));
  for (int64_t i = 0; i < n; ++i) (*order)[size_t(i)] = i;
  for (int64_t i = n - 1; i > 0; --i) {
    const int64_t j = int64_t(uniform_index(rng, uint64_t(i + 1)));
    std::swap((*order)[size_t(i)], (*order)[size_t(j)]);
  }
}

DiscreteSampler::DiscreteSampler(const std::vector<double>& weights) {
  double total = 0.0;
  for (double w : weights) {
    FT_ASSERT(w >= 0.0, "negative sampling weight ", w);
    total += w;
    cdf_.push_back(total);
  }
  FT_ASSERT(total > 0.0, "sampling weights sum to 0");
  for (double& c : cdf_) c /= total;
  cdf_.back() = 1.0;
}

int DiscreteSampler::sample(Rng& rng) const {
  FT_ASSERT(!cdf_.empty(), "sampling from an empty distribution");
  const double u = uniform01(rng);
  const auto it = std::upper_bound(cdf_.begin(), cdf_.end(), u);
  return int(std::min<ptrdiff_t>(it - cdf_.begin(), ptrdiff_t(cdf_.size()) - 1));
}

bool make_marker_sample(const MarkerSampleLayout& layout, const float* p_O, const uint8_t* visible,
                        float* input, float* target) {
  const int M = layout.num_markers();
  core::Alignment X;
  // Writes the visible markers of `input` in the new object space, 0 for the occluded ones.
  if (runtime::to_object_space(layout.template_H, p_O, visible, !layout.inputs.align_on_all_visible,
                      layout.alignment_markers, input, &X) != core::AlignStatus::kOk)
    return false;
  const Eigen::Matrix3d R_OW = X.R.transpose();
  for (int m = 0; m < M; ++m) {
    const Eigen::Vector3d p(p_O[3 * m], p_O[3 * m + 1], p_O[3 * m + 2]);
    const Eigen::Vector3d q = R_OW * (p - X.t);
    for (int k = 0; k < 3; ++k) target[3 * m + k] = float(q[k]);
  }
  if (layout.inputs.marker_input_mask)
    for (int m = 0; m < M; ++m) input[3 * M + m] = visible[m] ? 1.0f : 0.0f;
  return true;
}

namespace {

std::vector<int> indices_of(const std::vector<std::string>& names,
                            const std::vector<std::string>& marker_names, const char* field,
                            const std::string& where) {
  std::vector<int> out;
  for (const std::string& n : names) {
    const auto it = std::find(marker_names.begin(), marker_names.end(), n);
    FT_CHECK_INPUT(it != marker_names.end(), where, "marker.occlusion.", field, ": no marker '",
                   n, "' in the dataset's layout");
    out.push_back(int(it - marker_names.begin()));
  }
  return out;
}

}  // namespace

OcclusionSampler::OcclusionSampler(const OcclusionOptions& options,
                                   const MarkerSampleLayout& layout,
                                   const std::vector<std::string>& marker_names,
                                   const std::vector<VisibilityPattern>& recorded,
                                   const std::string& where)
    : options_(options), layout_(layout) {
  const int M = layout.num_markers();
  FT_ASSERT(int(marker_names.size()) == M, "marker names do not match the template");
  FT_ASSERT(M <= runtime::kMaxObjectSpaceMarkers, "too many markers: ", M);
  FT_CHECK_INPUT(options.min_visible <= M, where, "marker.occlusion.min_visible = ",
                 options.min_visible, " exceeds the ", M, " markers of the layout");
  const std::vector<int> protect =
      indices_of(options.protected_markers, marker_names, "protected_markers", where);
  std::vector<int> allowed =
      options.droppable.empty() ? std::vector<int>()
                                : indices_of(options.droppable, marker_names, "droppable", where);
  std::vector<bool> may_drop(M, options.droppable.empty());
  for (int a : allowed) may_drop[a] = true;
  for (int p : protect) may_drop[p] = false;
  for (int m = 0; m < M; ++m)
    if (may_drop[m]) droppable_.push_back(m);
  max_dropped_ = std::min<int>(int(droppable_.size()), M - options.min_visible);

  if (options.mode == OcclusionMode::kCounts) {
    std::vector<double> weights;
    for (const auto& [k, w] : options.counts) {
      if (!(w > 0.0)) continue;
      FT_CHECK_INPUT(k <= max_dropped_, where, "marker.occlusion.counts asks for ", k,
                     " dropped markers, but at most ", max_dropped_, " can be dropped (",
                     droppable_.size(), " droppable markers, min_visible = ", options.min_visible,
                     ", ", M, " markers)");
      count_values_.push_back(k);
      weights.push_back(w);
    }
    FT_CHECK_INPUT(!weights.empty(), where, "marker.occlusion.counts has no positive weight");
    count_sampler_ = DiscreteSampler(weights);
  } else if (options.mode == OcclusionMode::kRecorded) {
    // Markers that may not be dropped stay visible; patterns that then occlude nothing, or
    // leave too few markers, are left out.
    std::map<std::vector<uint8_t>, int64_t> merged;
    for (const VisibilityPattern& p : recorded) {
      FT_ASSERT(int(p.visible.size()) == M, "visibility pattern of the wrong size");
      std::vector<uint8_t> v(M);
      int shown = 0;
      for (int m = 0; m < M; ++m) {
        v[m] = (p.visible[m] || !may_drop[m]) ? 1 : 0;
        shown += v[m];
      }
      if (shown == M || shown < options.min_visible) continue;
      merged[v] += p.frames;
    }
    FT_CHECK_INPUT(!merged.empty(), where,
                   "marker.occlusion.mode = \"recorded\": the training sessions have no frame "
                   "with an occlusion that the constraints allow (droppable markers, min_visible = ",
                   options.min_visible, "); use mode = \"counts\"");
    std::vector<double> weights;
    for (const auto& [v, n] : merged) {
      patterns_.push_back(v);
      weights.push_back(double(n));
      int dropped = 0;
      for (uint8_t x : v) dropped += x == 0;
      max_dropped_ = std::max(max_dropped_, dropped);
    }
    pattern_sampler_ = DiscreteSampler(weights);
  } else {  // OcclusionMode::kNone
    max_dropped_ = 0;
  }
}

int OcclusionSampler::keep_all(const float* p_O, uint8_t* visible, float* in, float* out) const {
  for (int m = 0; m < layout_.num_markers(); ++m) visible[m] = 1;
  const bool ok = make_marker_sample(layout_, p_O, visible, in, out);
  FT_ASSERT(ok, "a complete frame does not align");
  return 0;
}

int OcclusionSampler::sample_counts(const float* p_O, Rng& rng, uint8_t* visible, float* in,
                                    float* out) const {
  const int k = draw_counts(rng, visible, [&](const uint8_t* v) {
    return make_marker_sample(layout_, p_O, v, in, out);
  });
  return k > 0 ? k : keep_all(p_O, visible, in, out);
}

int OcclusionSampler::sample_recorded(const float* p_O, Rng& rng, uint8_t* visible, float* in,
                                      float* out) const {
  const int M = layout_.num_markers();
  for (int attempt = 0; attempt < options_.max_attempts; ++attempt) {
    const std::vector<uint8_t>& v = patterns_[size_t(pattern_sampler_.sample(rng))];
    int dropped = 0;
    for (int m = 0; m < M; ++m) {
      visible[m] = v[size_t(m)];
      dropped += v[size_t(m)] == 0;
    }
    if (make_marker_sample(layout_, p_O, visible, in, out)) return dropped;
  }
  return keep_all(p_O, visible, in, out);
}

int OcclusionSampler::sample(const float* p_O, Rng& rng, uint8_t* visible, float* in,
                             float* out) const {
  if (options_.mode == OcclusionMode::kCounts) return sample_counts(p_O, rng, visible, in, out);
  if (options_.mode == OcclusionMode::kRecorded) return sample_recorded(p_O, rng, visible, in, out);
  return keep_all(p_O, visible, in, out);
}

MarkerSampleSet make_marker_sample_set(const MarkerSampleLayout& layout,
                                       const OcclusionSampler* sampler, const SplitData& split,
                                       int copies, uint64_t seed) {
  MarkerSampleSet set;
  const int M = layout.num_markers();
  set.num_markers = M;
  set.input_size = layout.input_size();
  set.output_size = layout.output_size();
  set.samples = split.frames * copies;
  set.inputs.resize(size_t(set.samples) * set.input_size);
  set.targets.resize(size_t(set.samples) * set.output_size);
  set.visible.assign(size_t(set.samples) * M, 1);
  Rng rng(seed);
  for (int64_t i = 0; i < set.samples; ++i) {
    const float* p = &split.markers_O[size_t(i / copies) * 3 * M];
    uint8_t* vis = &set.visible[size_t(i) * M];
    float* in = &set.inputs[size_t(i) * set.input_size];
    float* out = &set.targets[size_t(i) * set.output_size];
    if (sampler) {
      sampler->sample(p, rng, vis, in, out);
    } else {
      const bool ok = make_marker_sample(layout, p, vis, in, out);
      FT_ASSERT(ok, "a complete frame does not align (sample ", i, ")");
    }
  }
  return set;
}

ShapeAugmentLayout make_shape_layout(const TrainingSet& ds) {
  ShapeAugmentLayout l;
  const int M = ds.num_markers();
  l.template_H = ds.template_H;
  l.alignment_markers = ds.alignment_markers;
  l.finger.assign(size_t(M), -1);
  l.root_H = Eigen::Matrix3Xf::Zero(3, M);
  if (ds.hand_model_text.empty()) return l;
  const hand::HandModel model = hand::HandModel::parse(ds.hand_model_text, ds.name + " hand model");
  l.length_axis = model.length_axis_H().cast<float>();
  l.width_axis = model.width_axis_H().cast<float>();
  static const char* kFingers[5] = {"thumb", "index", "middle", "ring", "pinky"};
  // Rest pose at the identity: joint frames in H.
  hand::HandData data = model.make_data();
  const std::vector<double> zeros(size_t(model.num_dofs()), 0.0);
  model.forward_kinematics(Eigen::Isometry3d::Identity(), zeros.data(), &data);
  for (int m = 0; m < M; ++m) {
    const int k = model.marker_index(ds.marker_names[size_t(m)]);
    if (k < 0) continue;
    int b = model.markers()[size_t(k)].bone;
    const std::vector<hand::BoneSpec>& bones = model.bones();
    if (bones[size_t(b)].parent < 0) continue;  // on the palm
    while (bones[size_t(bones[size_t(b)].parent)].parent >= 0) b = bones[size_t(b)].parent;
    const std::string& finger = bones[size_t(b)].finger;
    for (int f = 0; f < 5; ++f)
      if (finger == kFingers[f]) l.finger[size_t(m)] = f;
    if (l.finger[size_t(m)] >= 0) l.root_H.col(m) = data.X_WB[size_t(b)].translation().cast<float>();
  }
  return l;
}

ShapeAugmenter::ShapeAugmenter(const ShapeAugmentOptions& options, ShapeAugmentLayout layout)
    : options_(options), layout_(std::move(layout)) {
  FT_ASSERT(int(layout_.finger.size()) == layout_.num_markers() &&
                layout_.root_H.cols() == layout_.num_markers(),
            "shape layout of the wrong size");
  FT_ASSERT(layout_.num_markers() <= runtime::kMaxObjectSpaceMarkers, "too many markers");
}

ShapeFactors ShapeAugmenter::draw(Rng& rng) const {
  constexpr double kTwoPi = 6.283185307179586;
  auto factor = [&](double sd) {
    // Box-Muller written out (std::normal_distribution differs between libraries).
    const double u1 = uniform01(rng), u2 = uniform01(rng);
    double z = std::sqrt(-2.0 * std::log(1.0 - u1)) * std::cos(kTwoPi * u2);
    z = std::clamp(z, -3.0, 3.0);
    return 1.0 + sd * z;
  };
  ShapeFactors f;
  f.length = factor(options_.length_scale_sd);
  f.width = factor(options_.width_scale_sd);
  for (double& s : f.finger) s = factor(options_.per_finger_scale_sd);
  return f;
}

void ShapeAugmenter::scale(const ShapeFactors& f, const float* p, float* out) const {
  const Eigen::Vector3f L = layout_.length_axis, W = layout_.width_axis;
  const float sl = float(f.length), sw = float(f.width);
  auto palm = [&](const Eigen::Vector3f& v) -> Eigen::Vector3f {
    return v + (sl - 1.0f) * v.dot(L) * L + (sw - 1.0f) * v.dot(W) * W;
  };
  for (int m = 0; m < layout_.num_markers(); ++m) {
    const Eigen::Vector3f v(p[3 * m], p[3 * m + 1], p[3 * m + 2]);
    const int finger = layout_.finger[size_t(m)];
    Eigen::Vector3f q;
    if (finger < 0) {
      q = palm(v);
    } else {
      const Eigen::Vector3f r = layout_.root_H.col(m);
      q = palm(r) + sl * float(f.finger[finger]) * (v - r);
    }
    for (int k = 0; k < 3; ++k) out[3 * m + k] = q[k];
  }
}

void ShapeAugmenter::apply(const ShapeFactors& f, const float* p, float* out) const {
  const int M = layout_.num_markers();
  float scaled[3 * runtime::kMaxObjectSpaceMarkers];
  uint8_t visible[runtime::kMaxObjectSpaceMarkers];
  scale(f, p, scaled);
  for (int m = 0; m < M; ++m) visible[m] = 1;
  const core::AlignStatus s = runtime::to_object_space(layout_.template_H, scaled, visible, true,
                                        layout_.alignment_markers, out, nullptr);
  FT_ASSERT(s == core::AlignStatus::kOk, "a scaled frame does not align");
}

}  // namespace fingertrack::learn
