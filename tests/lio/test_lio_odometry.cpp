// LioOdometry end to end on the simulator's `parking` scenario: the estimate against ground
// truth, LIO against LiDAR-only, and bad input that must leave the filter valid.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/eval/ate.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

struct RunResult {
  std::vector<lvi::SE3d> est, gt;
  std::size_t refused = 0;
};

RunResult runParking(lvi::OdometryMode mode, bool deskew, double duration) {
  lvi::sim::ScenarioOptions opt;
  opt.duration = duration;
  auto scenario = lvi::sim::makeScenario("parking", opt);
  EXPECT_TRUE(scenario.ok()) << scenario.status();
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  shared->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(shared);
  EXPECT_TRUE(sim.ok()) << sim.status();
  lvi::LioConfig config;
  config.mode = mode;
  config.deskew = deskew;
  config.T_imu_lidar = shared->sensors.T_imu_lidar;
  config.imu.gravity_world = shared->sensors.imu.gravity_world;
  auto odo = lvi::LioOdometry::create(config);
  EXPECT_TRUE(odo.ok()) << odo.status();
  RunResult r;
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu && mode == lvi::OdometryMode::kLio) {
      EXPECT_TRUE(odo->addImu(ev.imu).ok());
    } else if (ev.type == lvi::sim::SimEvent::Type::kLidar) {
      auto frame = odo->addLidar(ev.cloud);
      if (!frame) {
        ++r.refused;
        continue;
      }
      EXPECT_TRUE(frame->T_world_imu.isFinite());
      r.est.push_back(frame->T_world_imu);
      r.gt.push_back(shared->T_world_imu(frame->stamp_end - shared->sensors.lidar_time_offset));
    }
  }
  EXPECT_TRUE(sim->status().ok()) << sim->status();
  return r;
}

double ateRmse(const RunResult& r) {
  auto ate = lvi::eval::computeAte(r.gt, r.est, lvi::eval::Alignment::kSE3);
  EXPECT_TRUE(ate.ok()) << ate.status();
  return ate ? ate->translation_m.rmse : std::numeric_limits<double>::infinity();
}

TEST(LioOdometry, ParkingLioTracksGroundTruthAndBeatsLidarOnly) {
  const RunResult lio = runParking(lvi::OdometryMode::kLio, true, 12.0);
  const RunResult lidar_only = runParking(lvi::OdometryMode::kLidarOnly, true, 12.0);
  ASSERT_GT(lio.est.size(), 100u);
  EXPECT_EQ(lio.refused, 0u);
  const double ate_lio = ateRmse(lio);
  const double ate_lo = ateRmse(lidar_only);
  RecordProperty("ate_lio_m", std::to_string(ate_lio));
  RecordProperty("ate_lidar_only_m", std::to_string(ate_lo));
  std::printf("parking 12 s: ATE LIO %.4f m, LiDAR-only %.4f m\n", ate_lio, ate_lo);
  EXPECT_LT(ate_lio, 0.15);
  EXPECT_LT(ate_lio, ate_lo);
}

TEST(LioOdometry, BadInputIsRefusedAndTheFilterStaysValid) {
  lvi::LioConfig config;
  auto odo = lvi::LioOdometry::create(config);
  ASSERT_TRUE(odo.ok());
  // IMU: NaN and time going backwards are refused and counted.
  lvi::ImuSample s;
  s.stamp = 1.0;
  s.acc_imu = Eigen::Vector3d(0, 0, 9.81);
  EXPECT_TRUE(odo->addImu(s).ok());
  lvi::ImuSample bad = s;
  bad.acc_imu.x() = std::numeric_limits<double>::quiet_NaN();
  bad.stamp = 1.1;
  EXPECT_FALSE(odo->addImu(bad).ok());
  lvi::ImuSample back = s;
  back.stamp = 0.5;
  EXPECT_FALSE(odo->addImu(back).ok());
  EXPECT_EQ(odo->counters().imu_rejected, 2u);
  // An empty sweep, an all-NaN sweep, and a sweep without IMU coverage are refused.
  lvi::PointCloud empty;
  empty.stamp = 1.0;
  EXPECT_FALSE(odo->addLidar(empty).ok());
  lvi::PointCloud nan_cloud;
  nan_cloud.stamp = 1.0;
  lvi::LidarPoint p;
  p.p = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  nan_cloud.points.assign(100, p);
  EXPECT_FALSE(odo->addLidar(nan_cloud).ok());
  lvi::PointCloud late;
  late.stamp = 10.0;
  lvi::LidarPoint q;
  q.p = Eigen::Vector3f(5, 0, 0);
  late.points.assign(100, q);
  auto r = odo->addLidar(late);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), lvi::StatusCode::kFailedPrecondition);
  EXPECT_EQ(odo->counters().sweeps_rejected, 3u);
  EXPECT_FALSE(odo->initialized());
  EXPECT_TRUE(odo->pose().isFinite());
  // An invalid configuration is an error, not a crash.
  lvi::LioConfig bad_cfg;
  bad_cfg.init_window = -1.0;
  EXPECT_FALSE(lvi::LioOdometry::create(bad_cfg).ok());
}

// A gap in the IMU stream inside a sweep and a sweep that goes back in time: each is refused with
// a status and counted, and the odometry carries on (the state is bridged over the gap).
TEST(LioOdometry, ImuGapAndBackwardSweepAreRefusedAndTrackingRecovers) {
  lvi::sim::ScenarioOptions opt;
  opt.duration = 8.0;
  auto scenario = lvi::sim::makeScenario("parking", opt);
  ASSERT_TRUE(scenario.ok()) << scenario.status();
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  shared->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(shared);
  ASSERT_TRUE(sim.ok());
  lvi::LioConfig config;
  config.T_imu_lidar = shared->sensors.T_imu_lidar;
  config.imu.gravity_world = shared->sensors.imu.gravity_world;
  auto odo = lvi::LioOdometry::create(config);
  ASSERT_TRUE(odo.ok());
  const double gap_from = shared->t_start + 3.02, gap_to = gap_from + 0.35;  // [s] > max_dt
  std::size_t refused = 0, accepted_after_gap = 0, out_of_range = 0;
  double max_err_after_gap = 0.0;
  lvi::PointCloud last_cloud;
  lvi::SE3d est_first, gt_first;
  bool replayed = false;
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      if (ev.imu.stamp > gap_from && ev.imu.stamp < gap_to) continue;  // the gap
      ASSERT_TRUE(odo->addImu(ev.imu).ok());
      continue;
    }
    if (ev.type != lvi::sim::SimEvent::Type::kLidar) continue;
    auto frame = odo->addLidar(ev.cloud);
    if (!frame) {
      ++refused;
      if (frame.status().code() == lvi::StatusCode::kOutOfRange) ++out_of_range;
      EXPECT_TRUE(odo->pose().isFinite());
      EXPECT_TRUE(odo->navState().isFinite());
      continue;
    }
    // Time going backwards: the previous sweep again, once, after it was processed.
    if (!replayed && ev.index == 20) {
      const double t_before = odo->time();
      const auto x_before = odo->navState();
      auto again = odo->addLidar(last_cloud);
      EXPECT_FALSE(again.ok());
      EXPECT_EQ(again.status().code(), lvi::StatusCode::kInvalidArgument);
      EXPECT_EQ(odo->time(), t_before);
      // Unchanged: x ⊟ x itself is ~1e-19, not 0 (SO(3)/S² log of RᵀR in floating point).
      EXPECT_LT(odo->navState().minus(x_before).norm(), 1e-12);
      replayed = true;
    }
    last_cloud = ev.cloud;
    const lvi::SE3d gt = shared->T_world_imu(frame->stamp_end - shared->sensors.lidar_time_offset);
    if (frame->initialising) {
      est_first = frame->T_world_imu;
      gt_first = gt;
    }
    if (frame->stamp_end > gap_to + 0.5) {
      ++accepted_after_gap;
      EXPECT_TRUE(frame->updated);
      // Degeneracy report: the lot constrains every pose direction (eigenvalues ascending, all
      // far above the threshold).
      const auto& eig = frame->information_eigenvalues;
      for (int k = 1; k < 6; ++k) EXPECT_LE(eig(k - 1), eig(k));
      EXPECT_GT(eig(0), config.degeneracy_report.min_eigenvalue);
      EXPECT_FALSE(frame->degenerate);
      EXPECT_NEAR(frame->weakest_direction.norm(), 1.0, 1e-9);
      // Both relative to the first sweep (the estimate's world is the IMU's at that sweep).
      const Eigen::Vector3d d_est = (est_first.inverse() * frame->T_world_imu).translation();
      const Eigen::Vector3d d_gt = (gt_first.inverse() * gt).translation();
      max_err_after_gap = std::max(max_err_after_gap, (d_est - d_gt).norm());
    }
  }
  ASSERT_TRUE(replayed);
  const auto& c = odo->counters();
  std::printf("IMU gap: %zu sweeps refused (%zu IMU gaps, %zu out of range), %zu after it\n",
              refused, c.imu_gaps, out_of_range, accepted_after_gap);
  EXPECT_GE(refused, 2u);           // the sweeps ending in the gap, then the one across it
  EXPECT_EQ(c.imu_gaps, 1u);        // one propagation across the gap, then bridged
  EXPECT_EQ(out_of_range, 1u);
  EXPECT_EQ(c.sweeps_rejected, refused + 1);  // + the replayed sweep
  EXPECT_GT(accepted_after_gap, 30u);
  std::printf("largest position error after the gap %.3f m\n", max_err_after_gap);
  EXPECT_LT(max_err_after_gap, 0.5);
}

}  // namespace
