// Bit-identity check (not a test): dumps every sweep and image result of parking LVIO and
// VIO-only runs as hex floats, so `md5sum` of the output compares two builds
// (docs/vision.md, "Online camera calibration"). Usage: vision_pose_dump [seconds]
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

void dumpPose(const char* what, double t, const lvi::SE3d& T) {
  const Eigen::Quaterniond q = T.so3().quaternion();
  const Eigen::Vector3d p = T.translation();
  std::printf("%s %a %a %a %a %a %a %a %a\n", what, t, q.w(), q.x(), q.y(), q.z(), p.x(), p.y(), p.z());
}

int run(double duration, bool lidar) {
  lvi::sim::ScenarioOptions opt;
  opt.duration = duration;
  opt.camera_rate_hz = 10.0;
  auto s = lvi::sim::makeScenario("parking", opt);
  if (!s) return 1;
  auto sc = std::make_shared<lvi::sim::Scenario>(std::move(*s));
  lvi::LioConfig c;
  c.T_imu_lidar = sc->sensors.T_imu_lidar;
  c.imu.gravity_world = sc->sensors.imu.gravity_world;
  c.lidar_update = lidar;
  c.visual_update = true;
  c.vision.camera = sc->sensors.camera;
  c.vision.T_imu_cam = sc->sensors.T_imu_cam;
  c.vision.time_offset = sc->sensors.camera_time_offset;
  auto odo = lvi::LioOdometry::create(c);
  auto sim = lvi::sim::Simulator::create(sc);
  if (!odo || !sim) {
    std::fprintf(stderr, "odo %d %s sim %d %s\n", odo.ok() ? 1 : 0, odo.status().toString().c_str(), sim.ok() ? 1 : 0, sim.status().toString().c_str());
    return 1;
  }
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      (void)odo->addImu(ev.imu);
    } else if (ev.type == lvi::sim::SimEvent::Type::kLidar) {
      auto f = odo->addLidar(ev.cloud);
      if (!f) continue;
      dumpPose("sweep", f->stamp_end, f->T_world_imu);
      std::printf("  diag %a %a it %d\n", f->pose_covariance(0, 0), f->pose_covariance(5, 5), f->iterations);
    } else if (odo->initialized()) {
      auto f = odo->addImage(ev.image);
      if (!f) continue;
      dumpPose("image", f->stamp, f->T_world_imu);
      std::printf("  upd %d it %d used %d tracked %d added %d map %zu ab %a %a\n", f->updated ? 1 : 0,
                  f->iterations, f->points_used, f->points_tracked, f->points_added, f->map_points,
                  f->brightness.alpha, f->brightness.beta);
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const double duration = argc > 1 ? std::atof(argv[1]) : 6.0;
  if (run(duration, true) != 0 || run(duration, false) != 0) return 1;
  return 0;
}
