// Sweep-level cost of LioOdometry, single thread, on real simulator sweeps of `campus`: the whole
// addLidar() (preprocess → IMU propagation → deskew → iterated update → map insertion) and its
// hot stages on their own (preprocessing of the raw sweep; one association of the preprocessed
// sweep against the running map). Arg: 0 = VLP-16 (~29k points), 1 = HDL-64E (~130k points).
// The odometry is warmed up on the first sweeps (a full local map), then each iteration processes
// the next sweep from a copy of the warmed-up odometry (the copy is not timed).
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "lvi/lidar/preprocess.hpp"
#include "lvi/lidar/scan_to_map.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

struct Fixture {
  lvi::LioConfig config;
  std::unique_ptr<lvi::LioOdometry> warm;  // after `kWarm` sweeps
  std::vector<lvi::PointCloud> sweeps;     // the following sweeps
  std::vector<std::vector<lvi::ImuSample>> imu;  // IMU samples before each of them
  std::size_t raw_points = 0;
};

constexpr int kWarm = 30;
constexpr int kTest = 8;

const Fixture& fixture(int lidar) {
  static std::unique_ptr<Fixture> cache[2];
  if (cache[lidar]) return *cache[lidar];
  auto f = std::make_unique<Fixture>();
  lvi::sim::ScenarioOptions opt;
  opt.duration = 0.1 * (kWarm + kTest + 2);
  opt.lidar = lidar == 0 ? "vlp16" : "hdl64e";
  auto scenario = lvi::sim::makeScenario("campus", opt);
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(scenario.value()));
  shared->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(shared);
  f->config.T_imu_lidar = shared->sensors.T_imu_lidar;
  f->config.imu.gravity_world = shared->sensors.imu.gravity_world;
  f->warm = std::make_unique<lvi::LioOdometry>(std::move(lvi::LioOdometry::create(f->config).value()));
  lvi::sim::SimEvent ev;
  int n = 0;
  std::vector<lvi::ImuSample> pending;
  while (sim->next(&ev) && static_cast<int>(f->sweeps.size()) < kTest) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      if (n < kWarm) (void)f->warm->addImu(ev.imu);
      else pending.push_back(ev.imu);
    } else if (ev.type == lvi::sim::SimEvent::Type::kLidar) {
      if (n < kWarm) {
        (void)f->warm->addLidar(ev.cloud);
      } else {
        f->sweeps.push_back(ev.cloud);
        f->imu.push_back(pending);
        f->raw_points += ev.cloud.size();
      }
      ++n;
    }
  }
  f->raw_points /= std::max<std::size_t>(f->sweeps.size(), 1);
  cache[lidar] = std::move(f);
  return *cache[lidar];
}

// The whole addLidar() of one sweep (from the warmed-up state; the first test sweep).
void BM_LioAddLidar(benchmark::State& state) {
  const Fixture& f = fixture(static_cast<int>(state.range(0)));
  std::size_t matched = 0, points = 0;
  for (auto _ : state) {
    state.PauseTiming();
    lvi::LioOdometry odo = *f.warm;
    for (const auto& s : f.imu[0]) (void)odo.addImu(s);
    state.ResumeTiming();
    auto frame = odo.addLidar(f.sweeps[0]);
    benchmark::DoNotOptimize(frame);
    if (frame) {
      matched = frame->association.matched;
      points = frame->association.points;
    }
  }
  state.counters["raw_points"] = static_cast<double>(f.raw_points);
  state.counters["points"] = static_cast<double>(points);
  state.counters["matched"] = static_cast<double>(matched);
  // Issue #5's single-thread target per sweep [ms]: 8 (VLP-16), 25 (HDL-64E); compare with the
  // reported CPU time.
  state.counters["target_ms"] = state.range(0) == 0 ? 8.0 : 25.0;
}
BENCHMARK(BM_LioAddLidar)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

void BM_LioPreprocess(benchmark::State& state) {
  const Fixture& f = fixture(static_cast<int>(state.range(0)));
  lvi::PointCloud out;
  lvi::PreprocessStats stats;
  for (auto _ : state) {
    (void)lvi::preprocess(f.sweeps[0], f.config.preprocess, &out, &stats);
    benchmark::DoNotOptimize(out.points.data());
  }
  state.counters["out_points"] = static_cast<double>(out.size());
}
BENCHMARK(BM_LioPreprocess)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

// One association (k-NN + plane fit + gate for every preprocessed point) at the warm pose.
void BM_LioAssociate(benchmark::State& state) {
  const Fixture& f = fixture(static_cast<int>(state.range(0)));
  lvi::PointCloud pre;
  (void)lvi::preprocess(f.sweeps[0], f.config.preprocess, &pre, nullptr);
  std::vector<Eigen::Vector3d> pts;
  for (const auto& p : pre) pts.push_back(p.p.cast<double>());
  const lvi::SE3d T_world_lidar = f.warm->pose() * f.config.T_imu_lidar;
  std::vector<lvi::PlaneCorrespondence> out;
  lvi::AssociationStats stats;
  for (auto _ : state) {
    lvi::associatePlanes(f.warm->map(), pts, T_world_lidar, f.config.scan_to_map, &out, &stats);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["points"] = static_cast<double>(pts.size());
  state.counters["matched"] = static_cast<double>(stats.matched);
  state.counters["time_per_point"] = benchmark::Counter(
      static_cast<double>(pts.size()), benchmark::Counter::kIsIterationInvariantRate |
                                           benchmark::Counter::kInvert);
}
BENCHMARK(BM_LioAssociate)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
