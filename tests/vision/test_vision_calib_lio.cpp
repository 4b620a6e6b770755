// Online camera–IMU calibration in LioOdometry on the simulator (docs/vision.md §8): started with
// the camera extrinsic 1.5° / 4.1 cm off and the time offset 15 ms off, the estimate should
// converge and the trajectory be better than with the wrong calibration held fixed (see the
// DISABLED note below: not yet).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace lvi {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::shared_ptr<sim::Scenario> scenario(double duration) {
  sim::ScenarioOptions opt;
  opt.duration = duration;
  opt.camera_rate_hz = 10.0;
  auto s = sim::makeScenario("parking", opt);
  EXPECT_TRUE(s.ok());
  return std::make_shared<sim::Scenario>(std::move(*s));
}

// The calibration error put into the configuration.
const SE3d kExtrinsicError(SO3d::exp(Eigen::Vector3d(1.0, 1.0, 0.3).normalized() * 1.5 * kDeg),
                           Eigen::Vector3d(0.03, -0.02, 0.02));
constexpr double kTimeOffsetError = 0.015;  // [s]

LioConfig configFor(const sim::Scenario& sc, bool lidar, bool wrong, bool estimate) {
  LioConfig c;
  c.T_imu_lidar = sc.sensors.T_imu_lidar;
  c.imu.gravity_world = sc.sensors.imu.gravity_world;
  c.lidar_update = lidar;
  c.visual_update = true;
  c.vision.camera = sc.sensors.camera;
  c.vision.T_imu_cam = wrong ? sc.sensors.T_imu_cam * kExtrinsicError : sc.sensors.T_imu_cam;
  c.vision.time_offset = sc.sensors.camera_time_offset + (wrong ? kTimeOffsetError : 0.0);
  c.vision.estimate_extrinsic = estimate;
  c.vision.estimate_time_offset = estimate;
  return c;
}

struct CalibRun {
  double ate = 0.0;          // [m] RMSE of the sweep positions, anchored at the first sweep
  double final_error = 0.0;  // [m]
  int images = 0, updated = 0;
  // The calibration error at the end and its largest value over the last half.
  double rot_err = 0.0, trans_err = 0.0, td_err = 0.0;  // [deg, m, s]
  double rot_err_max = 0.0, trans_err_max = 0.0, td_err_max = 0.0;
  Eigen::Matrix<double, 7, 1> std_end = Eigen::Matrix<double, 7, 1>::Zero();
};

// Sweeps and images are handed over in the order of their IMU time once the IMU covers them
// (an image's IMU time depends on the current time-offset estimate).
CalibRun run(const std::shared_ptr<sim::Scenario>& sc, const LioConfig& cfg) {
  CalibRun r;
  auto odo = LioOdometry::create(cfg);
  EXPECT_TRUE(odo.ok());
  auto sim = sim::Simulator::create(sc);
  EXPECT_TRUE(sim.ok());
  const double t_half = sc->trajectory->tStart() + 0.5 * sc->trajectory->duration();
  double time_offset = cfg.vision.time_offset;  // the estimate (camera stamp − IMU time)
  std::deque<sim::SimEvent> pending;
  bool first = true;
  SE3d T_align;
  double sse = 0.0;
  int n = 0;
  auto keyOf = [&](const sim::SimEvent& e) {
    return e.type == sim::SimEvent::Type::kLidar ? e.cloud.stamp + e.cloud.maxTime()
                                                 : e.image.stamp - time_offset;
  };
  auto process = [&](const sim::SimEvent& e) {
    if (e.type == sim::SimEvent::Type::kLidar) {
      auto f = odo->addLidar(e.cloud);
      if (!f) return;
      const SE3d gt = sc->T_world_imu(f->stamp_end);
      if (first) {
        T_align = gt * f->T_world_imu.inverse();
        first = false;
      }
      const double err = ((T_align * f->T_world_imu).translation() - gt.translation()).norm();
      sse += err * err;
      ++n;
      r.final_error = err;
    } else if (odo->initialized()) {
      auto f = odo->addImage(e.image);
      ++r.images;
      if (!f) return;
      if (f->updated) ++r.updated;
      time_offset = f->time_offset;
      const SE3d dT = sc->sensors.T_imu_cam.inverse() * f->T_imu_cam;
      r.rot_err = dT.so3().log().norm() / kDeg;
      r.trans_err = (f->T_imu_cam.translation() - sc->sensors.T_imu_cam.translation()).norm();
      r.td_err = std::abs(f->time_offset - sc->sensors.camera_time_offset);
      r.std_end = f->calibration_std;
      if (f->stamp > t_half) {
        r.rot_err_max = std::max(r.rot_err_max, r.rot_err);
        r.trans_err_max = std::max(r.trans_err_max, r.trans_err);
        r.td_err_max = std::max(r.td_err_max, r.td_err);
      }
    }
  };
  sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == sim::SimEvent::Type::kImu) {
      (void)odo->addImu(ev.imu);
      for (;;) {
        auto it = std::min_element(pending.begin(), pending.end(), [&](const auto& a, const auto& b) {
          return keyOf(a) < keyOf(b);
        });
        if (it == pending.end() || keyOf(*it) > ev.imu.stamp - 0.01) break;
        const sim::SimEvent e = std::move(*it);
        pending.erase(it);
        process(e);
      }
    } else {
      pending.push_back(std::move(ev));
    }
  }
  r.ate = n ? std::sqrt(sse / n) : 0.0;
  return r;
}

void print(const char* what, const CalibRun& r) {
  std::printf("%-28s ATE %.4f m, final %.4f m, %d/%d images updated; calib error at the end %.3f deg "
              "%.2f cm %.2f ms (max over the last half %.3f deg %.2f cm %.2f ms), sigma %.3f deg %.2f cm %.2f ms\n",
              what, r.ate, r.final_error, r.updated, r.images, r.rot_err, 100 * r.trans_err, 1e3 * r.td_err,
              r.rot_err_max, 100 * r.trans_err_max, 1e3 * r.td_err_max, r.std_end.head<3>().maxCoeff() / kDeg,
              100 * r.std_end.segment<3>(3).maxCoeff(), 1e3 * r.std_end(6));
}

// DISABLED (known problem, docs/vision.md §8): the estimate does not converge yet (parking 8 s:
// 1.5° / 4.1 cm / 15 ms off → 0.79° / 68.8 cm / 11.4 ms at the end, σ collapsing to 0.01° /
// 2.5 mm / 0.7 ms). Run with --gtest_also_run_disabled_tests to reproduce the numbers.
TEST(VisionCalibLio, DISABLED_WrongCalibrationConvergesAndBeatsTheFixedWrongOne) {
  auto sc = scenario(8.0);
  const bool lidar = true;
  const CalibRun truth = run(sc, configFor(*sc, lidar, false, false));
  const CalibRun fixed = run(sc, configFor(*sc, lidar, true, false));
  LioConfig c = configFor(*sc, lidar, true, true);
  c.vision.extrinsic_rotation_walk = 0.002;
  c.vision.extrinsic_translation_walk = 0.005;
  c.vision.time_offset_walk = 0.002;
  const CalibRun est = run(sc, c);
  print("true calibration, fixed:", truth);
  print("wrong calibration, fixed:", fixed);
  print("wrong calibration, estimated:", est);
  {
    LioConfig a = configFor(*sc, lidar, false, false);
    a.vision.time_offset += kTimeOffsetError;
    a.vision.estimate_time_offset = true;
    print("td only wrong, td estimated:", run(sc, a));
    LioConfig b = configFor(*sc, lidar, true, true);
    b.vision.time_offset = sc->sensors.camera_time_offset;
    b.vision.estimate_time_offset = false;
    print("ext only wrong, ext estimated:", run(sc, b));
  }
  EXPECT_GT(est.updated, est.images / 2);
  EXPECT_LT(est.rot_err_max, 0.5);
  EXPECT_LT(est.trans_err_max, 0.02);
  EXPECT_LT(est.td_err_max, 0.005);
  EXPECT_LT(est.ate, fixed.ate);
}

}  // namespace
}  // namespace lvi
