// Per-frame latency of the real-time Tracker (one hand, batch 1, one thread) on the reference
// models, beside the same two networks run through the TorchScript interpreter, measured in
// the same run. Counters: median_us and p99_us of single frames (BM_TrackerFrame also the
// floor_* of each frame's fastest pass and the frames whose visible set changed, to tell the
// pipeline's tail from the machine's); frames_per_s for two hands. half = 1: half-precision
// weights (TrackerOptions::weight_precision).
// gru = 1: the recurrent marker net of configs/train/gru.toml's size (one GRU layer of 128
// hidden, a dense head of 200, 200 that also sees the inputs, mask and time-since-seen
// inputs: 5M = 45 inputs) with random weights in front of the reference joint net; its
// TorchScript counterpart is `step` + predict_joints.
// net = 0 / 1 / 2 / 3 (BM_TrackerFrame, BM_EigenNetworks): the mlp, a gru of that size whose
// head sees the state only, a temporal convolution (tcn) of 6 layers of 64 channels (kernel
// 2, dilations 1-32: 64 frames of receptive field, 4013 floats of state), or gru.toml's net
// (marker.head_sees_inputs: the head's first layer also sees the 45 inputs); random weights,
// the same inputs.
//
// Data: the reference models and configs/hand/pavllo2018.toml through the toolkit's data
// folder (data_file: <bin>/../share/fingertrack in the build tree, or $FINGERTRACK_DATA_DIR).
#include <benchmark/benchmark.h>
#include <torch/script.h>
#include <torch/utils.h>  // torch::set_num_threads

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "fingertrack/core/data_files.h"
#include "fingertrack/core/files.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/runtime/model_bundle.h"
#include "fingertrack/runtime/reference_model.h"
#include "fingertrack/runtime/tracker.h"
#include "../tests/runtime/random_nets.h"

namespace fingertrack {
namespace {

long rss_kb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::strtol(line.c_str() + 6, nullptr, 10);
  return -1;
}

// Everything the benchmarks share, made once.
struct Fixture {
  runtime::ModelBundle bundle, gru_bundle, tcn_bundle, gru_sees_bundle;
  std::string model_path, gru_model_path, tcn_model_path, gru_sees_model_path;
  int M = 0;
  // Frames from the hand model's kinematics under a moving pose.
  std::vector<float> p;       // [T, M, 3]
  std::vector<uint8_t> full;  // [T, M] all visible
  std::vector<uint8_t> occl;  // [T, M] changing occlusions (1-2 markers, sometimes none)
  int T = 2000;
  long rss_start_kb = 0, rss_tracker_kb = 0, rss_frames_kb = 0;

  Fixture() {
    rss_start_kb = rss_kb();
    const std::string hand_path = core::data_file("configs/hand/pavllo2018.toml");
    bundle = runtime::load_reference_model(core::data_file("reference/pavllo2018"),
                                  core::read_text_file(hand_path), hand_path);
    model_path = "/tmp/fingertrack_bench_reference.pt";
    runtime::save_model_file(model_path, bundle);
    gru_bundle = testing::with_random_gru(bundle, {128}, 3, 0.01f, {200, 200});
    gru_model_path = "/tmp/fingertrack_bench_gru.pt";
    runtime::save_model_file(gru_model_path, gru_bundle);
    gru_sees_bundle = testing::with_random_gru(bundle, {128}, 3, 0.01f, {200, 200}, true);
    gru_sees_model_path = "/tmp/fingertrack_bench_gru_sees.pt";
    runtime::save_model_file(gru_sees_model_path, gru_sees_bundle);
    tcn_bundle = testing::with_random_tcn(bundle, {64, 64, 64, 64, 64, 64}, 3);
    tcn_model_path = "/tmp/fingertrack_bench_tcn.pt";
    runtime::save_model_file(tcn_model_path, tcn_bundle);
    M = bundle.num_markers();
    const hand::HandModel hand = hand::HandModel::parse(bundle.hand_model, hand_path);
    hand::HandData d = hand.make_data();
    std::vector<double> q(hand.num_dofs());
    p.resize(size_t(T) * M * 3);
    full.assign(size_t(T) * M, 1);
    occl.assign(size_t(T) * M, 1);
    for (int t = 0; t < T; ++t) {
      const double s = t / 100.0;
      for (int k = 0; k < hand.num_dofs(); ++k) q[k] = 0.3 + 0.25 * std::sin(1.3 * s + k);
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.linear() = Eigen::AngleAxisd(0.8 * std::sin(0.5 * s), Eigen::Vector3d(0, 1, 0.3).normalized())
                       .toRotationMatrix();
      X.translation() = Eigen::Vector3d(0.2 * std::sin(s), 1.2, 0.1 * s);
      hand.forward_kinematics(X, q.data(), &d);
      for (int m = 0; m < M; ++m)
        for (int k = 0; k < 3; ++k) p[(size_t(t) * M + m) * 3 + k] = float(d.p_WM(k, m));
      // Occlusion pattern: a fingertip hidden for 30 frames in every 50, a second one
      // hidden in part of that; changes of the visible set every few frames.
      const int phase = t % 50;
      if (phase < 30) occl[size_t(t) * M + 3 + (t / 50) % 6] = 0;
      if (phase >= 10 && phase < 20) occl[size_t(t) * M + 3 + (t / 50 + 2) % 6] = 0;
    }
  }
};

Fixture& fixture() {
  static Fixture f;
  return f;
}

const runtime::ModelBundle& net_bundle(const Fixture& f, int64_t net) {
  return net == 3   ? f.gru_sees_bundle
         : net == 2 ? f.tcn_bundle
         : net == 1 ? f.gru_bundle
                    : f.bundle;
}
const std::string& net_model_path(const Fixture& f, int64_t net) {
  return net == 3   ? f.gru_sees_model_path
         : net == 2 ? f.tcn_model_path
         : net == 1 ? f.gru_model_path
                    : f.model_path;
}

void report_percentiles(benchmark::State& state, std::vector<double>& us) {
  if (us.empty()) return;
  std::sort(us.begin(), us.end());
  state.counters["median_us"] = us[us.size() / 2];
  state.counters["p99_us"] = us[std::min(us.size() - 1, size_t(0.99 * double(us.size())))];
}

// The whole Tracker pipeline, one frame per iteration.
void BM_TrackerFrame(benchmark::State& state) {
  Fixture& f = fixture();
  const bool occluded = state.range(0) != 0;
  const int64_t net = state.range(1);
  // blend = 1: the same model with a classical blend (every alpha 0.5): the affine
  // combination streamed and mixed in, its added cost per frame.
  runtime::ModelBundle b = runtime::load_model_file(net_model_path(f, net));
  if (state.range(2) != 0) b.classical_blend.alpha.setConstant(b.num_markers(), b.classical_blend.bins(), 0.5f);
  // half = 1: TrackerOptions::weight_precision = kHalf, 0: float.
  runtime::TrackerOptions opt;
  opt.weight_precision = state.range(3) != 0 ? runtime::WeightPrecision::kHalf : runtime::WeightPrecision::kFloat;
  runtime::Tracker tr(std::move(b), opt);
  f.rss_tracker_kb = rss_kb();
  const std::vector<uint8_t>& vis = occluded ? f.occl : f.full;
  std::vector<double> us, us_change, us_same;  // all frames; visible set changed or not
  // Per frame of the fixture, the fastest of its passes (the loop replays the T frames ~50
  // times): the frame's own cost without preemption. Its p99 is the pipeline's tail; the
  // rest of p99_us is the machine's (interrupts, the other processes on the core).
  std::vector<double> floor_us(size_t(f.T), 1e30);
  us.reserve(1 << 20);
  us_change.reserve(1 << 18);
  us_same.reserve(1 << 20);
  int t = 0;
  double time = 0.0;
  for (int i = 0; i < 200; ++i, ++t, time += 0.01)  // warm-up
    tr.update(time, &f.p[size_t(t % f.T) * f.M * 3], &vis[size_t(t % f.T) * f.M], f.M);
  for (auto _ : state) {
    const size_t k = size_t(t % f.T), prev = size_t((t + f.T - 1) % f.T);
    const auto t0 = std::chrono::steady_clock::now();
    const runtime::TrackerFrame& out = tr.update(time, &f.p[k * f.M * 3], &vis[k * f.M], f.M);
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(out.angles.data());
    const double s = std::chrono::duration<double>(t1 - t0).count();
    state.SetIterationTime(s);
    if (us.size() < us.capacity()) us.push_back(s * 1e6);
    floor_us[k] = std::min(floor_us[k], s * 1e6);
    const bool change = !std::equal(&vis[k * f.M], &vis[k * f.M] + f.M, &vis[prev * f.M]);
    std::vector<double>& split = change ? us_change : us_same;
    if (split.size() < split.capacity()) split.push_back(s * 1e6);
    ++t;
    time += 0.01;
  }
  f.rss_frames_kb = rss_kb();
  report_percentiles(state, us);
  // The tail's source: frames whose visible set changed (the AffineFiller and the offsets
  // start over for the changed markers) against the others.
  if (!us_change.empty()) {
    std::sort(us_change.begin(), us_change.end());
    std::sort(us_same.begin(), us_same.end());
    state.counters["change_frac"] = double(us_change.size()) / double(us.size());
    state.counters["change_median_us"] = us_change[us_change.size() / 2];
    state.counters["same_median_us"] = us_same[us_same.size() / 2];
    state.counters["same_p99_us"] =
        us_same[std::min(us_same.size() - 1, size_t(0.99 * double(us_same.size())))];
  }
  floor_us.erase(std::remove(floor_us.begin(), floor_us.end(), 1e30), floor_us.end());
  if (!floor_us.empty()) {
    std::sort(floor_us.begin(), floor_us.end());
    state.counters["floor_median_us"] = floor_us[floor_us.size() / 2];
    state.counters["floor_p99_us"] =
        floor_us[std::min(floor_us.size() - 1, size_t(0.99 * double(floor_us.size())))];
    state.counters["floor_max_us"] = floor_us.back();
  }
  state.counters["rss_start_MB"] = f.rss_start_kb / 1024.0;
  state.counters["rss_after_tracker_MB"] = f.rss_tracker_kb / 1024.0;
  state.counters["rss_after_frames_MB"] = f.rss_frames_kb / 1024.0;
}
BENCHMARK(BM_TrackerFrame)
    ->ArgsProduct({{0, 1}, {0, 1, 2, 3}, {0, 1}, {0, 1}})
    ->ArgNames({"occluded", "net", "blend", "half"})
    ->UseManualTime()
    ->MinTime(2.0);

// The two networks alone in plain Eigen (what the tracker runs), batch 1; gru / tcn: one step
// of the marker net (its state carried from iteration to iteration). packed = 1: with the
// layers' packed copies (pack_weights, as the Tracker runs them), 2: packed in half
// precision, 0: column-major only.
void BM_EigenNetworks(benchmark::State& state) {
  Fixture& f = fixture();
  const int64_t net = state.range(0);
  runtime::ModelBundle b = net_bundle(f, net);
  if (state.range(1) != 0)
    runtime::pack_weights(&b, state.range(1) == 2 ? runtime::WeightPrecision::kHalf : runtime::WeightPrecision::kFloat);
  const int w = b.joint_net.max_width();
  std::vector<float> a(w), c(w), x(b.marker_net_inputs(), 0.0f), y(27), q(26);
  std::vector<float> s(b.marker_state_size(), 0.0f), scratch(runtime::marker_net_scratch_size(b));
  for (int i = 0; i < 27; ++i) x[i] = b.template_H.data()[i];
  std::vector<double> us;
  us.reserve(1 << 20);
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    runtime::marker_net_step(b, x.data(), s.data(), y.data(), s.data(), scratch.data());
    runtime::mlp_forward(b.joint_net, b.joint_norm, y.data(), q.data(), a.data(), c.data());
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(q.data());
    const double sec = std::chrono::duration<double>(t1 - t0).count();
    state.SetIterationTime(sec);
    if (us.size() < us.capacity()) us.push_back(sec * 1e6);
  }
  report_percentiles(state, us);
}
BENCHMARK(BM_EigenNetworks)
    ->ArgsProduct({{0, 1, 2, 3}, {0, 1, 2}})
    ->ArgNames({"net", "packed"})
    ->UseManualTime()
    ->MinTime(1.0);

// The same two networks through the TorchScript interpreter: loaded module, InferenceMode,
// one thread, batch 1 (predict_markers, or gru: step with its state, then predict_joints).
void BM_TorchScriptNetworks(benchmark::State& state) {
  Fixture& f = fixture();
  torch::set_num_threads(1);
  const bool gru = state.range(1) != 0;
  torch::jit::Module m = torch::jit::load(gru ? f.gru_sees_model_path : f.model_path);
  m.eval();
  const std::string marker_method = gru ? "step" : "predict_markers";
  const bool frozen = state.range(0) != 0;
  if (frozen) m = torch::jit::freeze(m, std::vector<std::string>{marker_method, "predict_joints"});
  torch::jit::Method pm = m.get_method(marker_method), pj = m.get_method("predict_joints");
  torch::InferenceMode guard;
  const runtime::ModelBundle& b = gru ? f.gru_sees_bundle : f.bundle;
  torch::Tensor x = torch::zeros({1, b.marker_net_inputs()});
  x.narrow(1, 0, 27).copy_(torch::from_blob(f.bundle.template_H.data(), {1, 27}, torch::kFloat32));
  torch::Tensor s = torch::zeros({1, b.marker_state_size()});
  auto markers = [&]() {
    if (!gru) return pm({x}).toTensor();
    auto r = pm({x, s}).toTuple();
    s = r->elements()[1].toTensor();
    return r->elements()[0].toTensor();
  };
  std::vector<double> us;
  us.reserve(1 << 20);
  for (int i = 0; i < 100; ++i) pj({markers()});
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    torch::Tensor q = pj({markers()}).toTensor();
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(q.data_ptr<float>());
    const double sec = std::chrono::duration<double>(t1 - t0).count();
    state.SetIterationTime(sec);
    if (us.size() < us.capacity()) us.push_back(sec * 1e6);
  }
  report_percentiles(state, us);
  state.counters["torch_threads"] = torch::get_num_threads();
}
BENCHMARK(BM_TorchScriptNetworks)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"frozen", "gru"})
    ->UseManualTime()
    ->MinTime(1.0);

// Resident memory of the runtime beyond libtorch: RSS growth per additional Tracker (the
// first one also pays torch's one-time TorchScript initialisation, reported apart).
void BM_TrackerMemory(benchmark::State& state) {
  Fixture& f = fixture();
  for (auto _ : state) {
    const long before_first = rss_kb();
    std::vector<std::unique_ptr<runtime::Tracker>> trackers;
    trackers.push_back(std::make_unique<runtime::Tracker>(f.model_path));
    const long after_first = rss_kb();
    for (int i = 0; i < 10; ++i) trackers.push_back(std::make_unique<runtime::Tracker>(f.model_path));
    for (auto& tr : trackers)
      for (int t = 0; t < 50; ++t)
        tr->update(0.01 * t, &f.p[size_t(t) * f.M * 3], &f.occl[size_t(t) * f.M], f.M);
    const long after_more = rss_kb();
    state.counters["first_tracker_MB"] = double(after_first - before_first) / 1024.0;
    state.counters["per_tracker_KB"] = double(after_more - after_first) / 10.0;
    const runtime::ModelBundle& b = trackers[0]->bundle();
    size_t weights = 0;
    for (const runtime::Mlp* net : {std::get_if<runtime::Mlp>(&b.marker_net), &b.joint_net})
      if (net)
        for (const runtime::DenseLayer& l : net->layers) weights += size_t(l.W.size() + l.b.size());
    state.counters["weights_KB"] = double(weights * sizeof(float)) / 1024.0;
  }
}
BENCHMARK(BM_TrackerMemory)->Iterations(1);

// Two hands: two trackers fed the same kind of frames in turn. One iteration = one two-hand
// frame (both trackers updated); frames_per_s_median = 1 / median two-hand frame time.
void BM_TwoHands(benchmark::State& state) {
  Fixture& f = fixture();
  runtime::Tracker left(f.model_path), right(f.model_path);
  std::vector<double> us;
  us.reserve(1 << 20);
  int t = 0;
  double time = 0.0;
  for (auto _ : state) {
    const size_t k = size_t(t % f.T), k2 = size_t((t + 777) % f.T);
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(left.update(time, &f.p[k * f.M * 3], &f.occl[k * f.M], f.M).angles.data());
    benchmark::DoNotOptimize(right.update(time, &f.p[k2 * f.M * 3], &f.occl[k2 * f.M], f.M).angles.data());
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    state.SetIterationTime(s);
    if (us.size() < us.capacity()) us.push_back(s * 1e6);
    ++t;
    time += 0.01;
  }
  report_percentiles(state, us);
  if (!us.empty()) state.counters["frames_per_s_median"] = 1e6 / us[us.size() / 2];
}
BENCHMARK(BM_TwoHands)->UseManualTime()->MinTime(2.0);

// The machine's own tail, for reading the p99 figures above: a fixed chain of dependent
// multiply-adds in registers (no memory, no allocation, nothing of the tracker), timed like
// BM_TrackerFrame. 2500 / 6200 steps take ~10 / ~25 us on the project's VM: their p99 is
// what any computation of that length gets on that core (interrupts, the hypervisor, other
// processes).
void BM_MachineControl(benchmark::State& state) {
  const int n = int(state.range(0));
  std::vector<double> us;
  us.reserve(1 << 20);
  double x = 1.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < n; ++i) {
      x = x * 0.9999999 + 1e-7;
      asm volatile("" : "+x"(x));  // one dependent step each: not folded or vectorized
    }
    const auto t1 = std::chrono::steady_clock::now();
    const double sec = std::chrono::duration<double>(t1 - t0).count();
    state.SetIterationTime(sec);
    if (us.size() < us.capacity()) us.push_back(sec * 1e6);
  }
  benchmark::DoNotOptimize(x);
  report_percentiles(state, us);
}
BENCHMARK(BM_MachineControl)->Arg(2500)->Arg(6200)->ArgName("steps")->UseManualTime()->MinTime(2.0);

}  // namespace
}  // namespace fingertrack

BENCHMARK_MAIN();
