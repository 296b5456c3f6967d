// Fusion speed: per-frame tracking (frames per second on one core, warm-started), with
// and without the glove terms, and the calibration of one session.
#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "fingertrack/core/data_files.h"
#include "fingertrack/fusion/calibration.h"
#include "fingertrack/fusion/input.h"
#include "fingertrack/fusion/tracker.h"
#include "fingertrack/sim/simulator.h"

namespace {

using namespace fingertrack;

struct Fixture {
  hand::HandModel model;
  fusion::FusionInput input;
  fusion::CalibrationResult calibration;
  fusion::FusionOptions options;
};

const Fixture& fixture() {
  static const std::unique_ptr<Fixture> f = [] {
    sim::SimOptions o = sim::load_sim_options(core::data_file("configs/sim/default.toml"));
    sim::Simulator simulator(o);
    sim::SessionPlan plan{"S4", "S4_bench", "test", 7, int64_t(60 * o.fps)};
    sim::SimulatedSession ss = sim::simulate_session(simulator, plan, "bench");
    hand::HandModel model = hand::HandModel::load(core::data_file("configs/hand/pavllo2018.toml"));
    fusion::FusionInput in = fusion::make_fusion_input(ss.session, model, "bench");
    fusion::FusionOptions opt;
    fusion::CalibrationResult cal = fusion::calibrate(in, model, opt);
    return std::unique_ptr<Fixture>(new Fixture{std::move(model), std::move(in), std::move(cal), opt});
  }();
  return *f;
}

void track(benchmark::State& state, bool glove) {
  const Fixture& f = fixture();
  fusion::FrameSolver tracker(f.model, f.calibration.geometry, f.options, glove, f.input.fps);
  fusion::TrackState init;
  fusion::root_from_alignment(f.model, f.calibration.geometry, f.input.markers(0),
                              f.input.visibility(0), &init.X_WH);
  init.angles.assign(size_t(f.model.num_dofs()), 0.0);
  init.headings.assign(size_t(f.input.num_sensors), 0.0);
  if (!f.calibration.frames.empty()) {
    init.shared_heading = f.calibration.frames.front().shared_heading;
    init.headings = f.calibration.frames.front().headings;
  }
  tracker.reset(init);
  // Warm up over the first second so that the track has settled.
  int64_t t = 0;
  for (; t < 60; ++t) tracker.solve(f.input.markers(t), f.input.visibility(t), f.input.glove(t));
  int64_t iterations = 0, frames = 0;
  for (auto _ : state) {
    const fusion::FrameReport r =
        tracker.solve(f.input.markers(t), f.input.visibility(t), f.input.glove(t));
    iterations += r.iterations;
    ++frames;
    if (++t == f.input.num_frames) {
      t = 60;
      tracker.reset(init);
    }
  }
  state.SetItemsProcessed(frames);
  state.counters["iterations_per_frame"] = double(iterations) / double(std::max<int64_t>(frames, 1));
}

void BM_TrackFused(benchmark::State& state) { track(state, true); }
void BM_TrackMarkersOnlyIk(benchmark::State& state) { track(state, false); }

void BM_Calibrate(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    fusion::CalibrationResult c = fusion::calibrate(f.input, f.model, f.options);
    benchmark::DoNotOptimize(c.marker_rms_m);
  }
}

BENCHMARK(BM_TrackFused)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
BENCHMARK(BM_TrackMarkersOnlyIk)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
BENCHMARK(BM_Calibrate)->Unit(benchmark::kMillisecond)->Iterations(2)->MeasureProcessCPUTime();

}  // namespace

BENCHMARK_MAIN();
