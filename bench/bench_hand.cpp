// Hand kinematics per call: double FK (HandModel::forward_kinematics) and the templated
// kinematics instantiated with double (kinematics.h), on the reference model.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "fingertrack/core/rotation.h"
#include "fingertrack/hand/hand_model.h"
#include "fingertrack/hand/kinematics.h"

namespace {

using namespace fingertrack;

std::string config() {
  if (const char* env = std::getenv("FT_HAND_CONFIG")) return env;
  const std::string here = __FILE__;  // <root>/bench/bench_hand.cpp
  return here.substr(0, here.rfind("/bench/")) + "/configs/hand/pavllo2018.toml";
}

struct Fixture {
  hand::HandModel model = hand::HandModel::load(config());
  Eigen::Isometry3d X_WH = Eigen::Isometry3d::Identity();
  std::vector<double> q;
  Fixture() {
    std::mt19937 rng(1);
    for (const hand::DofSpec& d : model.dofs())
      q.push_back(std::uniform_real_distribution<double>(d.lower, d.upper)(rng));
    X_WH.linear() = core::exp_so3(Eigen::Vector3d(0.3, -0.2, 0.5));
    X_WH.translation() = Eigen::Vector3d(0.1, 0.2, 1.0);
  }
};

void BM_ForwardKinematics(benchmark::State& state) {
  Fixture f;
  hand::HandData d = f.model.make_data();
  for (auto _ : state) {
    f.model.forward_kinematics(f.X_WH, f.q.data(), &d);
    benchmark::DoNotOptimize(d.p_WM.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ForwardKinematics);

void BM_TemplatedMarkerPositionsDouble(benchmark::State& state) {
  Fixture f;
  std::vector<double> p(3 * f.model.num_markers());
  const Eigen::Matrix3d R_WH = f.X_WH.linear();
  const Eigen::Vector3d p_WH = f.X_WH.translation();
  for (auto _ : state) {
    hand::marker_positions<double>(f.model, R_WH, p_WH, f.q.data(), nullptr, nullptr, p.data());
    benchmark::DoNotOptimize(p.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_TemplatedMarkerPositionsDouble);

void BM_TemplatedSensorOrientationsDouble(benchmark::State& state) {
  Fixture f;
  std::vector<Eigen::Matrix3d> R_WS(f.model.num_sensors());
  const Eigen::Matrix3d R_WH = f.X_WH.linear();
  for (auto _ : state) {
    hand::sensor_orientations<double>(f.model, R_WH, f.q.data(), nullptr, R_WS.data());
    benchmark::DoNotOptimize(R_WS.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_TemplatedSensorOrientationsDouble);

}  // namespace

BENCHMARK_MAIN();
