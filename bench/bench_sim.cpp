// Simulator throughput on one thread: frames per second of the whole frame pipeline
// (motion, wrist, two forward-kinematics passes, optics, glove), with and without the
// camera occlusion model, and of the optical model alone. Items/s = frames/s.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "fingertrack/sim/simulator.h"

namespace {

using namespace fingertrack;
using namespace fingertrack::sim;

// The default scenario beside this source file (CMake compiles it by absolute path), or
// $FT_SIM_CONFIG.
std::string config_path() {
  if (const char* env = std::getenv("FT_SIM_CONFIG")) return env;
  std::string here = __FILE__;
  return here.substr(0, here.rfind("/bench/")) + "/configs/sim/default.toml";
}

SimOptions bench_options(bool occlusion) {
  SimOptions o = load_sim_options(config_path());
  o.optics.occlusion = occlusion;
  return o;
}

void BM_SimulateFrame(benchmark::State& state) {
  const bool occlusion = state.range(0) != 0;
  const Simulator sim(bench_options(occlusion));
  SessionSimulator frames(sim, SessionPlan{"S1", "S1_01", "train", 0, 0});
  std::vector<float> p(size_t(3 * frames.num_markers())), q(size_t(4 * frames.num_sensors()));
  std::vector<uint8_t> vis(size_t(frames.num_markers()));
  std::vector<double> angles(size_t(frames.num_dofs()));
  Eigen::Isometry3d X;
  for (auto _ : state) {
    frames.step(p.data(), vis.data(), q.data(), angles.data(), &X);
    benchmark::DoNotOptimize(vis.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(occlusion ? "with camera occlusion" : "no occlusion model");
}
BENCHMARK(BM_SimulateFrame)->Arg(1)->Arg(0);

// The optical model alone on a moving hand (poses precomputed).
void BM_OpticsObserve(benchmark::State& state) {
  const Simulator sim(bench_options(true));
  SessionSimulator frames(sim, SessionPlan{"S1", "S1_01", "train", 0, 0});
  const int M = frames.num_markers();
  std::vector<float> p(size_t(3 * M)), q(size_t(4 * frames.num_sensors()));
  std::vector<uint8_t> vis(static_cast<size_t>(M));
  std::vector<hand::HandData> poses;
  for (int t = 0; t < 3000; ++t) {
    frames.step(p.data(), vis.data(), q.data(), nullptr, nullptr);
    poses.push_back(frames.hand_data());
  }
  OpticalModel optics(frames.subject().hand, sim.axes(), sim.options().optics,
                      sim.options().cameras, sim.options().fps, frames.subject().marker_offsets_B);
  Rng rng(1);
  size_t i = 0;
  for (auto _ : state) {
    optics.observe(poses[i], rng, p.data(), vis.data());
    benchmark::DoNotOptimize(vis.data());
    i = (i + 1) % poses.size();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_OpticsObserve);

}  // namespace

BENCHMARK_MAIN();
