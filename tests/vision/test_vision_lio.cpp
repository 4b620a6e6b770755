// The camera update inside LioOdometry on the simulator's `parking`: VIO-only beats IMU dead
// reckoning, LVIO tracks, and bad images are skipped with a reason while the filter stays valid.
#include <cmath>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace lvi {
namespace {

struct RunResult {
  double final_error = 0.0;  // [m] anchored at the first sweep
  int image_updates = 0;
  int images = 0;
};

std::shared_ptr<sim::Scenario> parking(double duration) {
  sim::ScenarioOptions opt;
  opt.duration = duration;
  opt.camera_rate_hz = 10.0;
  auto s = sim::makeScenario("parking", opt);
  EXPECT_TRUE(s.ok());
  return std::make_shared<sim::Scenario>(std::move(*s));
}

LioConfig configFor(const sim::Scenario& sc, bool lidar, bool vision) {
  LioConfig c;
  c.T_imu_lidar = sc.sensors.T_imu_lidar;
  c.imu.gravity_world = sc.sensors.imu.gravity_world;
  c.lidar_update = lidar;
  c.visual_update = vision;
  c.vision.camera = sc.sensors.camera;
  c.vision.T_imu_cam = sc.sensors.T_imu_cam;
  c.vision.time_offset = sc.sensors.camera_time_offset;
  return c;
}

// Runs until `stop` seconds; returns the odometry for further calls.
RunResult runFor(const std::shared_ptr<sim::Scenario>& sc, LioOdometry* odo, bool images) {
  RunResult r;
  sc->sensors.enable_camera = images;
  auto sim = sim::Simulator::create(sc);
  EXPECT_TRUE(sim.ok());
  sim::SimEvent ev;
  bool first = true;
  SE3d T_align;
  while (sim->next(&ev)) {
    if (ev.type == sim::SimEvent::Type::kImu) {
      (void)odo->addImu(ev.imu);
    } else if (ev.type == sim::SimEvent::Type::kLidar) {
      auto f = odo->addLidar(ev.cloud);
      if (!f) continue;
      const SE3d gt = sc->T_world_imu(f->stamp_end);
      if (first) {
        T_align = gt * f->T_world_imu.inverse();
        first = false;
      }
      r.final_error = ((T_align * f->T_world_imu).translation() - gt.translation()).norm();
    } else if (odo->initialized()) {
      auto f = odo->addImage(ev.image);
      ++r.images;
      if (f.ok() && f->updated) ++r.image_updates;
    }
  }
  return r;
}

TEST(VisionLio, VioOnlyBeatsDeadReckoningAndLvioTracks) {
  auto sc = parking(8.0);
  auto dead = LioOdometry::create(configFor(*sc, false, false));
  auto vio = LioOdometry::create(configFor(*sc, false, true));
  auto lvio = LioOdometry::create(configFor(*sc, true, true));
  ASSERT_TRUE(dead.ok() && vio.ok() && lvio.ok());
  const RunResult rd = runFor(sc, &*dead, false);
  const RunResult rv = runFor(sc, &*vio, true);
  const RunResult rl = runFor(sc, &*lvio, true);
  std::printf("parking 8 s: dead reckoning %.3f m, VIO-only %.3f m (%d/%d image updates), LVIO %.3f m (%d/%d)\n",
              rd.final_error, rv.final_error, rv.image_updates, rv.images, rl.final_error,
              rl.image_updates, rl.images);
  EXPECT_GT(rv.image_updates, rv.images / 2);
  EXPECT_LT(rv.final_error, 0.5 * rd.final_error);
  EXPECT_GT(rl.image_updates, rl.images / 2);
  EXPECT_LT(rl.final_error, 0.3);
  ASSERT_NE(lvio->visualMap(), nullptr);
  EXPECT_GT(lvio->visualMap()->size(), 50u);
}

TEST(VisionLio, BadImagesAreSkippedWithAReasonAndTheFilterStaysValid) {
  auto sc = parking(3.0);
  auto odo = LioOdometry::create(configFor(*sc, true, true));
  ASSERT_TRUE(odo.ok());
  runFor(sc, &*odo, true);
  ASSERT_TRUE(odo->initialized());
  const auto& cam = sc->sensors.camera;
  const double t = odo->time();  // images at the state time (the IMU covers it)
  auto check = [&](const GrayImage& img, const std::string& word) {
    auto f = odo->addImage(img);
    ASSERT_TRUE(f.ok()) << f.status().toString();
    EXPECT_FALSE(f->updated);
    EXPECT_NE(f->skip_reason.find(word), std::string::npos) << f->skip_reason;
    EXPECT_TRUE(odo->pose().isFinite());
    EXPECT_TRUE(odo->navState().minus(odo->navState()).allFinite());
  };
  GrayImage black(cam.width, cam.height, 0);
  black.stamp = t;
  check(black, "black");
  GrayImage sat(cam.width, cam.height, 255);
  sat.stamp = t;
  check(sat, "saturated");
  GrayImage flat(cam.width, cam.height, 128);
  flat.stamp = t;
  check(flat, "textureless");
  // Wrong size: an error, the state untouched.
  const SE3d before = odo->pose();
  GrayImage small(cam.width / 2, cam.height / 2, 100);
  small.stamp = t;
  auto f = odo->addImage(small);
  EXPECT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find("calibration is"), std::string::npos) << f.status().toString();
  EXPECT_TRUE(odo->pose().isApprox(before, 1e-12));
  // An image before the state time is refused.
  GrayImage old(cam.width, cam.height, 100);
  old.stamp = t - 1.0;
  EXPECT_FALSE(odo->addImage(old).ok());
}

TEST(VisionLio, MissingCalibrationOrDisabledIsAnError) {
  auto sc = parking(1.5);
  LioConfig c = configFor(*sc, true, true);
  c.vision.camera = vision::CameraIntrinsics();  // missing
  auto odo = LioOdometry::create(c);
  ASSERT_TRUE(odo.ok());
  runFor(sc, &*odo, false);
  GrayImage img(320, 240, 100);
  img.stamp = odo->time();
  auto f = odo->addImage(img);
  ASSERT_FALSE(f.ok());
  EXPECT_EQ(f.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(f.status().message().find("calibration"), std::string::npos) << f.status().toString();
  EXPECT_TRUE(odo->pose().isFinite());

  auto off = LioOdometry::create(configFor(*sc, true, false));
  ASSERT_TRUE(off.ok());
  EXPECT_FALSE(off->addImage(img).ok());
}

}  // namespace
}  // namespace lvi
