// lvi_vio_eval: the paper's Table I on the simulator: LIO-only, VIO-only and LVIO (no back end)
// on one scenario, with the ATE, the drift along the world x axis (the corridor's axis) and the
// milliseconds per LiDAR sweep and per camera update.
//
//   bench_vision_vio_eval [--sim corridor] [--duration S] [--camera-width 320] [--camera-rate 10]
//                         [--modes lio,vio,lvio] [--sigma 8] [--points 500] [--seed 1]
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "lvi/eval/ate.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

struct Args {
  std::string sim = "corridor";
  double duration = 0.0;
  int camera_width = 320;
  double camera_rate = 10.0;
  std::string modes = "lio,vio,lvio";
  double sigma = 0.0;
  int points = 0;
  unsigned seed = 1;
};

struct Result {
  std::string mode;
  std::size_t frames = 0, images = 0, image_updates = 0, skipped = 0, refused = 0;
  double ate_rmse = 0, final_err = 0, max_axis_err = 0, final_axis_err = 0, length = 0;
  double ms_lidar = 0, ms_image = 0;
  std::string first_skip;
};

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

Result run(const Args& a, const std::string& mode) {
  Result res;
  res.mode = mode;
  lvi::sim::ScenarioOptions opt;
  opt.seed = a.seed;
  opt.duration = a.duration;
  opt.camera_width = a.camera_width;
  opt.camera_rate_hz = a.camera_rate;
  auto scenario = lvi::sim::makeScenario(a.sim, opt);
  if (!scenario) {
    std::fprintf(stderr, "%s\n", scenario.status().toString().c_str());
    std::exit(2);
  }
  auto sc = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  const bool vision = mode != "lio";
  sc->sensors.enable_camera = vision;
  auto sim = lvi::sim::Simulator::create(sc);
  if (!sim) {
    std::fprintf(stderr, "%s\n", sim.status().toString().c_str());
    std::exit(2);
  }
  lvi::LioConfig cfg;
  cfg.T_imu_lidar = sc->sensors.T_imu_lidar;
  cfg.imu.gravity_world = sc->sensors.imu.gravity_world;
  cfg.lidar_update = mode != "vio";
  cfg.visual_update = vision;
  cfg.vision.camera = sc->sensors.camera;
  cfg.vision.T_imu_cam = sc->sensors.T_imu_cam;
  cfg.vision.time_offset = sc->sensors.camera_time_offset - sc->sensors.imu.time_offset;
  if (a.sigma > 0) cfg.vision.photometric.sigma = a.sigma;
  if (a.points > 0) cfg.vision.max_points_per_frame = static_cast<std::size_t>(a.points);
  auto odo = lvi::LioOdometry::create(cfg);
  if (!odo) {
    std::fprintf(stderr, "%s\n", odo.status().toString().c_str());
    std::exit(2);
  }
  std::vector<lvi::SE3d> gt, est;
  double ms_l = 0, ms_i = 0;
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      (void)odo->addImu(ev.imu);
    } else if (ev.type == lvi::sim::SimEvent::Type::kLidar) {
      const auto t0 = Clock::now();
      auto f = odo->addLidar(ev.cloud);
      ms_l += msSince(t0);
      if (!f) {
        ++res.refused;
        continue;
      }
      ++res.frames;
      est.push_back(f->T_world_imu);
      gt.push_back(sc->T_world_imu(f->stamp_end - sc->sensors.imu.time_offset));
    } else if (vision && odo->initialized()) {
      const auto t0 = Clock::now();
      auto f = odo->addImage(ev.image);
      ms_i += msSince(t0);
      ++res.images;
      if (f && f->updated) ++res.image_updates;
      else {
        ++res.skipped;
        if (res.first_skip.empty()) res.first_skip = f ? f->skip_reason : f.status().toString();
      }
    }
  }
  res.ms_lidar = res.frames ? ms_l / res.frames : 0;
  res.ms_image = res.images ? ms_i / res.images : 0;
  if (est.size() >= 3) {
    auto ate = lvi::eval::computeAte(gt, est, lvi::eval::Alignment::kSE3);
    if (ate) res.ate_rmse = ate->translation_m.rmse;
    // Drift: the estimate anchored at its first pose (its own gauge), error along world x.
    const lvi::SE3d T_align = gt.front() * est.front().inverse();
    for (std::size_t i = 0; i < est.size(); ++i) {
      const Eigen::Vector3d e = (T_align * est[i]).translation() - gt[i].translation();
      res.max_axis_err = std::max(res.max_axis_err, std::abs(e.x()));
      if (i + 1 == est.size()) {
        res.final_err = e.norm();
        res.final_axis_err = e.x();
      }
      if (i > 0) res.length += (gt[i].translation() - gt[i - 1].translation()).norm();
    }
  }
  return res;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  bool smoke = false;  // Google Benchmark flags (scripts/bench_smoke.sh): a short run only
  for (int i = 1; i < argc; i += 2) {
    const std::string k = argv[i];
    if (k.rfind("--benchmark_", 0) == 0) {
      smoke = true;
      --i;  // a single token
      continue;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "option %s needs a value\n", k.c_str());
      return 2;
    }
    const std::string v = argv[i + 1];
    if (k == "--sim") a.sim = v;
    else if (k == "--duration") a.duration = std::atof(v.c_str());
    else if (k == "--camera-width") a.camera_width = std::atoi(v.c_str());
    else if (k == "--camera-rate") a.camera_rate = std::atof(v.c_str());
    else if (k == "--modes") a.modes = v;
    else if (k == "--sigma") a.sigma = std::atof(v.c_str());
    else if (k == "--points") a.points = std::atoi(v.c_str());
    else if (k == "--seed") a.seed = static_cast<unsigned>(std::atoi(v.c_str()));
    else {
      std::fprintf(stderr, "unknown option %s\n", k.c_str());
      return 2;
    }
  }
  if (smoke) a.duration = 3.0;
  std::vector<Result> results;
  std::stringstream ss(a.modes);
  std::string m;
  while (std::getline(ss, m, ',')) {
    results.push_back(run(a, m));
    const Result& r = results.back();
    std::printf("%-5s sweeps %zu (refused %zu) images %zu (updated %zu, skipped %zu%s%s)\n", r.mode.c_str(),
                r.frames, r.refused, r.images, r.image_updates, r.skipped,
                r.first_skip.empty() ? "" : ", first: ", r.first_skip.c_str());
    std::fflush(stdout);
  }
  std::printf("\nscenario %s, %.0f m driven, camera %d px at %.0f Hz\n", a.sim.c_str(),
              results.empty() ? 0.0 : results[0].length, a.camera_width, a.camera_rate);
  std::printf("%-5s %12s %14s %16s %16s %12s %12s\n", "mode", "ATE rmse [m]", "final err [m]",
              "final x err [m]", "max |x err| [m]", "ms/sweep", "ms/image");
  for (const auto& r : results)
    std::printf("%-5s %12.3f %14.3f %16.3f %16.3f %12.2f %12.2f\n", r.mode.c_str(), r.ate_rmse,
                r.final_err, r.final_axis_err, r.max_axis_err, r.ms_lidar, r.ms_image);
  return 0;
}
