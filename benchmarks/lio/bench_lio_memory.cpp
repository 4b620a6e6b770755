// bench_lio_memory: resident memory and map size of LioOdometry over a long simulator run, to
// check that memory stops growing once the local map's ball (map.max_distance) is filled.
//
//   bench_lio_memory --scenario from_trajectory --trajectory ../shared/data/trajectories/kitti_gt/00.txt
//                    [--lidar MODEL] [--duration S] [--every N] [--max-distance M] [--voxel M]
//                    [--lidar-only]
//
// Every N sweeps prints one "MEM" line: sweep index, ground-truth distance [m], map points,
// map voxels, VmRSS and VmHWM [MiB] (/proc/self/status). At the end: MiB per km of VmRSS and map
// points per km over the first and the second half of the run (growth after the fill ≈ 0).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

double procStatusMiB(const char* key) {
  std::ifstream f("/proc/self/status");
  std::string line;
  const std::string k(key);
  while (std::getline(f, line))
    if (line.rfind(k, 0) == 0) return std::atof(line.c_str() + k.size()) / 1024.0;  // kB
  return 0.0;
}

struct Sample {
  std::size_t sweep = 0;
  double distance = 0.0, rss = 0.0, hwm = 0.0;
  std::size_t points = 0, voxels = 0;
};

}  // namespace

int main(int argc, char** argv) {
  std::string scenario_name = "campus", trajectory, lidar;
  double duration = 0.0, max_distance = -1.0, voxel = -1.0;
  int every = 50;
  bool lidar_only = false;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    const bool has = i + 1 < argc;
    if (k == "--scenario" && has) scenario_name = argv[++i];
    else if (k == "--trajectory" && has) trajectory = argv[++i];
    else if (k == "--lidar" && has) lidar = argv[++i];
    else if (k == "--duration" && has) duration = std::atof(argv[++i]);
    else if (k == "--every" && has) every = std::max(1, std::atoi(argv[++i]));
    else if (k == "--max-distance" && has) max_distance = std::atof(argv[++i]);
    else if (k == "--voxel" && has) voxel = std::atof(argv[++i]);
    else if (k == "--lidar-only") lidar_only = true;
    else if (k.rfind("--benchmark_", 0) == 0) duration = 2.0;  // bench_smoke.sh: a short run
    else {
      std::fprintf(stderr, "usage: bench_lio_memory --scenario NAME [--trajectory FILE] [--lidar M] "
                           "[--duration S] [--every N] [--max-distance M] [--voxel M] [--lidar-only]\n");
      return 2;
    }
  }
  lvi::sim::ScenarioOptions opt;
  opt.duration = duration;
  opt.lidar = lidar;
  opt.trajectory_path = trajectory;
  auto scenario = lvi::sim::makeScenario(scenario_name, opt);
  if (!scenario) {
    std::fprintf(stderr, "bench_lio_memory: %s\n", scenario.status().toString().c_str());
    return 2;
  }
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  shared->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(shared);
  if (!sim) {
    std::fprintf(stderr, "bench_lio_memory: %s\n", sim.status().toString().c_str());
    return 1;
  }
  lvi::LioConfig config;
  config.mode = lidar_only ? lvi::OdometryMode::kLidarOnly : lvi::OdometryMode::kLio;
  config.T_imu_lidar = shared->sensors.T_imu_lidar;
  config.imu.gravity_world = shared->sensors.imu.gravity_world;
  if (max_distance > 0.0) config.map.max_distance = max_distance;
  if (voxel >= 0.0) config.preprocess.voxel_size = voxel;
  auto odo = lvi::LioOdometry::create(config);
  if (!odo) {
    std::fprintf(stderr, "bench_lio_memory: %s\n", odo.status().toString().c_str());
    return 1;
  }
  std::printf("scenario %s, %s, map max_distance %.0f m; RSS after building the world %.1f MiB\n",
              scenario_name.c_str(), shared->sensors.lidar.name.c_str(), config.map.max_distance,
              procStatusMiB("VmRSS:"));
  std::vector<Sample> samples;
  std::size_t sweeps = 0, refused = 0;
  double distance = 0.0;
  bool have_prev = false;
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      if (!lidar_only) (void)odo->addImu(ev.imu);
      continue;
    }
    if (ev.type != lvi::sim::SimEvent::Type::kLidar) continue;
    auto frame = odo->addLidar(ev.cloud);
    if (!frame) {
      ++refused;
      continue;
    }
    const Eigen::Vector3d p =
        shared->T_world_imu(frame->stamp_end - shared->sensors.lidar_time_offset).translation();
    if (have_prev) distance += (p - prev).norm();
    prev = p;
    have_prev = true;
    if (sweeps % static_cast<std::size_t>(every) == 0) {
      Sample s{sweeps, distance, procStatusMiB("VmRSS:"), procStatusMiB("VmHWM:"),
               odo->map().numPoints(), odo->map().numVoxels()};
      samples.push_back(s);
      std::printf("MEM sweep %6zu dist %8.1f m map %9zu pts %8zu vox RSS %7.1f MiB HWM %7.1f MiB\n",
                  s.sweep, s.distance, s.points, s.voxels, s.rss, s.hwm);
      std::fflush(stdout);
    }
    ++sweeps;
  }
  if (samples.size() < 4) return 0;
  // Growth over the first and second half (by distance) of the run.
  const Sample& a = samples.front();
  const Sample& m = samples[samples.size() / 2];
  const Sample& b = samples.back();
  auto per_km = [](double dv, double dd) { return dd > 1.0 ? dv / (dd / 1000.0) : 0.0; };
  std::size_t max_points = 0;
  for (const auto& s : samples) max_points = std::max(max_points, s.points);
  std::printf("sweeps %zu (refused %zu), %.1f m\n", sweeps, refused, distance);
  std::printf("first half:  RSS %+.1f MiB/km, map %+.0f pts/km\n", per_km(m.rss - a.rss, m.distance - a.distance),
              per_km(static_cast<double>(m.points) - static_cast<double>(a.points), m.distance - a.distance));
  std::printf("second half: RSS %+.1f MiB/km, map %+.0f pts/km\n", per_km(b.rss - m.rss, b.distance - m.distance),
              per_km(static_cast<double>(b.points) - static_cast<double>(m.points), b.distance - m.distance));
  std::printf("RESULT sweeps=%zu length_m=%.1f rss_end_mib=%.1f hwm_mib=%.1f map_max_points=%zu\n", sweeps,
              distance, b.rss, b.hwm, max_points);
  return 0;
}
