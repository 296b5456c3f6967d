// Training batches, validation sets, normalization and evaluation for the trainer.
#include <cmath>

#include "fingertrack/core/error.h"
#include "train_internal.h"

namespace fingertrack::learn::detail {

namespace {

torch::Tensor vec_tensor(const Eigen::VectorXf& v, int size, float fill) {
  if (v.size() == 0) return torch::full({size}, fill, torch::kFloat);
  FT_ASSERT(v.size() == size, "normalization of size ", v.size(), ", expected ", size);
  return torch::from_blob(const_cast<float*>(v.data()), {size}, torch::kFloat).clone();
}

Eigen::VectorXf tensor_vec(const torch::Tensor& t) {
  const torch::Tensor c = t.to(torch::kFloat).contiguous();
  return Eigen::Map<const Eigen::VectorXf>(c.data_ptr<float>(), c.numel());
}

torch::Tensor view_of(const std::vector<float>& v, int64_t rows, int64_t cols) {
  FT_ASSERT(int64_t(v.size()) == rows * cols, "array of ", v.size(), " values for ", rows, " x ",
            cols);
  if (rows == 0) return torch::zeros({0, cols}, torch::kFloat);
  return torch::from_blob(const_cast<float*>(v.data()), {rows, cols}, torch::kFloat);
}

// Per-column mean and standard deviation of rows added one at a time (double sums).
class ColumnStats {
 public:
  explicit ColumnStats(int cols) : sum_(cols, 0.0), sq_(cols, 0.0) {}
  void add(const float* row) {
    for (size_t c = 0; c < sum_.size(); ++c) {
      sum_[c] += row[c];
      sq_[c] += double(row[c]) * row[c];
    }
    ++n_;
  }
  void finish(double floor, int first_raw, torch::Tensor* mean, torch::Tensor* std) const {
    const int cols = int(sum_.size());
    *mean = torch::zeros({cols}, torch::kFloat);
    *std = torch::ones({cols}, torch::kFloat);
    auto m = mean->accessor<float, 1>();
    auto s = std->accessor<float, 1>();
    // Columns from first_raw on (the visibility mask) stay 0 / 1: already in [0, 1].
    for (int c = 0; c < std::min(cols, first_raw); ++c) {
      const double mu = n_ ? sum_[size_t(c)] / double(n_) : 0.0;
      const double var = n_ ? std::max(0.0, sq_[size_t(c)] / double(n_) - mu * mu) : 1.0;
      m[c] = float(mu);
      s[c] = float(std::max(std::sqrt(var), floor));
    }
  }

 private:
  std::vector<double> sum_, sq_;
  int64_t n_ = 0;
};

}  // namespace

runtime::Normalization to_runtime_norm(const NormTensors& n) {
  runtime::Normalization out;
  if (!n.enabled) return out;
  out.input_mean = tensor_vec(n.in_mean);
  out.input_std = tensor_vec(n.in_std);
  out.output_mean = tensor_vec(n.out_mean);
  out.output_std = tensor_vec(n.out_std);
  return out;
}

NormTensors from_runtime_norm(const runtime::Normalization& n, int inputs, int outputs) {
  NormTensors t;
  t.enabled = !n.identity();
  t.in_mean = vec_tensor(n.input_mean, inputs, 0.0f);
  t.in_std = vec_tensor(n.input_std, inputs, 1.0f);
  t.out_mean = vec_tensor(n.output_mean, outputs, 0.0f);
  t.out_std = vec_tensor(n.output_std, outputs, 1.0f);
  return t;
}

TrainData::TrainData(ModelRole kind, const TrainingSet& ds, const TrainOptions& options)
    : kind_(kind), train_(&ds.train), M_(ds.num_markers()), seed_(options.seed) {
  const int J = ds.num_joints();
  if (kind == ModelRole::kJoint) {
    inputs_ = 3 * M_;
    outputs_ = J;
    train_x_ = view_of(ds.train.markers_O, ds.train.frames, 3 * M_);
    train_y_ = view_of(ds.train.angles, ds.train.frames, J);
    val_x_ = view_of(ds.val.markers_O, ds.val.frames, 3 * M_);
    val_y_ = view_of(ds.val.angles, ds.val.frames, J);
    // Validation stays the recorded subject: only training batches are augmented.
    if (options.joint.shape.enabled) {
      shape_ = std::make_unique<ShapeAugmenter>(options.joint.shape, make_shape_layout(ds));
      x_buf_.resize(size_t(options.trainer.batch_size) * inputs_);
    }
    return;
  }
  layout_.template_H = ds.template_H;
  layout_.alignment_markers = ds.alignment_markers;
  layout_.inputs = options.marker.inputs;
  inputs_ = layout_.input_size();
  outputs_ = layout_.output_size();
  sampler_ = std::make_unique<OcclusionSampler>(options.marker.occlusion, layout_, ds.marker_names,
                                                ds.train_visibility, "training config");
  val_set_ = make_marker_sample_set(layout_, sampler_.get(), ds.val,
                                    options.marker.val_samples_per_frame,
                                    core::derive_seed(options.seed, 101));
  val_x_ = view_of(val_set_.inputs, val_set_.samples, inputs_);
  val_y_ = view_of(val_set_.targets, val_set_.samples, outputs_);
  x_buf_.resize(size_t(options.trainer.batch_size) * inputs_);
  y_buf_.resize(size_t(options.trainer.batch_size) * outputs_);
  vis_buf_.resize(size_t(M_));
}

NormTensors TrainData::compute_norm(bool enabled, double std_floor, bool shared_output_scale) const {
  NormTensors n;
  n.enabled = enabled;
  if (!enabled) {
    n.in_mean = torch::zeros({inputs_});
    n.in_std = torch::ones({inputs_});
    n.out_mean = torch::zeros({outputs_});
    n.out_std = torch::ones({outputs_});
    return n;
  }
  ColumnStats in(inputs_), out(outputs_);
  const int64_t T = train_->frames;
  if (kind_ == ModelRole::kJoint) {
    // With shape_augment, like the marker predictor: statistics of one seeded augmented
    // pass (own stream, so the training stream is the same with normalize on or off).
    Rng rng(core::derive_seed(seed_, 103));
    std::vector<float> x(static_cast<size_t>(inputs_));
    for (int64_t t = 0; t < T; ++t) {
      const float* p = &train_->markers_O[size_t(t) * inputs_];
      if (shape_) {
        shape_->sample(p, rng, x.data());
        p = x.data();
      }
      in.add(p);
      out.add(&train_->angles[size_t(t) * outputs_]);
    }
  } else {
    // What the network will see: one seeded augmented pass over the training frames.
    Rng rng(core::derive_seed(seed_, 102));
    std::vector<float> x(static_cast<size_t>(inputs_)), y(static_cast<size_t>(outputs_));
    std::vector<uint8_t> vis(static_cast<size_t>(M_));
    for (int64_t t = 0; t < T; ++t) {
      sampler_->sample(&train_->markers_O[size_t(t) * 3 * M_], rng, vis.data(), x.data(), y.data());
      in.add(x.data());
      out.add(y.data());
    }
  }
  in.finish(std_floor, 3 * M_, &n.in_mean, &n.in_std);
  out.finish(std_floor, outputs_, &n.out_mean, &n.out_std);
  if (shared_output_scale) n.out_std.fill_(n.out_std.pow(2).mean().sqrt().item<float>());
  return n;
}

void TrainData::batch(const int64_t* idx, int64_t n, Rng& rng, torch::Tensor* x, torch::Tensor* y) {
  if (kind_ == ModelRole::kJoint) {
    const torch::Tensor i = torch::from_blob(const_cast<int64_t*>(idx), {n}, torch::kLong);
    *y = train_y_.index_select(0, i);
    if (!shape_) {
      *x = train_x_.index_select(0, i);
      return;
    }
    FT_ASSERT(size_t(n) * inputs_ <= x_buf_.size(), "batch of ", n, " exceeds the batch buffers");
    for (int64_t k = 0; k < n; ++k)
      shape_->sample(&train_->markers_O[size_t(idx[k]) * inputs_], rng, &x_buf_[size_t(k) * inputs_]);
    *x = torch::from_blob(x_buf_.data(), {n, inputs_}, torch::kFloat);
    return;
  }
  FT_ASSERT(size_t(n) * inputs_ <= x_buf_.size(), "batch of ", n, " exceeds the batch buffers");
  for (int64_t k = 0; k < n; ++k) {
    sampler_->sample(&train_->markers_O[size_t(idx[k]) * 3 * M_], rng, vis_buf_.data(),
                     &x_buf_[size_t(k) * inputs_], &y_buf_[size_t(k) * outputs_]);
  }
  // Views of the reused buffers: the graph that holds them is freed before the next batch.
  *x = torch::from_blob(x_buf_.data(), {n, inputs_}, torch::kFloat);
  *y = torch::from_blob(y_buf_.data(), {n, outputs_}, torch::kFloat);
}

EvalResult evaluate(MlpNetImpl& net, const NormTensors& norm, const torch::Tensor& x,
                    const torch::Tensor& y, const std::vector<uint8_t>& visible, ModelRole kind,
                    int num_markers) {
  torch::NoGradGuard no_grad;
  const bool was_training = net.is_training();
  net.eval();
  const int64_t N = x.size(0), outputs = y.size(1);
  const int64_t chunk = 8192;
  double loss_sum = 0.0;
  // Marker predictor: per-marker Euclidean errors, occluded markers only when the set has any.
  bool any_occluded = false;
  for (uint8_t v : visible) any_occluded |= v == 0;
  double sq = 0.0, ab = 0.0;
  int64_t count = 0;
  for (int64_t b = 0; b < N; b += chunk) {
    const int64_t e = std::min(N, b + chunk);
    const torch::Tensor xb = x.slice(0, b, e), yb = y.slice(0, b, e);
    const torch::Tensor out = net.forward((xb - norm.in_mean) / norm.in_std);
    loss_sum += (out - (yb - norm.out_mean) / norm.out_std).pow(2).sum().item<double>();
    const torch::Tensor err = (out * norm.out_std + norm.out_mean - yb).contiguous();
    if (kind == ModelRole::kJoint) {
      sq += err.pow(2).sum().item<double>();
      ab += err.abs().sum().item<double>();
      count += err.numel();
      continue;
    }
    const torch::Tensor d = err.view({e - b, num_markers, 3}).norm(2, 2).to(torch::kDouble).contiguous();
    const double* dp = d.data_ptr<double>();
    for (int64_t r = 0; r < e - b; ++r) {
      for (int m = 0; m < num_markers; ++m) {
        if (any_occluded && visible[size_t((b + r) * num_markers + m)] != 0) continue;
        const double v = dp[r * num_markers + m];
        sq += v * v;
        ab += v;
        ++count;
      }
    }
  }
  if (was_training) net.train();
  EvalResult r;
  r.loss = N ? loss_sum / double(N * outputs) : std::numeric_limits<double>::quiet_NaN();
  r.count = count;
  r.rmse = count ? std::sqrt(sq / double(count)) : std::numeric_limits<double>::quiet_NaN();
  r.mae = count ? ab / double(count) : std::numeric_limits<double>::quiet_NaN();
  r.what = kind == ModelRole::kJoint ? "joint angles" : any_occluded ? "occluded markers" : "all markers";
  return r;
}

}  // namespace fingertrack::learn::detail
