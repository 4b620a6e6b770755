// LviSlam end to end: milliseconds per LiDAR sweep (caller thread: everything the facade does per
// sweep and the IMU samples before it) on the first seconds of `parking`, for the front-end modes
// kLio and kLidarOnly, with the back end on (inline, so its cost is counted) or off. The simulated
// input is generated once, outside the timing. Loop closure: no detector (the back end builds the
// pose graph; loop detection is benchmarked in benchmarks/loop).
//
//   bench_slam_end_to_end --benchmark_filter=BM_Slam
//   counters: ms_per_sweep (mean over the run), sweeps
#include <chrono>
#include <memory>
#include <vector>

#include <benchmark/benchmark.h>

#include "lvi/lvi_slam.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

constexpr double kSimSeconds = 5.0;

struct Input {
  std::shared_ptr<lvi::sim::Scenario> scenario;
  std::vector<lvi::sim::SimEvent> events;
};

const Input& input() {
  static Input in = [] {
    Input r;
    lvi::sim::ScenarioOptions o;
    o.duration = kSimSeconds;
    auto sc = lvi::sim::makeScenario("parking", o);
    if (!sc.ok()) return r;
    r.scenario = std::make_shared<lvi::sim::Scenario>(std::move(*sc));
    r.scenario->sensors.enable_camera = false;
    auto sim = lvi::sim::Simulator::create(r.scenario);
    if (!sim.ok()) return r;
    lvi::sim::SimEvent ev;
    while (sim->next(&ev)) r.events.push_back(ev);
    return r;
  }();
  return in;
}

// Args: mode (0 kLio, 1 kLidarOnly), back end (0 off, 1 on).
void BM_SlamEndToEnd(benchmark::State& state) {
  const Input& in = input();
  if (!in.scenario || in.events.empty()) {
    state.SkipWithError("parking scenario could not be generated");
    return;
  }
  lvi::LviSlamConfig c;
  c.lio.mode = state.range(0) == 0 ? lvi::OdometryMode::kLio : lvi::OdometryMode::kLidarOnly;
  c.lio.T_imu_lidar = in.scenario->sensors.T_imu_lidar;
  c.lio.imu.gravity_world = in.scenario->sensors.imu.gravity_world;
  c.sync.lidar_time_offset = in.scenario->sensors.imu.time_offset - in.scenario->sensors.lidar_time_offset;
  c.enable_backend = state.range(1) == 1;
  c.threaded = false;
  double total_s = 0.0;
  std::size_t sweeps = 0;
  for (auto _ : state) {
    auto slam = lvi::LviSlam::create(c);
    if (!slam.ok()) {
      state.SkipWithError(slam.status().toString().c_str());
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    for (const auto& ev : in.events) {
      if (ev.type == lvi::sim::SimEvent::Type::kImu) (void)(*slam)->addImu(ev.imu);
      else if (ev.type == lvi::sim::SimEvent::Type::kLidar) (void)(*slam)->addLidar(ev.cloud);
    }
    (void)(*slam)->flush();
    total_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    sweeps += (*slam)->counters().sweeps;
  }
  state.counters["ms_per_sweep"] = sweeps > 0 ? 1e3 * total_s / static_cast<double>(sweeps) : 0.0;
  state.counters["sweeps"] = static_cast<double>(sweeps) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_SlamEndToEnd)
    ->ArgNames({"lidar_only", "backend"})
    ->Args({0, 0})
    ->Args({0, 1})
    ->Args({1, 0})
    ->Args({1, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
