// The training loop of one network: Adam on MSE, learning rate reduced on a validation
// plateau, early stopping, a checkpoint every epoch, deterministic for a seed.
#include "fingertrack/learn/trainer.h"

#include <chrono>
#include <cstdio>
#include <cmath>
#include <filesystem>

#include "fingertrack/core/error.h"
#include "fingertrack/core/files.h"
#include "fingertrack/core/log.h"
#include "fingertrack/core/progress.h"
#include "fingertrack/core/units.h"
#include "fingertrack/learn/plot.h"
#include "net_registry.h"

namespace fingertrack::learn {

namespace {

using Clock = std::chrono::steady_clock;
using namespace detail;

double report_scale(ModelRole kind) { return kind == ModelRole::kMarker ? core::kCmPerM : core::kDegPerRad; }

ValidationFigures figures_of(const EvalResult& r, ModelRole kind) {
  ValidationFigures f;
  f.what = r.what;
  f.unit = kind == ModelRole::kMarker ? "cm" : "deg";
  f.count = r.count;
  f.rmse = r.rmse * report_scale(kind);
  f.mae = r.mae * report_scale(kind);
  return f;
}

// The per-frame task: an MLP on independent frames (marker predictor with occlusion
// augmentation, or joint predictor).
class MlpTask : public TrainTask {
 public:
  MlpTask(ModelRole kind, const TrainingSet& ds, const TrainOptions& o, const NetSpec& spec,
          uint64_t init_seed)
      : kind_(kind), data_(kind, ds, o), net_(spec, make_cpu_generator(init_seed)),
        batch_(o.trainer.batch_size) {}
  torch::nn::Module& module() override { return *net_; }
  int64_t train_size() const override { return data_.train_size(); }
  int64_t val_size() const override { return data_.val_size(); }
  int64_t batches() const override { return (train_size() + batch_ - 1) / batch_; }
  NormTensors compute_norm(const NetOptions& n) const override {
    return data_.compute_norm(n.normalize, n.std_floor, n.shared_output_scale);
  }
  void freeze(int n) override {
    const auto& layers = net_->layers();
    for (int i = 0; i < n && i < int(layers.size()); ++i)
      for (torch::Tensor& p : layers[size_t(i)]->parameters()) p.set_requires_grad(false);
  }
  void begin_epoch(Rng& rng) override { shuffle_indices(rng, &order_, train_size()); }
  torch::Tensor batch_loss(int64_t b, const NormTensors& norm, Rng& rng, at::Generator* dropout,
                           int64_t* samples) override {
    const int64_t begin = b * batch_, n = std::min(batch_, train_size() - begin);
    torch::Tensor x, y;
    data_.batch(order_.data() + begin, n, rng, &x, &y);
    const torch::Tensor out = net_->forward((x - norm.in_mean) / norm.in_std, dropout);
    *samples = n;
    return torch::mse_loss(out, (y - norm.out_mean) / norm.out_std);
  }
  EvalResult validate(const NormTensors& norm) override {
    return evaluate(*net_, norm, data_.val_x(), data_.val_y(), data_.val_visible(), kind_,
                    data_.num_markers());
  }

 private:
  ModelRole kind_;
  TrainData data_;
  MlpNet net_;
  int64_t batch_;
  std::vector<int64_t> order_;
};

// Over the trainable parameters only: a frozen layer gets no update and no weight decay.
torch::optim::Adam make_adam(torch::nn::Module& net, const TrainerOptions& t, double lr) {
  std::vector<torch::Tensor> trainable;
  for (const torch::Tensor& p : net.parameters())
    if (p.requires_grad()) trainable.push_back(p);
  return torch::optim::Adam(trainable, torch::optim::AdamOptions(lr)
                                                  .betas({t.adam_beta1, t.adam_beta2})
                                                  .eps(t.adam_eps)
                                                  .weight_decay(t.weight_decay));
}

std::string format_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

void set_lr(torch::optim::Adam& opt, double lr) {
  for (auto& group : opt.param_groups())
    static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
}

// The checkpoints' description of the network: which model, its spec, its inputs, the data.
CheckpointMeta checkpoint_meta(ModelRole kind, const TrainingSet& ds, const TrainOptions& o) {
  CheckpointMeta meta;
  meta.kind = kind;
  meta.spec = make_net_spec(kind, o, ds.num_markers(), ds.num_joints());
  meta.marker_options = effective_marker_inputs(o);
  if (kind == ModelRole::kJoint) {
    meta.marker_options.marker_input_mask = false;
    meta.marker_options.time_since_seen_inputs = false;
    meta.marker_options.hold_hidden_inputs = false;
  }
  meta.fingerprint = ds.fingerprint();
  meta.config_toml = to_toml(o);
  return meta;
}

struct RunPaths {
  std::string dir, best, last, log;
};

RunPaths make_run_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  FT_CHECK_INPUT(!ec, dir, "cannot create the model directory: ", ec.message());
  return {dir, dir + "/best.pt", dir + "/last.pt", dir + "/log.csv"};
}

// "epoch 12/300 loss 0.0678, val 0.0712 (3.05 cm), no val improvement 3/11": the ETA counts
// to max_epochs; the patience says how close early stopping is.
std::string epoch_status(ModelRole kind, const TrainState& st, const TrainerOptions& t, int epoch,
                         double loss) {
  char buf[256];
  int n = std::snprintf(buf, sizeof buf, "epoch %d/%d loss %.4g", epoch, t.max_epochs, loss);
  if (!st.log.empty())
    std::snprintf(buf + n, sizeof buf - size_t(n), ", val %.4g (%.3g %s), no val improvement %d/%d",
                  st.log.back().val_loss, st.log.back().val_rmse_report,
                  kind == ModelRole::kMarker ? "cm" : "deg", st.early_stop_wait,
                  t.early_stop_patience);
  return std::string(buf);
}

// One epoch's batches (forward, backward, Adam step). Returns the summed loss (times each
// batch's samples); *samples = the samples trained. A non-finite loss throws, naming where.
double train_epoch(ModelRole kind, TrainTask& task, torch::optim::Adam& optimizer,
                   const NormTensors& norm, Rng& rng, at::Generator& dropout, const TrainState& st,
                   const TrainerOptions& t, const RunPaths& paths, core::Progress& progress,
                   int64_t* samples) {
  const int epoch = st.epoch + 1;
  const int64_t batches = task.batches();
  task.begin_epoch(rng);
  double loss_sum = 0.0;
  int64_t done = 0;
  for (int64_t b = 0; b < batches; ++b) {
    int64_t n = 0;
    const torch::Tensor loss = task.batch_loss(b, norm, rng, &dropout, &n);
    const double value = loss.item<double>();
    if (!std::isfinite(value)) {
      const std::string kept =
          st.epoch > 0 ? "the last good checkpoint (epoch " + std::to_string(st.epoch) +
                             ") is kept in " + paths.last
                       : std::string("no checkpoint was written yet");
      throw core::InputError(paths.dir, std::string("training diverged: the ") + to_string(kind) +
                                      " predictor's loss is " + (std::isnan(value) ? "NaN" : "infinite") +
                                      " at epoch " + std::to_string(epoch) + ", batch " +
                                      std::to_string(b + 1) + " of " + std::to_string(batches) +
                                      " (lr " + format_number(st.lr) + "); " + kept +
                                      "; lower trainer.lr or check the data");
    }
    optimizer.zero_grad();
    loss.backward();
    optimizer.step();
    loss_sum += value * double(n);
    done += n;
    progress.add(1);
    if (b % 64 == 0) progress.set_status(epoch_status(kind, st, t, epoch, loss_sum / double(done)));
  }
  *samples = done;
  return loss_sum;
}

// Early stopping (Keras EarlyStopping semantics) and the learning rate on a plateau (Keras
// ReduceLROnPlateau semantics, for the next epoch) after epoch st->epoch's validation loss.
// Returns whether it is the best epoch so far (its weights become best.pt).
bool update_schedule(ModelRole kind, double val_loss, const TrainerOptions& t,
                     torch::optim::Adam& optimizer, TrainState* st) {
  bool best = false;
  if (val_loss < st->best_val - t.min_delta) {
    st->best_val = val_loss;
    st->best_epoch = st->epoch;
    st->early_stop_wait = 0;
    best = true;
  } else {
    ++st->early_stop_wait;
  }
  if (val_loss < st->plateau_best - t.min_delta) {
    st->plateau_best = val_loss;
    st->plateau_wait = 0;
  } else if (++st->plateau_wait >= t.lr_patience) {
    const double next = std::max(st->lr * t.lr_factor, t.min_lr);
    if (next < st->lr) {
      core::log_debug(to_string(kind), " predictor: epoch ", st->epoch, ": learning rate ", st->lr, " -> ", next);
      st->lr = next;
      set_lr(optimizer, st->lr);
    }
    st->plateau_wait = 0;
  }
  if (st->early_stop_wait >= t.early_stop_patience) {
    st->finished = true;
    st->stop_reason = "early stop";
  } else if (st->epoch >= t.max_epochs) {
    st->finished = true;
    st->stop_reason = "max epochs";
  }
  return best;
}

// Continues last.pt (resume) into the net, optimizer, normalization, state and random states.
void resume_run(ModelRole kind, const RunPaths& paths, const CheckpointMeta& meta,
                const TrainOptions& o, torch::nn::Module& net, torch::optim::Adam& optimizer,
                NormTensors* norm, TrainState* st, Rng* rng, at::Generator* dropout) {
  load_last_checkpoint(paths.last, net, optimizer, norm, meta, st, rng, dropout);
  set_lr(optimizer, st->lr);
  if (st->finished && st->stop_reason == "max epochs" && o.trainer.max_epochs > st->epoch) {
    st->finished = false;  // a larger --max-epochs continues a run that hit the old limit
    st->stop_reason.clear();
  }
  core::log_info(to_string(kind), " predictor: resuming ", paths.dir, " after epoch ", st->epoch,
           st->finished ? " (already finished)" : "");
}

void summarize_state(const TrainState& st, ModelTrainSummary* sum) {
  sum->epochs = st.epoch;
  sum->best_epoch = st.best_epoch;
  sum->best_val_loss = st.best_val;
  sum->finished = st.finished;
  sum->stop_reason = st.stop_reason;
  sum->log = st.log;
}

}  // namespace

namespace detail {

std::unique_ptr<TrainTask> make_frame_task(ModelRole model, const TrainingSet& ds, const TrainOptions& o,
                                           const NetSpec& spec, uint64_t seed) {
  return std::make_unique<MlpTask>(model, ds, o, spec, seed);
}

}  // namespace detail

ModelTrainSummary train_model(ModelRole kind, const TrainingSet& ds, const TrainOptions& o,
                              const std::string& dir, bool resume, const TrainHooks& hooks) {
  o.validate("training options");
  FT_CHECK_INPUT(kind == ModelRole::kMarker || ds.has_angles(), dir,
                 "the joint predictor needs angles; the dataset has none (data.targets = \"none\")");
  const int step_threads = o.trainer.batch_size < o.trainer.parallel_min_batch ? 1 : o.threads;
  torch::set_num_threads(o.threads);
  const RunPaths paths = make_run_dir(dir);
  const CheckpointMeta meta = checkpoint_meta(kind, ds, o);

  const uint64_t tag = kind == ModelRole::kMarker ? 0 : 1000;
  const std::unique_ptr<TrainTask> task = learn_net_ops(meta.spec.kind())
      .make_task(kind, ds, o, meta.spec, core::derive_seed(o.seed, tag + 1));
  torch::nn::Module& net = task->module();
  at::Generator dropout_gen = make_cpu_generator(core::derive_seed(o.seed, tag + 2));
  Rng rng(core::derive_seed(o.seed, tag + 3));
  const bool continuing = resume && core::path_exists(paths.last);
  const bool fine_tune = !o.fine_tune.init.empty();
  NormTensors norm;
  std::string init_path;
  if (fine_tune) {
    init_path = init_checkpoint_path(o.fine_tune.init, kind);
    // Weights and normalization of the init run (train_options.h says why the statistics
    // are kept); a resumed run has them in last.pt already.
    if (!continuing) load_init_checkpoint(init_path, meta, net, &norm);
    task->freeze(o.fine_tune.freeze_layers);
  }
  TrainState st;
  st.lr = fine_tune && o.fine_tune.lr > 0.0 ? o.fine_tune.lr : o.trainer.lr;
  torch::optim::Adam optimizer = make_adam(net, o.trainer, st.lr);

  ModelTrainSummary sum;
  sum.kind = kind;
  sum.dir = dir;
  sum.architecture = meta.spec.describe();
  sum.parameters = meta.spec.num_parameters();
  sum.train_samples = task->train_size();
  sum.val_samples = task->val_size();
  if (fine_tune) {
    sum.init = init_path;
    sum.frozen_layers = o.fine_tune.freeze_layers;
  }
  if (continuing) {
    resume_run(kind, paths, meta, o, net, optimizer, &norm, &st, &rng, &dropout_gen);
    sum.resumed = true;
  } else if (!fine_tune) {
    norm = task->compute_norm(net_options(kind, o));
  }
  sum.start_epoch = st.epoch;

  const int remaining = st.finished ? 0 : std::max(0, o.trainer.max_epochs - st.epoch);
  core::Progress::Options popt;
  popt.unit = "batches";
  popt.enabled = o.output.progress && remaining > 0;
  core::Progress progress(std::string("train ") + to_string(kind), int64_t(remaining) * task->batches(), popt);
  const auto run_start = Clock::now();
  double train_seconds = 0.0;
  int64_t trained_samples = 0;

  while (!st.finished && st.epoch < o.trainer.max_epochs) {
    const int epoch = st.epoch + 1;
    const auto t0 = Clock::now();
    net.train();
    torch::set_num_threads(step_threads);
    int64_t done = 0;
    const double loss_sum = train_epoch(kind, *task, optimizer, norm, rng, dropout_gen, st,
                                        o.trainer, paths, progress, &done);
    train_seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    trained_samples += done;
    torch::set_num_threads(o.threads);
    const EvalResult val = task->validate(norm);
    if (!std::isfinite(val.loss))
      throw core::InputError(dir, std::string("training diverged: the ") + to_string(kind) +
                                " predictor's validation loss is not finite after epoch " +
                                std::to_string(epoch) + "; the last good checkpoint is kept in " +
                                paths.last);
    EpochRecord rec;
    rec.epoch = epoch;
    rec.train_loss = done ? loss_sum / double(done) : 0.0;
    rec.val_loss = val.loss;
    rec.val_rmse = val.rmse;
    rec.val_rmse_report = val.rmse * report_scale(kind);
    rec.lr = st.lr;
    st.epoch = epoch;
    if (update_schedule(kind, val.loss, o.trainer, optimizer, &st))
      save_best_checkpoint(paths.best, net, norm, meta, epoch, val.loss);
    rec.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    st.log.push_back(rec);
    save_last_checkpoint(paths.last, net, optimizer, norm, meta, st, rng, dropout_gen);
    core::write_text_file_atomic(paths.log, log_csv(kind, st.log));
    progress.set_status(epoch_status(kind, st, o.trainer, epoch, rec.train_loss));
    core::log_debug(to_string(kind), " epoch ", epoch, ": train ", rec.train_loss, " val ", rec.val_loss,
              " rmse ", rec.val_rmse_report, (kind == ModelRole::kMarker ? " cm" : " deg"));
    if (hooks.after_epoch && !hooks.after_epoch(rec)) {
      st.stop_reason = "interrupted";
      break;
    }
  }
  progress.finish();
  if (!st.finished && st.stop_reason.empty() && st.epoch >= o.trainer.max_epochs) {
    // Resumed with a lower --max-epochs than the epochs already done.
    st.stop_reason = "max epochs";
  }
  sum.seconds = std::chrono::duration<double>(Clock::now() - run_start).count();
  sum.samples_per_second = train_seconds > 0 ? double(trained_samples) / train_seconds : 0.0;
  summarize_state(st, &sum);
  if (!core::path_exists(paths.log)) core::write_text_file_atomic(paths.log, log_csv(kind, st.log));
  if (o.output.plot && !st.log.empty())
    plot_training_curve(o.output, paths.log, dir + "/curve.png",
                        std::string(to_string(kind)) + " predictor " + sum.architecture);
  if (st.best_epoch > 0) {
    NormTensors best_norm;
    load_checkpoint_weights(paths.best, meta.spec, net, &best_norm);
    sum.figures = figures_of(task->validate(best_norm), kind);
  }
  return sum;
}

}  // namespace fingertrack::learn
