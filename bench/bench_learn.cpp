// Training throughput of the two reference-size networks (samples per second, one epoch of
// forward + backward + Adam at batch 32), the cost of one augmented marker-predictor
// sample, and of one augmented sequence window (learn/sequence.h). Data: sessions made
// with the reference hand model's forward kinematics.
// Check that torch's sgemm_ binds to OpenBLAS:
//   LD_DEBUG=bindings bench_learn 2>&1 | grep "sgemm_'"
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <random>
#include <tuple>

#include "fingertrack/core/log.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/io/session.h"
#include "fingertrack/learn/augmentation.h"
#include "fingertrack/core/files.h"
#include "fingertrack/learn/dataset.h"
#include "fingertrack/learn/sequence.h"
#include "fingertrack/learn/trainer.h"

namespace fingertrack {
namespace {

io::Session make_session(const hand::HandModel& model, const std::string& subject, int64_t frames, uint64_t seed) {
  const int M = model.num_markers(), J = model.num_dofs();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  io::Session s;
  s.subject = subject;
  s.session = subject + "_bench";
  s.marker_names = model.marker_names();
  s.joint_names = model.joint_names();
  s.hand_model = model.config_text();
  s.resize(frames);
  s.truth_angles.resize(size_t(frames * J));
  s.truth_X_WH.assign(size_t(frames * 7), 0.0f);
  const Eigen::VectorXd lo = model.lower_limits(), hi = model.upper_limits();
  std::vector<double> phase(static_cast<size_t>(J)), q(static_cast<size_t>(J));
  for (double& p : phase) p = 6.283 * u(rng);
  hand::HandData data = model.make_data();
  for (int64_t t = 0; t < frames; ++t) {
    for (int j = 0; j < J; ++j)
      q[size_t(j)] = 0.5 * (lo[j] + hi[j]) + 0.4 * (hi[j] - lo[j]) * std::sin(0.05 * t * (1 + j % 5) + phase[size_t(j)]);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(0.01 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    model.forward_kinematics(X, q.data(), &data);
    for (int m = 0; m < M; ++m) {
      s.markers_visible[size_t(t * M + m)] = 1;
      for (int k = 0; k < 3; ++k) s.markers_p_W[size_t((t * M + m) * 3 + k)] = float(data.p_WM(k, m));
    }
    for (int j = 0; j < J; ++j) s.truth_angles[size_t(t * J + j)] = float(q[size_t(j)]);
    s.truth_X_WH[size_t(t * 7 + 3)] = 1.0f;
  }
  return s;
}

const learn::TrainingSet& bench_dataset() {
  static const learn::TrainingSet ds = [] {
    // CMake compiles this file by its absolute path: the source tree is two levels up.
    const std::filesystem::path root = std::filesystem::path(__FILE__).parent_path().parent_path();
    const hand::HandModel model = hand::HandModel::load((root / "configs/hand/pavllo2018.toml").string());
    const io::Session train = make_session(model, "S1", 20000, 1), val = make_session(model, "S2", 1000, 2);
    learn::DataOptions d;
    d.targets = learn::TargetSource::kTruth;
    return learn::make_training_set({&train, &val}, {"train", "val"}, d, "bench");
  }();
  return ds;
}

// One epoch on 20000 frames with `threads` torch threads for the steps; reports the trainer's own training throughput (excluding the
// validation pass and checkpoint writing) and the whole epoch's rate.
void BM_TrainEpoch(benchmark::State& state) {
  core::set_log_level(core::LogLevel::kWarn);
  const learn::ModelRole kind = state.range(0) == 0 ? learn::ModelRole::kMarker : learn::ModelRole::kJoint;
  learn::TrainOptions o;
  o.threads = int(state.range(1));
  o.trainer.parallel_min_batch = 1;  // the steps use `threads` too (measures both)
  o.data.targets = learn::TargetSource::kTruth;
  o.trainer.max_epochs = 1;
  o.output.plot = false;
  o.output.progress = false;
  const learn::TrainingSet& ds = bench_dataset();
  const std::string dir = (std::filesystem::temp_directory_path() / "ft_bench_learn").string();
  double train_rate = 0.0;
  int64_t samples = 0;
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    const learn::ModelTrainSummary s = learn::train_model(kind, ds, o, dir, false);
    train_rate = s.samples_per_second;
    samples += s.train_samples;
  }
  std::filesystem::remove_all(dir);
  state.counters["train_samples_per_s"] = train_rate;
  state.counters["epoch_samples_per_s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(to_string(kind)) + " " +
                 learn::make_net_spec(kind, o, ds.num_markers(), ds.num_joints()).describe() + ", " +
                 std::to_string(o.threads) + " threads");
}
BENCHMARK(BM_TrainEpoch)
    ->ArgsProduct({{0, 1}, {1, 2}})
    ->ArgNames({"model", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(2);

// Draw an occlusion, re-align on the visible markers, write input and target.
void BM_MarkerSample(benchmark::State& state) {
  const learn::TrainingSet& ds = bench_dataset();
  learn::MarkerSampleLayout layout;
  layout.template_H = ds.template_H;
  layout.alignment_markers = ds.alignment_markers;
  const learn::OcclusionSampler sampler(learn::OcclusionOptions{}, layout, ds.marker_names, {}, "bench");
  learn::Rng rng(1);
  std::vector<uint8_t> vis(9);
  std::vector<float> in(27), out(27);
  int64_t i = 0;
  for (auto _ : state) {
    sampler.sample(&ds.train.markers_O[size_t(i % ds.train.frames) * 27], rng, vis.data(), in.data(), out.data());
    benchmark::DoNotOptimize(out.data());
    ++i;
  }
  state.SetItemsProcessed(i);
}
BENCHMARK(BM_MarkerSample);

// One window of 64 frames (inputs with mask and time since seen) per iteration, by kind
// (0 temporal, 1 recorded, 2 per-frame, 3 none, 4 the default mixture); items = frames, to
// compare with BM_MarkerSample. Data: the bench sessions written to files (sequences
// re-read them), marker 5 really hidden one third of the time.
void BM_SequenceWindow(benchmark::State& state) {
  core::set_log_level(core::LogLevel::kWarn);
  static const std::string dir =
      (std::filesystem::temp_directory_path() / "ft_bench_sequences").string();
  static const learn::TrainingSet ds = [] {
    const std::filesystem::path root = std::filesystem::path(__FILE__).parent_path().parent_path();
    const hand::HandModel model = hand::HandModel::load((root / "configs/hand/pavllo2018.toml").string());
    std::filesystem::create_directories(dir);
    std::string manifest = "name = \"bench\"\n";
    for (const auto& [subject, split, frames] : {std::tuple{"S1", "train", 20000},
                                                 std::tuple{"S2", "val", 1000}}) {
      io::Session s = make_session(model, subject, frames, 1);
      const int M = s.num_markers();
      for (int64_t t = 0; t < s.num_frames; ++t)
        if ((t / 40) % 3 == 1) {
          s.markers_visible[size_t(t * M + 5)] = 0;
          for (int k = 0; k < 3; ++k) s.markers_p_W[size_t((t * M + 5) * 3 + k)] = NAN;
        }
      io::write_session(dir + "/" + subject + ".h5", s);
      manifest += std::string("\n[[sessions]]\nfile = \"") + subject + ".h5\"\nsubject = \"" +
                  subject + "\"\nsplit = \"" + split + "\"\n";
    }
    core::write_text_file_atomic(dir + "/manifest.toml", manifest);
    learn::DataOptions d;
    d.targets = learn::TargetSource::kTruth;
    return learn::load_training_set(dir, d);
  }();
  learn::SequenceOptions o;
  const int kind = int(state.range(0));
  if (kind < 4) {
    o.temporal_weight = kind == 0;
    o.recorded_weight = kind == 1;
    o.per_frame_weight = kind == 2;
    o.none_weight = kind == 3;
  }
  const learn::SequenceSplit split = learn::load_sequence_split(ds, "train", o);
  learn::MarkerSampleLayout layout;
  layout.template_H = ds.template_H;
  layout.alignment_markers = ds.alignment_markers;
  layout.inputs.marker_input_mask = true;
  layout.inputs.time_since_seen_inputs = true;
  const learn::SequenceSampler sampler(split, layout, o, learn::OcclusionOptions{}, ds.marker_names, "bench");
  std::vector<float> x(size_t(o.length) * sampler.input_size()),
      y(size_t(o.length) * sampler.output_size()), w(size_t(o.length) * sampler.num_markers());
  learn::Rng rng(1);
  int64_t frames = 0;
  for (auto _ : state) {
    sampler.sample(rng, x.data(), y.data(), w.data());
    benchmark::DoNotOptimize(y.data());
    frames += o.length;
  }
  state.SetItemsProcessed(frames);
  state.SetLabel(kind < 4 ? to_string(learn::SequenceOcclusion(kind)) : "mixture");
}
BENCHMARK(BM_SequenceWindow)->DenseRange(0, 4)->ArgName("kind");

}  // namespace
}  // namespace fingertrack

BENCHMARK_MAIN();
