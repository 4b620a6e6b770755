// Memory soak (issue #10, resource bounds): drives laps of the simulator's campus world (the ring
// of streets y ∈ {80, 160}, x ∈ {0, 160}: 480 m a lap, 160 m across, more than the LIO map's
// 150 m eviction radius) for `--minutes` simulated minutes with the cheapest sensor settings
// (VLP-16 rings, 360 columns, 10 Hz; IMU 200 Hz) through LviSlam (inline, back end on, no loop
// detector) and prints, every simulated minute, VmRSS of the process, the sweeps and keyframes so
// far. Not a ctest (it runs for many minutes); its numbers are in docs/reliability.md.
//
//   memory_soak [--minutes 60] [--columns 360] [--no-backend] [--max-clouds N] [--max-graph N]
//               [--stream] [--stream-file PATH]
//
// --max-clouds: LviSlamConfig::keyframes.max_clouds_in_memory (default: the config's; 0: no bound).
// --max-graph: LviSlamConfig::max_graph_keyframes (default: the config's; 0: no bound).
// --stream: LviSlamConfig::history.stream (default windows): every final sweep pose and keyframe
//   record goes to the callbacks, which append them to --stream-file (TUM lines "stamp tx ty tz
//   qx qy qz qw" for sweeps, "# kf id stamp ..." for keyframes; default: counted only).
// The documented hour (docs/reliability.md "Resource bounds"):
//   memory_soak --minutes 60 --columns 180 --max-clouds 500 --max-graph 500 --stream
#include <cinttypes>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>

#include "lvi/lvi_slam.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"
#include "lvi/sim/trajectory.hpp"

namespace {

long vmRssKb() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  return -1;
}

}  // namespace

int main(int argc, char** argv) {
  double minutes = 60.0;
  int columns = 360;
  bool backend = true;
  long max_clouds = -1;  // -1: the config's default
  long max_graph = -1;   // -1: the config's default
  bool stream = false;
  const char* stream_file = nullptr;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--minutes") && i + 1 < argc) minutes = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--columns") && i + 1 < argc) columns = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--no-backend")) backend = false;
    else if (!std::strcmp(argv[i], "--max-clouds") && i + 1 < argc) max_clouds = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--max-graph") && i + 1 < argc) max_graph = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--stream")) stream = true;
    else if (!std::strcmp(argv[i], "--stream-file") && i + 1 < argc) stream_file = argv[++i];
    else {
      std::fprintf(stderr, "usage: memory_soak [--minutes M] [--columns C] [--no-backend] [--max-clouds N] "
                           "[--max-graph N] [--stream] [--stream-file PATH]\n");
      return 2;
    }
  }
  lvi::sim::ScenarioOptions opt;
  auto base = lvi::sim::makeScenario("campus", opt);
  if (!base) {
    std::fprintf(stderr, "%s\n", base.status().toString().c_str());
    return 1;
  }
  auto sc = std::make_shared<lvi::sim::Scenario>(std::move(*base));
  // Laps of the ring, at 7 m/s: ~65 s a lap (the rounded corners cut ~24 m of the 480). Enough laps
  // are queued for the whole duration: the lap time is taken from a 440-m lap, a lower bound.
  lvi::sim::VehicleTrajectoryOptions v;
  const double lap_s = 440.0 / 7.0;
  const int laps = static_cast<int>(minutes * 60.0 / lap_s) + 2;
  v.waypoints_xy.push_back({0, 80});
  for (int k = 0; k < laps; ++k) {
    v.waypoints_xy.push_back({160, 80});
    v.waypoints_xy.push_back({160, 160});
    v.waypoints_xy.push_back({0, 160});
    v.waypoints_xy.push_back({0, 80});
  }
  v.cruise_speed = 7.0;
  v.corner_radius = 14.0;
  v.accel_time = 4.0;
  v.imu_height = 0.9;
  v.sample_rate = 5.0;
  auto traj = lvi::sim::makeVehicleTrajectory(v);
  if (!traj) {
    std::fprintf(stderr, "%s\n", traj.status().toString().c_str());
    return 1;
  }
  sc->trajectory = *traj;
  sc->t_start = sc->trajectory->tStart();
  sc->t_end = std::min(sc->trajectory->tEnd(), sc->t_start + minutes * 60.0);
  sc->sensors.enable_camera = false;
  sc->sensors.lidar.columns = columns;

  lvi::LviSlamConfig config;
  config.lio.T_imu_lidar = sc->sensors.T_imu_lidar;
  config.lio.imu.gravity_world = sc->sensors.imu.gravity_world;
  config.lio.preprocess.voxel_size = 0.5;
  config.sync.lidar_time_offset = sc->sensors.imu.time_offset - sc->sensors.lidar_time_offset;
  config.threaded = false;
  config.enable_backend = backend;
  if (max_clouds >= 0) config.keyframes.max_clouds_in_memory = static_cast<std::size_t>(max_clouds);
  if (max_graph >= 0) config.max_graph_keyframes = static_cast<std::size_t>(max_graph);
  config.history.stream = stream;
  std::printf("# keyframes.max_clouds_in_memory %zu, max_graph_keyframes %zu, columns %d, stream %d "
              "(recent_frames %zu, recent_keyframes %zu)\n",
              config.keyframes.max_clouds_in_memory, config.max_graph_keyframes, columns, stream ? 1 : 0,
              config.history.recent_frames, config.history.recent_keyframes);
  std::FILE* out = nullptr;
  if (stream_file != nullptr && (out = std::fopen(stream_file, "w")) == nullptr) {
    std::fprintf(stderr, "cannot write %s\n", stream_file);
    return 1;
  }
  std::size_t streamed_poses = 0, streamed_kfs = 0;
  lvi::LviSlamCallbacks cb;
  cb.on_final_pose = [&](const lvi::io::StampedPose& p) {
    ++streamed_poses;
    if (!out) return;
    const Eigen::Vector3d t = p.T_world_body.translation();
    const Eigen::Quaterniond q = p.T_world_body.so3().quaternion();
    std::fprintf(out, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", p.stamp, t.x(), t.y(), t.z(), q.x(),
                 q.y(), q.z(), q.w());
  };
  cb.on_final_keyframe = [&](const lvi::KeyframeInfo& k) {
    ++streamed_kfs;
    if (!out) return;
    const Eigen::Vector3d t = k.T_world_imu.translation();
    std::fprintf(out, "# kf %" PRIu64 " %.17g %.17g %.17g %.17g\n", static_cast<std::uint64_t>(k.id), k.stamp,
                 t.x(), t.y(), t.z());
  };
  auto slam = lvi::LviSlam::create(config, nullptr, cb);
  auto sim = lvi::sim::Simulator::create(sc);
  if (!slam || !sim) {
    std::fprintf(stderr, "setup failed\n");
    return 1;
  }
  std::printf("# minute vmrss_kb sweeps keyframes updated err_m health clouds_in_memory cloud_points graph_poses "
              "graph_factors frozen frames_in_memory kf_records_in_memory frames_streamed kfs_streamed\n");
  std::printf("%6.1f %9ld %7d %6d %7d %7s\n", 0.0, vmRssKb(), 0, 0, 0, "-");
  std::fflush(stdout);
  lvi::sim::SimEvent ev;
  double next_report = sc->t_start + 60.0;
  lvi::SE3d T_align;
  bool aligned = false;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) (void)(*slam)->addImu(ev.imu);
    else if (ev.type == lvi::sim::SimEvent::Type::kLidar) (void)(*slam)->addLidar(ev.cloud);
    if (ev.truth.t_true >= next_report) {
      const auto s = (*slam)->currentState();
      const auto c = (*slam)->counters();
      const lvi::SE3d gt = sc->T_world_imu(s.stamp - sc->sensors.imu.time_offset);
      if (!aligned && s.health == lvi::Health::kOk) {
        // Anchored at the first report (drift is not the point here, only that it tracks).
        T_align = gt * s.T_world_imu.inverse();
        aligned = true;
      }
      const double err = ((T_align * s.T_world_imu).translation() - gt.translation()).norm();
      std::printf("%6.1f %9ld %7zu %6zu %7zu %7.2f %s %zu %zu %zu %zu %zu %zu %zu %zu %zu\n",
                  (ev.truth.t_true - sc->t_start) / 60.0, vmRssKb(), c.sweeps, c.keyframes, c.sweeps_updated, err,
                  lvi::toString(s.health), c.keyframe_clouds_in_memory, c.keyframe_cloud_points_in_memory,
                  c.graph_poses, c.graph_factors, c.keyframes_frozen, c.frames_in_memory,
                  c.keyframe_records_in_memory, c.frames_streamed, c.keyframes_streamed);
      std::fflush(stdout);
      next_report += 60.0;
    }
  }
  std::printf("# end of data at simulated minute %.2f, VmRSS %ld kB before flush and shutdown\n",
              (sc->t_end - sc->t_start) / 60.0, vmRssKb());
  (void)(*slam)->flush();
  (*slam)->shutdown();  // stream mode: the rest of the records are final
  std::printf("# VmRSS %ld kB after shutdown\n", vmRssKb());
  const auto c = (*slam)->counters();
  std::printf("# streamed %zu sweep poses and %zu keyframes (sweeps %zu, keyframes %zu); in memory %zu sweeps\n",
              streamed_poses, streamed_kfs, c.sweeps, c.keyframes, (*slam)->trajectory().size());
  if (out) std::fclose(out);
  std::printf("# done: %s, peak from /proc: see VmHWM\n", sim->status().toString().c_str());
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) std::printf("# %s\n", line.c_str());
  return 0;
}
