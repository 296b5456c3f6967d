// The sequence task of the training loop: a recurrent marker predictor trained on windows of
// consecutive frames (truncated back-propagation through time: each window starts from the
// zero state, the first burn_in frames carry no loss), with the occlusions of the data plus
// the augmentation of learn/sequence.h.
#include <cmath>
#include <limits>

#include "fingertrack/core/error.h"
#include "fingertrack/learn/sequence.h"
#include "train_internal.h"

namespace fingertrack::learn::detail {

namespace {

class SequenceTask : public TrainTask {
 public:
  SequenceTask(const TrainingSet& ds, const TrainOptions& o, const NetSpec& spec, uint64_t init_seed)
      : options_(sequence_options_in_frames(o.marker.sequence, ds)), seed_(o.seed), batch_(o.trainer.batch_size),
        net_(make_sequence_net(spec, make_cpu_generator(init_seed))) {
    layout_.template_H = ds.template_H;
    layout_.alignment_markers = ds.alignment_markers;
    layout_.inputs = effective_marker_inputs(o);
    M_ = ds.num_markers();
    T_ = options_.length;
    in_ = layout_.input_size();
    FT_ASSERT(in_ == spec.inputs, "sequence inputs ", in_, " vs network ", spec.describe());
    train_ = load_sequence_split(ds, "train", options_);
    val_ = load_sequence_split(ds, "val", options_);
    train_sampler_ = std::make_unique<SequenceSampler>(train_, layout_, options_, o.marker.occlusion,
                                                       ds.marker_names, "training config");
    val_sampler_ = std::make_unique<SequenceSampler>(val_, layout_, options_, o.marker.occlusion,
                                                     ds.marker_names, "training config");
    windows_ = options_.windows_per_epoch > 0
                   ? int64_t(options_.windows_per_epoch)
                   : std::max<int64_t>(batch_, train_.frames / std::max(1, T_ - options_.burn_in));
    // Validation: evenly spaced windows, augmentation from a fixed seed (the same every epoch).
    const int64_t available = val_sampler_->num_windows();
    FT_CHECK_INPUT(available > 0, "training config", "the val split has no window of ", T_,
                   " frames (marker.sequence.length)");
    val_n_ = std::min<int64_t>(options_.val_windows, available);
    val_x_.resize(size_t(val_n_ * T_ * in_));
    val_y_.resize(size_t(val_n_ * T_ * 3 * M_));
    val_w_.resize(size_t(val_n_ * T_ * M_));
    Rng vr(core::derive_seed(seed_, 202));
    for (int64_t i = 0; i < val_n_; ++i)
      val_sampler_->window(i * available / val_n_, vr, &val_x_[size_t(i * T_ * in_)],
                           &val_y_[size_t(i * T_ * 3 * M_)], &val_w_[size_t(i * T_ * M_)]);
    x_buf_.resize(size_t(batch_ * T_ * in_));
    y_buf_.resize(size_t(batch_ * T_ * 3 * M_));
    w_buf_.resize(size_t(batch_ * T_ * M_));
  }

  torch::nn::Module& module() override { return *net_; }
  int64_t train_size() const override { return windows_; }
  int64_t val_size() const override { return val_n_; }
  int64_t batches() const override { return (windows_ + batch_ - 1) / batch_; }

  NormTensors compute_norm(const NetOptions& n) const override {
    NormTensors t;
    t.enabled = n.normalize;
    t.in_mean = torch::zeros({in_});
    t.in_std = torch::ones({in_});
    t.out_mean = torch::zeros({3 * M_});
    t.out_std = torch::ones({3 * M_});
    if (!n.normalize) return t;
    // Statistics of what the network is trained on: a seeded pass of augmented windows.
    // Coordinates only; the mask (0 / 1) and the time inputs (0 .. cap s) stay raw.
    const int64_t K = std::min<int64_t>(512, std::max<int64_t>(64, windows_));
    std::vector<float> x(size_t(T_ * in_)), y(size_t(T_ * 3 * M_)), w(size_t(T_ * M_));
    std::vector<double> s_in(size_t(3 * M_)), q_in(size_t(3 * M_)), s_out(size_t(3 * M_)),
        q_out(size_t(3 * M_)), c_out(size_t(3 * M_));
    double c_in = 0.0;
    Rng rng(core::derive_seed(seed_, 303));
    for (int64_t k = 0; k < K; ++k) {
      train_sampler_->sample(rng, x.data(), y.data(), w.data());
      for (int t = 0; t < T_; ++t) {
        const float* xi = &x[size_t(t * in_)];
        const float* yi = &y[size_t(t * 3 * M_)];
        const float* wi = &w[size_t(t * M_)];
        for (int c = 0; c < 3 * M_; ++c) {
          s_in[size_t(c)] += xi[c];
          q_in[size_t(c)] += double(xi[c]) * xi[c];
        }
        c_in += 1.0;
        for (int m = 0; m < M_; ++m) {
          if (!(wi[m] > 0.0f)) continue;
          for (int c = 3 * m; c < 3 * m + 3; ++c) {
            s_out[size_t(c)] += yi[c];
            q_out[size_t(c)] += double(yi[c]) * yi[c];
            c_out[size_t(c)] += 1.0;
          }
        }
      }
    }
    auto im = t.in_mean.accessor<float, 1>(), is = t.in_std.accessor<float, 1>();
    auto om = t.out_mean.accessor<float, 1>(), os = t.out_std.accessor<float, 1>();
    double shared = 0.0;
    for (int c = 0; c < 3 * M_; ++c) {
      const double mi = s_in[size_t(c)] / c_in;
      im[c] = float(mi);
      is[c] = float(std::max(std::sqrt(std::max(0.0, q_in[size_t(c)] / c_in - mi * mi)), n.std_floor));
      const double no = std::max(1.0, c_out[size_t(c)]);
      const double mo = s_out[size_t(c)] / no;
      om[c] = float(mo);
      const double so = std::max(std::sqrt(std::max(0.0, q_out[size_t(c)] / no - mo * mo)), n.std_floor);
      os[c] = float(so);
      shared += so * so;
    }
    if (n.shared_output_scale) t.out_std.fill_(float(std::sqrt(shared / double(3 * M_))));
    return t;
  }

  void freeze(int n) override {
    int i = 0;
    for (const auto& child : net_->children()) {
      if (i++ >= n) break;
      for (torch::Tensor& p : child->parameters()) p.set_requires_grad(false);
    }
  }

  void begin_epoch(Rng&) override {}

  torch::Tensor batch_loss(int64_t b, const NormTensors& norm, Rng& rng, at::Generator* dropout,
                           int64_t* samples) override {
    const int64_t n = std::min<int64_t>(batch_, windows_ - b * batch_);
    for (int64_t k = 0; k < n; ++k)
      train_sampler_->sample(rng, &x_buf_[size_t(k * T_ * in_)], &y_buf_[size_t(k * T_ * 3 * M_)],
                             &w_buf_[size_t(k * T_ * M_)]);
    // Views of the reused buffers: the graph that holds them is freed before the next batch.
    const torch::Tensor x = torch::from_blob(x_buf_.data(), {n, T_, in_}, torch::kFloat);
    const torch::Tensor y = torch::from_blob(y_buf_.data(), {n, T_, 3 * M_}, torch::kFloat);
    const torch::Tensor w = torch::from_blob(w_buf_.data(), {n, T_, M_}, torch::kFloat);
    *samples = n;
    const torch::Tensor out = forward(x, norm, dropout);
    return weighted_loss(out, (y - norm.out_mean) / norm.out_std, loss_weights(x, w));
  }

  EvalResult validate(const NormTensors& norm) override {
    torch::NoGradGuard no_grad;
    const bool was_training = net_->is_training();
    net_->eval();
    double loss_num = 0.0, loss_den = 0.0, sq = 0.0, ab = 0.0;
    int64_t count = 0;
    const int64_t chunk = 64;
    for (int64_t b = 0; b < val_n_; b += chunk) {
      const int64_t n = std::min(chunk, val_n_ - b);
      const torch::Tensor x = torch::from_blob(&val_x_[size_t(b * T_ * in_)], {n, T_, in_}, torch::kFloat);
      const torch::Tensor y = torch::from_blob(&val_y_[size_t(b * T_ * 3 * M_)], {n, T_, 3 * M_}, torch::kFloat);
      const torch::Tensor w = torch::from_blob(&val_w_[size_t(b * T_ * M_)], {n, T_, M_}, torch::kFloat);
      const torch::Tensor out = forward(x, norm, nullptr);
      const torch::Tensor lw = loss_weights(x, w);
      loss_num += (lw * (out - (y - norm.out_mean) / norm.out_std).pow(2)).sum().item<double>();
      loss_den += lw.sum().item<double>();
      // Metres: the 3D error of every hidden marker whose position is known.
      const torch::Tensor err = (out * norm.out_std + norm.out_mean - y).view({n, T_, M_, 3});
      const torch::Tensor d = err.norm(2, 3).to(torch::kDouble);
      const torch::Tensor hidden = (w > 0.0f).logical_and(mask_of(x) < 0.5f).to(torch::kDouble);
      sq += (d.pow(2) * hidden).sum().item<double>();
      ab += (d * hidden).sum().item<double>();
      count += int64_t(hidden.sum().item<double>());
    }
    if (was_training) net_->train();
    EvalResult r;
    r.loss = loss_den > 0 ? loss_num / loss_den : std::numeric_limits<double>::quiet_NaN();
    r.count = count;
    r.rmse = count ? std::sqrt(sq / double(count)) : std::numeric_limits<double>::quiet_NaN();
    r.mae = count ? ab / double(count) : std::numeric_limits<double>::quiet_NaN();
    // Counted per window: the fixed validation windows may overlap on a short split.
    r.what = "hidden markers in " + std::to_string(val_n_) + " windows of " + std::to_string(T_) + " frames" +
             train_.left_out_note() + val_.left_out_note();
    return r;
  }

 private:
  torch::Tensor forward(const torch::Tensor& x, const NormTensors& norm, at::Generator* dropout) {
    const torch::Tensor state = torch::zeros({x.size(0), net_->state_size()}, torch::kFloat);
    return net_->forward((x - norm.in_mean) / norm.in_std, state, dropout).first;
  }
  // The mask inputs (raw: normalization leaves them 0 / 1), [n, T, M].
  torch::Tensor mask_of(const torch::Tensor& x) const { return x.narrow(2, 3 * M_, M_); }
  // Per output coordinate: the window's weight (0 on burn-in and unseen markers), lowered to
  // visible_loss_weight for the markers the network sees.
  torch::Tensor loss_weights(const torch::Tensor& x, const torch::Tensor& w) const {
    const torch::Tensor visible = mask_of(x);
    const torch::Tensor per_marker =
        w * (1.0f - visible * float(1.0 - options_.visible_loss_weight));
    return per_marker.unsqueeze(3).expand({x.size(0), T_, M_, 3}).reshape({x.size(0), T_, 3 * M_});
  }
  static torch::Tensor weighted_loss(const torch::Tensor& out, const torch::Tensor& target,
                                     const torch::Tensor& weight) {
    return (weight * (out - target).pow(2)).sum() / weight.sum().clamp_min(1e-6);
  }

  SequenceOptions options_;
  uint64_t seed_;
  int64_t batch_;
  std::shared_ptr<SequenceNetImpl> net_;
  MarkerSampleLayout layout_;
  int M_ = 0, T_ = 0, in_ = 0;
  SequenceSplit train_, val_;
  std::unique_ptr<SequenceSampler> train_sampler_, val_sampler_;
  int64_t windows_ = 0, val_n_ = 0;
  std::vector<float> val_x_, val_y_, val_w_;
  std::vector<float> x_buf_, y_buf_, w_buf_;
};

}  // namespace

std::unique_ptr<TrainTask> make_sequence_task(ModelRole model, const TrainingSet& dataset,
                                              const TrainOptions& options, const NetSpec& spec,
                                              uint64_t seed) {
  FT_ASSERT(model == ModelRole::kMarker, "a ", to_string(spec.kind()),
            " network is a marker predictor only");
  return std::make_unique<SequenceTask>(dataset, options, spec, seed);
}

}  // namespace fingertrack::learn::detail
