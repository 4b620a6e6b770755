// bench_lio_sequences: LioOdometry end to end on one simulator scenario, with the numbers the
// LIO issue asks for: ATE RMSE after SE(3) alignment, KITTI-style relative translational error
// (the devkit's segment method; 100..800 m segments, or length/10..8·length/10 for runs shorter
// than 200 m, every frame a first frame), ms per sweep (median, p95; the addLidar() call only,
// single thread) against issue #5's targets (8 ms VLP-16, 25 ms HDL-64E), peak resident memory
// (VmHWM) and its growth per km.
//
//   bench_lio_sequences --scenario campus [--lidar hdl64e] [--duration S] [--seed N]
//                       [--lidar-only] [--no-deskew] [--trajectory FILE] (from_trajectory)
//                       [--voxel M] [--map-voxel M] [--sigma M] [--iterations N]
//                       [--range-bearing-noise] [--max-points-per-voxel N] [--neighbours K]
//                       [--noise-free] [--reassociate-translation M] [--reassociate-rotation RAD]
//                       [--map-prune-distance M] [--degeneracy-min-eigenvalue L]
//                       [--project-degenerate] [--map-max-distance M] [--search-l1 N]
//                       [--max-neighbour-distance M]
//
// Prints a human summary and one machine-readable line starting with "RESULT".
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "lvi/eval/ate.hpp"
#include "lvi/eval/kitti_metrics.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

struct Args {
  std::string scenario = "parking";
  bool smoke = false;  // Google Benchmark flags given: a short run only
  std::string lidar;
  std::string trajectory;
  double duration = 0.0;
  unsigned long long seed = 1;
  bool lidar_only = false;
  bool deskew = true;
  bool noise_free = false;
  double voxel = -1.0, map_voxel = -1.0, sigma = -1.0;
  int iterations = -1, max_points_per_voxel = -1, neighbours = -1;
  bool range_bearing = false;
  double reassoc_t = -1.0, reassoc_r = -1.0, prune = -1.0;
  double degeneracy_min_eigenvalue = -1.0;
  bool project_degenerate = false;
  double map_max_distance = -1.0, max_neighbour_distance = -1.0;
  int search_l1 = -1;
};

void usage() {
  std::fprintf(stderr,
               "usage: bench_lio_sequences --scenario NAME [--lidar MODEL] [--duration S] [--seed N]\n"
               "  [--lidar-only] [--no-deskew] [--trajectory KITTI_POSES] [--noise-free]\n"
               "  [--voxel M] [--map-voxel M] [--sigma M] [--iterations N] [--range-bearing-noise]\n"
               "  [--max-points-per-voxel N] [--neighbours K] [--reassociate-translation M]\n"
               "  [--reassociate-rotation RAD] [--map-prune-distance M]\n"
               "  [--degeneracy-min-eigenvalue L] [--project-degenerate]\n"
               "  [--map-max-distance M] [--search-l1 N] [--max-neighbour-distance M]\n");
}

bool parse(int argc, char** argv, Args* a) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    const bool has = i + 1 < argc;
    auto str = [&](std::string* s) { if (!has) return false; *s = argv[++i]; return true; };
    auto dbl = [&](double* d) { if (!has) return false; *d = std::atof(argv[++i]); return true; };
    auto intg = [&](int* d) { if (!has) return false; *d = std::atoi(argv[++i]); return true; };
    bool ok = true;
    if (k == "--scenario") ok = str(&a->scenario);
    else if (k == "--lidar") ok = str(&a->lidar);
    else if (k == "--trajectory") ok = str(&a->trajectory);
    else if (k == "--duration") ok = dbl(&a->duration);
    else if (k == "--seed") { ok = has; if (ok) a->seed = std::strtoull(argv[++i], nullptr, 10); }
    else if (k == "--voxel") ok = dbl(&a->voxel);
    else if (k == "--map-voxel") ok = dbl(&a->map_voxel);
    else if (k == "--sigma") ok = dbl(&a->sigma);
    else if (k == "--iterations") ok = intg(&a->iterations);
    else if (k == "--max-points-per-voxel") ok = intg(&a->max_points_per_voxel);
    else if (k == "--neighbours") ok = intg(&a->neighbours);
    else if (k == "--range-bearing-noise") a->range_bearing = true;
    else if (k == "--reassociate-translation") ok = dbl(&a->reassoc_t);
    else if (k == "--reassociate-rotation") ok = dbl(&a->reassoc_r);
    else if (k == "--map-prune-distance") ok = dbl(&a->prune);
    else if (k == "--degeneracy-min-eigenvalue") ok = dbl(&a->degeneracy_min_eigenvalue);
    else if (k == "--project-degenerate") a->project_degenerate = true;
    else if (k == "--map-max-distance") ok = dbl(&a->map_max_distance);
    else if (k == "--search-l1") ok = intg(&a->search_l1);
    else if (k == "--max-neighbour-distance") ok = dbl(&a->max_neighbour_distance);
    else if (k == "--lidar-only") a->lidar_only = true;
    else if (k == "--no-deskew") a->deskew = false;
    else if (k == "--noise-free") a->noise_free = true;
    // Google Benchmark flags (scripts/bench_smoke.sh passes them to every bench_*): a 2 s
    // parking run proves the runner works.
    else if (k.rfind("--benchmark_", 0) == 0) a->smoke = true;
    else { std::fprintf(stderr, "bench_lio_sequences: unknown argument '%s'\n", k.c_str()); return false; }
    if (!ok) return false;
  }
  return true;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1))];
}

// CPU time of this thread [ms] (the shared machine's load inflates wall time, not this).
double threadCpuMs() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e3 * static_cast<double>(ts.tv_sec) + 1e-6 * static_cast<double>(ts.tv_nsec);
}

// Peak resident set size [MiB] of this process (Linux), 0 when unavailable.
double vmHwmMiB() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;  // kB
  return 0.0;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  if (!parse(argc, argv, &args)) {
    usage();
    return 2;
  }
  if (args.smoke && args.duration <= 0.0) args.duration = 2.0;
  lvi::sim::ScenarioOptions opt;
  opt.seed = args.seed;
  opt.duration = args.duration;
  opt.lidar = args.lidar;
  opt.trajectory_path = args.trajectory;
  opt.noise_free = args.noise_free;
  auto scenario = lvi::sim::makeScenario(args.scenario, opt);
  if (!scenario) {
    std::fprintf(stderr, "bench_lio_sequences: %s\n", scenario.status().toString().c_str());
    return 2;
  }
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  shared->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(shared);
  if (!sim) {
    std::fprintf(stderr, "bench_lio_sequences: %s\n", sim.status().toString().c_str());
    return 1;
  }
  lvi::LioConfig config;
  config.mode = args.lidar_only ? lvi::OdometryMode::kLidarOnly : lvi::OdometryMode::kLio;
  config.deskew = args.deskew;
  config.T_imu_lidar = shared->sensors.T_imu_lidar;
  config.imu.gravity_world = shared->sensors.imu.gravity_world;
  if (args.voxel >= 0) config.preprocess.voxel_size = args.voxel;
  if (args.map_voxel > 0) config.map.voxel_size = args.map_voxel;
  if (args.sigma > 0) config.scan_to_map.point_sigma = args.sigma;
  if (args.iterations > 0) config.filter.max_iterations = args.iterations;
  if (args.max_points_per_voxel > 0) config.map.max_points_per_voxel = args.max_points_per_voxel;
  if (args.neighbours > 0) config.scan_to_map.num_neighbours = args.neighbours;
  if (args.range_bearing) config.scan_to_map.range_bearing_noise = true;
  if (args.reassoc_t >= 0) config.scan_to_map.reassociate_translation = args.reassoc_t;
  if (args.reassoc_r >= 0) config.scan_to_map.reassociate_rotation = args.reassoc_r;
  if (args.prune >= 0) config.map_prune_distance = args.prune;
  if (args.map_max_distance > 0) config.map.max_distance = args.map_max_distance;
  if (args.search_l1 >= 0) config.map.max_search_l1 = args.search_l1;
  if (args.max_neighbour_distance > 0)
    config.scan_to_map.max_neighbour_distance = args.max_neighbour_distance;
  if (args.degeneracy_min_eigenvalue >= 0) {
    config.degeneracy_report.min_eigenvalue = args.degeneracy_min_eigenvalue;
    config.filter.degeneracy.min_eigenvalue = args.degeneracy_min_eigenvalue;
  }
  if (args.project_degenerate) {
    // Hold the pose along degenerate directions ([δθ; δp] are the NavState's first 6 DoF).
    config.filter.degeneracy.enabled = true;
    config.filter.degeneracy.project_update = true;
    config.filter.degeneracy.block_offset = 0;
    config.filter.degeneracy.block_size = 6;
    config.filter.degeneracy.min_eigenvalue = config.degeneracy_report.min_eigenvalue;
  }
  auto odo = lvi::LioOdometry::create(config);
  if (!odo) {
    std::fprintf(stderr, "bench_lio_sequences: %s\n", odo.status().toString().c_str());
    return 1;
  }

  std::vector<lvi::SE3d> est, gt;
  std::vector<double> min_eig;  // smallest eigenvalue of the pose information per update
  std::vector<double> ms, cpu;  // wall and thread-CPU time per sweep [ms]
  std::size_t refused = 0, not_updated = 0, degenerate = 0, max_map_points = 0;
  double input_points = 0, kept_points = 0, length = 0, associations = 0, iterations = 0;
  double hwm_at_100m = 0.0, length_at_100m = 0.0;
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      if (!args.lidar_only) (void)odo->addImu(ev.imu);
      continue;
    }
    if (ev.type != lvi::sim::SimEvent::Type::kLidar) continue;
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = threadCpuMs();
    auto frame = odo->addLidar(ev.cloud);
    const double cpu_ms = threadCpuMs() - c0;
    const double dt_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!frame) {
      ++refused;
      continue;
    }
    if (!frame->initialising) {
      ms.push_back(dt_ms);
      cpu.push_back(cpu_ms);
      if (!frame->updated) ++not_updated;
    }
    if (frame->degenerate) ++degenerate;
    if (frame->updated) min_eig.push_back(frame->information_eigenvalues(0));
    input_points += static_cast<double>(frame->preprocess.input);
    kept_points += static_cast<double>(frame->association.points);
    associations += frame->associations;
    iterations += frame->iterations;
    max_map_points = std::max(max_map_points, frame->map_points);
    est.push_back(frame->T_world_imu);
    gt.push_back(shared->T_world_imu(frame->stamp_end - shared->sensors.lidar_time_offset));
    if (gt.size() >= 2) length += (gt.back().translation() - gt[gt.size() - 2].translation()).norm();
    if (hwm_at_100m == 0.0 && length >= 100.0) {
      hwm_at_100m = vmHwmMiB();
      length_at_100m = length;
    }
  }
  if (!sim->status().ok()) {
    std::fprintf(stderr, "bench_lio_sequences: simulator: %s\n", sim->status().toString().c_str());
    return 1;
  }
  const double hwm = vmHwmMiB();
  double ate_rmse = -1.0, ate_max = -1.0, rel_err = -1.0, rot_err = -1.0;
  lvi::eval::KittiSegmentOptions seg_opt;
  seg_opt.step_frames = 1;
  if (length < 200.0) {
    seg_opt.lengths_m.clear();
    for (int k = 1; k <= 8; ++k) seg_opt.lengths_m.push_back(length / 10.0 * k);
  }
  if (est.size() >= 3) {
    auto ate = lvi::eval::computeAte(gt, est, lvi::eval::Alignment::kSE3);
    if (ate) {
      ate_rmse = ate->translation_m.rmse;
      ate_max = ate->translation_m.max;
    }
    auto seg = lvi::eval::computeKittiSegmentErrors(gt, est, seg_opt);
    if (seg) {
      rel_err = seg->t_err_percent;
      rot_err = seg->r_err_deg_per_100m;
    }
  }
  const double n = static_cast<double>(std::max<std::size_t>(est.size(), 1));
  const double growth = length > length_at_100m + 100.0 && hwm_at_100m > 0.0
                            ? (hwm - hwm_at_100m) / ((length - length_at_100m) / 1000.0)
                            : 0.0;
  const auto& c = odo->counters();
  std::printf("scenario        %s (%s LiDAR, seed %llu%s)\n", args.scenario.c_str(),
              shared->sensors.lidar.name.c_str(), args.seed, args.noise_free ? ", noise-free" : "");
  std::printf("mode            %s, deskew %s\n", args.lidar_only ? "LiDAR-only" : "LIO",
              args.deskew ? "on" : "off");
  std::printf("sweeps          %zu (refused %zu, without update %zu, degenerate %zu)\n", est.size(),
              refused, not_updated, degenerate);
  std::printf("points/sweep    %.0f input, %.0f after preprocessing\n", input_points / n, kept_points / n);
  std::printf("update          %.2f iterations, %.2f neighbour searches per sweep\n", iterations / n,
              associations / n);
  std::printf("degeneracy      smallest information eigenvalue: min %.3g, p5 %.3g, median %.3g\n",
              percentile(min_eig, 0.0), percentile(min_eig, 0.05), percentile(min_eig, 0.5));
  std::printf("length          %.1f m\n", length);
  std::printf("ATE (SE3)       rmse %.4f m, max %.4f m\n", ate_rmse, ate_max);
  std::printf("relative error  %.3f %%, %.4f deg/100m (segments %.0f..%.0f m)\n", rel_err, rot_err,
              seg_opt.lengths_m.front(), seg_opt.lengths_m.back());
  std::printf("ms per sweep    CPU median %.2f, p95 %.2f; wall median %.2f, p95 %.2f\n",
              percentile(cpu, 0.5), percentile(cpu, 0.95), percentile(ms, 0.5), percentile(ms, 0.95));
  std::printf("memory          VmHWM %.1f MiB (after 100 m: %.1f MiB; growth %.1f MiB/km), map max %zu points\n",
              hwm, hwm_at_100m, growth, max_map_points);
  std::printf("counters        imu %zu, sweeps %zu, updates skipped %zu, failed %zu\n", c.imu_rejected,
              c.sweeps_rejected, c.updates_skipped, c.updates_failed);
  // Issue #5's speed targets, single thread, CPU ms per sweep (median): 8 ms for a VLP-16
  // sweep (~30k points), 25 ms for an HDL-64E sweep (~120k points); 0 = no target for this LiDAR.
  const std::string& lidar_name = shared->sensors.lidar.name;
  const double target_ms = lidar_name == "VLP-16" ? 8.0 : lidar_name == "HDL-64E" ? 25.0 : 0.0;
  const bool target_met = target_ms > 0.0 && percentile(cpu, 0.5) <= target_ms;
  if (target_ms > 0.0)
    std::printf("speed target    %.0f ms per sweep (CPU median): %s\n", target_ms,
                target_met ? "met" : "NOT met");
  std::printf("RESULT scenario=%s lidar=%s mode=%s deskew=%d sweeps=%zu length_m=%.1f ate_m=%.4f "
              "rel_pct=%.3f cpu_ms_median=%.2f cpu_ms_p95=%.2f vmhwm_mib=%.1f growth_mib_per_km=%.1f "
              "target_ms=%.0f target_met=%d\n",
              args.scenario.c_str(), shared->sensors.lidar.name.c_str(),
              args.lidar_only ? "lidar_only" : "lio", args.deskew ? 1 : 0, est.size(), length, ate_rmse,
              rel_err, percentile(cpu, 0.5), percentile(cpu, 0.95), hwm, growth, target_ms,
              target_met ? 1 : 0);
  return 0;
}
