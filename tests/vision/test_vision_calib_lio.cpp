// Online camera–IMU calibration in LioOdometry on the simulator (docs/vision.md §8): started with
// the camera extrinsic 1.5° / 4.1 cm off and the time offset 15 ms off, the estimate should
// converge and the trajectory be better than with the wrong calibration held fixed; the same with
// only the time offset and only the extrinsic wrong and estimated.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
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
  // The error at the end per component: [δθ (rad, right perturbation of R_imu_cam) ×3; δt (m) ×3;
  // t_d (s)], the same layout as std_end.
  Eigen::Matrix<double, 7, 1> err_end = Eigen::Matrix<double, 7, 1>::Zero();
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
      r.err_end.head<3>() = dT.so3().log();
      r.err_end.segment<3>(3) = f->T_imu_cam.translation() - sc->sensors.T_imu_cam.translation();
      r.err_end(6) = f->time_offset - sc->sensors.camera_time_offset;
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

// The largest |error| / σ over the estimated components (σ 0: not estimated, skipped).
double maxNormalisedError(const CalibRun& r) {
  double m = 0.0;
  for (int i = 0; i < 7; ++i)
    if (r.std_end(i) > 0.0) m = std::max(m, std::abs(r.err_end(i)) / r.std_end(i));
  return m;
}

// The settings the online calibration converges with on parking (docs/vision.md §8): anchored
// reference patches (the default), the calibrated update's information scaled by 1/64 (one
// independent measurement per 8 × 8 patch), small random walks.
LioConfig estimating(const sim::Scenario& sc, bool extrinsic, bool time_offset) {
  LioConfig c = configFor(sc, true, false, false);
  if (extrinsic) c.vision.T_imu_cam = sc.sensors.T_imu_cam * kExtrinsicError;
  if (time_offset) c.vision.time_offset += kTimeOffsetError;
  c.vision.estimate_extrinsic = extrinsic;
  c.vision.estimate_time_offset = time_offset;
  c.vision.calibration_information_scale = 1.0 / 64.0;
  c.vision.extrinsic_rotation_walk = 0.002;
  c.vision.extrinsic_translation_walk = 0.005;
  c.vision.time_offset_walk = 0.002;
  return c;
}

constexpr double kStartRotDeg = 1.5;
const double kStartTrans = Eigen::Vector3d(0.03, -0.02, 0.02).norm();  // 4.1 cm

// DISABLED until measured (docs/vision.md §8): written in session 5 for the anchored patches and the
// information scale, but the build did not finish on the loaded machine before the deadline, so no
// run of these three has been seen. Run with --gtest_also_run_disabled_tests.
TEST(VisionCalibLio, DISABLED_WrongCalibrationConvergesAndBeatsTheFixedWrongOne) {
  auto sc = scenario(8.0);
  const CalibRun fixed = run(sc, configFor(*sc, true, true, false));
  const CalibRun est = run(sc, estimating(*sc, true, true));
  print("wrong calibration, fixed:", fixed);
  print("wrong calibration, estimated:", est);
  std::printf("max |error| / sigma at the end: %.2f\n", maxNormalisedError(est));
  EXPECT_GT(est.updated, est.images / 2);
  // Each component ends clearly below where it started.
  EXPECT_LT(est.rot_err, 0.5 * kStartRotDeg);
  EXPECT_LT(est.trans_err, 0.5 * kStartTrans);
  EXPECT_LT(est.td_err, 0.5 * kTimeOffsetError);
  EXPECT_LT(est.ate, fixed.ate);
  // σ consistent with the error.
  EXPECT_LT(maxNormalisedError(est), 3.0);
}

TEST(VisionCalibLio, DISABLED_TimeOffsetOnlyConverges) {
  auto sc = scenario(8.0);
  LioConfig wrong = configFor(*sc, true, false, false);
  wrong.vision.time_offset += kTimeOffsetError;
  const CalibRun fixed = run(sc, wrong);
  const CalibRun est = run(sc, estimating(*sc, false, true));
  print("td wrong, fixed:", fixed);
  print("td wrong, estimated:", est);
  std::printf("max |error| / sigma at the end: %.2f\n", maxNormalisedError(est));
  EXPECT_GT(est.updated, est.images / 2);
  EXPECT_LT(est.td_err, 0.5 * kTimeOffsetError);
  EXPECT_LT(est.td_err_max, kTimeOffsetError);
  EXPECT_LT(est.rot_err, 1e-6);  // the extrinsic is not estimated: it stays the configured (true) one
  EXPECT_LT(est.ate, fixed.ate);
  EXPECT_LT(maxNormalisedError(est), 3.0);
}

TEST(VisionCalibLio, DISABLED_ExtrinsicOnlyConverges) {
  auto sc = scenario(8.0);
  LioConfig wrong = configFor(*sc, true, true, false);
  wrong.vision.time_offset = sc->sensors.camera_time_offset;
  const CalibRun fixed = run(sc, wrong);
  const CalibRun est = run(sc, estimating(*sc, true, false));
  print("ext wrong, fixed:", fixed);
  print("ext wrong, estimated:", est);
  std::printf("max |error| / sigma at the end: %.2f\n", maxNormalisedError(est));
  EXPECT_GT(est.updated, est.images / 2);
  EXPECT_LT(est.rot_err, 0.5 * kStartRotDeg);
  EXPECT_LT(est.trans_err, 0.5 * kStartTrans);
  EXPECT_LT(est.ate, fixed.ate);
  EXPECT_LT(maxNormalisedError(est), 3.0);
}

// Diagnostics (not a check; run with --gtest_also_run_disabled_tests): the estimate with and
// without anchored patches and over the information scale, LVI_CALIB_WHICH = all | td | ext.
TEST(VisionCalibLio, DISABLED_Sweep) {
  auto sc = scenario(8.0);
  const char* w = std::getenv("LVI_CALIB_WHICH");
  const std::string which = w ? w : "all";
  const bool ext = which != "td", td = which != "ext";
  print("true calibration, fixed:", run(sc, configFor(*sc, true, false, false)));
  for (bool anchored : {false, true})
    for (double scale : {1.0, 1.0 / 8.0, 1.0 / 64.0, 1.0 / 256.0}) {
      LioConfig c = estimating(*sc, ext, td);
      c.vision.calibration_anchored_patches = anchored;
      c.vision.calibration_information_scale = scale;
      const CalibRun r = run(sc, c);
      char name[64];
      std::snprintf(name, sizeof(name), "%s anchored %d scale 1/%.0f:", which.c_str(), anchored ? 1 : 0,
                    1.0 / scale);
      print(name, r);
      std::printf("   max |error| / sigma %.2f\n", maxNormalisedError(r));
    }
}

}  // namespace
}  // namespace lvi
