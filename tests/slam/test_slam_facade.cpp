// LviSlam end to end on a short `parking` run (inline mode): accuracy against ground truth,
// determinism, reordering within the window, late and bad input, configuration errors.
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "slam_test_util.hpp"

namespace {

using lvi_slam_test::simData;

constexpr double kDuration = 8.0;  // [s] of `parking`

std::vector<lvi::io::StampedPose> runInline(const lvi::LviSlamConfig& config,
                                            const std::vector<std::size_t>& order = {},
                                            lvi::SlamCounters* counters = nullptr) {
  const auto& data = simData(kDuration);
  auto slam = lvi::LviSlam::create(config);
  EXPECT_TRUE(slam.ok()) << slam.status();
  lvi_slam_test::feed(slam->get(), data, order);
  EXPECT_TRUE((*slam)->flush().ok());
  if (counters) *counters = (*slam)->counters();
  return (*slam)->trajectory();
}

TEST(LviSlamConfig, ValidateNamesWhatIsWrong) {
  lvi::LviSlamConfig good;
  EXPECT_TRUE(good.validate().ok()) << good.validate();
  auto expectBad = [](lvi::LviSlamConfig c, const std::string& what) {
    const lvi::Status st = c.validate();
    EXPECT_EQ(st.code(), lvi::StatusCode::kInvalidArgument) << what;
    EXPECT_NE(st.message().find(what), std::string::npos) << st;
    EXPECT_FALSE(lvi::LviSlam::create(c).ok());
  };
  lvi::LviSlamConfig c = good;
  c.sync.reorder_window = -0.1;
  expectBad(c, "reorder_window");
  c = good;
  c.sync.lidar_time_offset = std::numeric_limits<double>::quiet_NaN();
  expectBad(c, "offsets");
  c = good;
  c.keyframes.distance = 0.0;
  expectBad(c, "distance");
  c = good;
  c.keyframes.angle = -1.0;
  expectBad(c, "angle");
  c = good;
  c.health.lost_after = 0.1;  // < degraded_after
  expectBad(c, "lost_after");
  c = good;
  c.enable_lidar_update = false;
  expectBad(c, "enable_lidar_update");
  c = good;
  c.loop.query.max_candidates = 0;
  expectBad(c, "max_candidates");
  c = good;
  c.lio.init_window = -1.0;
  expectBad(c, "init_window");
  c = good;
  c.min_odometry_sigma_pos = 0.0;
  expectBad(c, "min_odometry_sigma");
}

TEST(LviSlam, ParkingInlineTracksGroundTruth) {
  const auto& data = simData(kDuration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, false);
  std::vector<lvi::SlamState> states;
  lvi::LviSlamCallbacks cb;
  std::size_t frames = 0, kf_events = 0;
  cb.on_state = [&](const lvi::SlamState& s) { states.push_back(s); };
  cb.on_frame = [&](const lvi::FrameInfo&) { ++frames; };
  cb.on_keyframe = [&](const lvi::KeyframeInfo&) { ++kf_events; };
  auto slam = lvi::LviSlam::create(config, nullptr, cb);
  ASSERT_TRUE(slam.ok()) << slam.status();
  lvi_slam_test::feed(slam->get(), data);
  ASSERT_TRUE((*slam)->flush().ok());
  const auto traj = (*slam)->trajectory();
  const auto counters = (*slam)->counters();
  ASSERT_GT(traj.size(), 60u);
  EXPECT_EQ(traj.size(), counters.sweeps);
  EXPECT_EQ(frames, counters.sweeps);
  EXPECT_EQ(counters.lidar.rejected, 0u);
  EXPECT_EQ(counters.imu.late + counters.lidar.late, 0u);
  EXPECT_GT(counters.keyframes, 3u);
  EXPECT_EQ(kf_events, counters.keyframes);
  EXPECT_EQ((*slam)->keyframes().size(), counters.keyframes);
  // Bound: LioOdometry alone reaches < 0.15 m on 12 s of parking (tests/lio); the facade's
  // trajectory is the front end's without loops. Measured 0.1227 m with the 0.3 m sweep grid and
  // 0.1526 m with the 0.5 m grid that is the default since session 3 (docs/lio.md, "Speed": it
  // is faster and better on campus, slightly worse on this small lot), hence 0.2 m.
  const double ate = lvi_slam_test::ateRmse(*data.scenario, traj);
  std::printf("parking %.0f s through LviSlam: ATE %.4f m, %zu sweeps, %zu keyframes\n", kDuration,
              ate, traj.size(), counters.keyframes);
  EXPECT_LT(ate, 0.2);
  // IMU-rate output: one state per processed IMU sample and sweep, finite, stamps not decreasing.
  ASSERT_GT(states.size(), counters.imu.processed);
  for (std::size_t i = 1; i < states.size(); ++i) EXPECT_GE(states[i].stamp, states[i - 1].stamp);
  const auto s = (*slam)->currentState();
  EXPECT_EQ(s.health, lvi::Health::kOk);
  EXPECT_TRUE(s.T_world_imu.isFinite());
  EXPECT_TRUE(s.pose_covariance.allFinite());
  // The IMU-propagated state at the end agrees with ground truth (the last IMU sample).
  const lvi::SE3d gt = data.scenario->T_world_imu(s.stamp - data.scenario->sensors.imu.time_offset);
  const lvi::SE3d gt0 = data.scenario->T_world_imu(traj.front().stamp - data.scenario->sensors.imu.time_offset);
  const lvi::SE3d est_rel = traj.front().T_world_body.inverse() * s.T_world_imu;
  const lvi::SE3d gt_rel = gt0.inverse() * gt;
  EXPECT_LT((est_rel.translation() - gt_rel.translation()).norm(), 0.5);
  // Global map: voxel-downsampled keyframe clouds in world.
  auto map = (*slam)->globalMap(0.5);
  ASSERT_TRUE(map.ok());
  EXPECT_GT(map->size(), 1000u);
  auto map_fine = (*slam)->globalMap(0.1);
  ASSERT_TRUE(map_fine.ok());
  EXPECT_GT(map_fine->size(), map->size());
  EXPECT_FALSE((*slam)->globalMap(-1.0).ok());
}

TEST(LviSlam, LidarOnlyModeRuns) {
  const auto& data = simData(kDuration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLidarOnly, false);
  lvi::SlamCounters c;
  const auto traj = runInline(config, {}, &c);
  ASSERT_GT(traj.size(), 60u);
  EXPECT_EQ(c.imu.disabled, c.imu.received);  // IMU unused in kLidarOnly
  const double ate = lvi_slam_test::ateRmse(*data.scenario, traj);
  std::printf("parking %.0f s LiDAR-only: ATE %.4f m\n", kDuration, ate);
  EXPECT_LT(ate, 1.0);
}

TEST(LviSlam, InlineRunTwiceIsBitIdentical) {
  const auto& data = simData(kDuration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, false);
  const auto a = runInline(config);
  const auto b = runInline(config);
  ASSERT_FALSE(a.empty());
  EXPECT_TRUE(lvi_slam_test::bitIdentical(a, b));
}

TEST(LviSlam, ShuffledWithinTheWindowGivesTheSortedResult) {
  const auto& data = simData(kDuration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, false);
  config.sync.reorder_window = 0.1;
  const auto sorted = runInline(config);
  // Each measurement arrives up to 0.05 s (< window / 2... < window) after its time: sort by
  // time + U(0, 0.05). Every measurement still arrives before the horizon passes it.
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> delay(0.0, 0.05);
  std::vector<std::pair<double, std::size_t>> arrival;
  for (std::size_t i = 0; i < data.events.size(); ++i) arrival.emplace_back(data.events[i].time + delay(rng), i);
  std::sort(arrival.begin(), arrival.end());
  std::vector<std::size_t> order;
  std::size_t displaced = 0;
  for (std::size_t k = 0; k < arrival.size(); ++k) {
    order.push_back(arrival[k].second);
    displaced += arrival[k].second != k;
  }
  ASSERT_GT(displaced, data.events.size() / 4);  // really shuffled
  lvi::SlamCounters c;
  const auto shuffled = runInline(config, order, &c);
  EXPECT_EQ(c.imu.late + c.lidar.late, 0u);
  EXPECT_EQ(c.imu.rejected + c.lidar.rejected, 0u);
  EXPECT_TRUE(lvi_slam_test::bitIdentical(sorted, shuffled));
  // Without a window the same shuffle loses input (late) — the window is what saves it.
  config.sync.reorder_window = 0.0;
  lvi::SlamCounters c0;
  auto slam = lvi::LviSlam::create(config);
  ASSERT_TRUE(slam.ok());
  std::size_t refused = 0;
  for (std::size_t i : order) {
    const auto& e = data.events[i];
    const lvi::Status st = e.is_imu ? (*slam)->addImu(e.imu) : (*slam)->addLidar(e.cloud);
    if (!st.ok()) {
      EXPECT_EQ(st.code(), lvi::StatusCode::kOutOfRange);
      ++refused;
    }
  }
  c0 = (*slam)->counters();
  EXPECT_GT(refused, 0u);
  EXPECT_EQ(c0.imu.late + c0.lidar.late, refused);
}

TEST(LviSlam, LateInputIsDroppedCountedAndHarmless) {
  const auto& data = simData(kDuration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, false);
  config.sync.reorder_window = 0.05;
  const auto clean = runInline(config);
  auto slam = lvi::LviSlam::create(config);
  ASSERT_TRUE(slam.ok());
  std::size_t late_imu = 0, late_lidar = 0;
  const lvi::PointCloud* first_cloud = nullptr;
  for (std::size_t i = 0; i < data.events.size(); ++i) {
    const auto& e = data.events[i];
    const lvi::Status st = e.is_imu ? (*slam)->addImu(e.imu) : (*slam)->addLidar(e.cloud);
    ASSERT_TRUE(st.ok()) << st;
    if (!e.is_imu && !first_cloud) first_cloud = &e.cloud;
    if (i % 200 == 199) {
      // A stale IMU sample 1 s old, and the first sweep again (seconds old).
      lvi::ImuSample old = e.is_imu ? e.imu : data.events[i - 1].imu;
      old.stamp -= 1.0;
      const lvi::Status s1 = (*slam)->addImu(old);
      EXPECT_EQ(s1.code(), lvi::StatusCode::kOutOfRange) << s1;
      ++late_imu;
      if (first_cloud && e.time > 2.0) {
        const lvi::Status s2 = (*slam)->addLidar(*first_cloud);
        EXPECT_EQ(s2.code(), lvi::StatusCode::kOutOfRange) << s2;
        ++late_lidar;
      }
    }
  }
  ASSERT_TRUE((*slam)->flush().ok());
  const auto c = (*slam)->counters();
  EXPECT_GT(late_lidar, 0u);
  EXPECT_EQ(c.imu.late, late_imu);
  EXPECT_EQ(c.lidar.late, late_lidar);
  EXPECT_TRUE(lvi_slam_test::bitIdentical(clean, (*slam)->trajectory()));
  // After flush(), input older than the newest released is late.
  lvi::ImuSample s = data.events.back().is_imu ? data.events.back().imu : data.events[data.events.size() - 2].imu;
  s.stamp -= 0.01;
  EXPECT_EQ((*slam)->addImu(s).code(), lvi::StatusCode::kOutOfRange);
}

TEST(LviSlam, BadInputGivesStatusAndCounterAndAFiniteState) {
  const auto& data = simData(kDuration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, false);
  config.sync.reorder_window = 0.05;
  auto slam = lvi::LviSlam::create(config);
  ASSERT_TRUE(slam.ok());
  std::size_t nan_imu = 0, empty = 0, dup = 0, nan_cloud = 0, jump = 0;
  for (std::size_t i = 0; i < data.events.size(); ++i) {
    const auto& e = data.events[i];
    ASSERT_TRUE((e.is_imu ? (*slam)->addImu(e.imu) : (*slam)->addLidar(e.cloud)).ok());
    if (i % 97 == 50 && e.is_imu) {
      lvi::ImuSample bad = e.imu;
      bad.acc_imu.y() = std::numeric_limits<double>::quiet_NaN();
      EXPECT_EQ((*slam)->addImu(bad).code(), lvi::StatusCode::kInvalidArgument);
      ++nan_imu;
      // Same stamp again: within the window, so buffered, then refused by the front end.
      EXPECT_TRUE((*slam)->addImu(e.imu).ok());
      ++dup;
    }
    if (i % 301 == 100) {
      lvi::PointCloud none;
      none.stamp = e.time;
      EXPECT_EQ((*slam)->addLidar(none).code(), lvi::StatusCode::kInvalidArgument);
      ++empty;
      // All-NaN sweep: accepted into the buffer, refused by the front end (nothing left).
      lvi::PointCloud nan;
      nan.stamp = e.time;
      lvi::LidarPoint p;
      p.p = Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
      nan.points.assign(50, p);
      EXPECT_TRUE((*slam)->addLidar(nan).ok());
      ++nan_cloud;
      // A clock jump far ahead.
      lvi::ImuSample future = data.events[i].imu;
      future.stamp = e.time + 1000.0;
      EXPECT_EQ((*slam)->addImu(future).code(), lvi::StatusCode::kInvalidArgument);
      ++jump;
    }
  }
  ASSERT_TRUE((*slam)->flush().ok());
  const auto c = (*slam)->counters();
  EXPECT_EQ(c.imu.invalid, nan_imu + jump);
  EXPECT_EQ(c.imu.rejected, dup);
  EXPECT_EQ(c.lidar.invalid, empty);
  EXPECT_EQ(c.lidar.rejected, nan_cloud);
  const auto s = (*slam)->currentState();
  EXPECT_TRUE(s.T_world_imu.isFinite());
  EXPECT_TRUE(s.v_world.allFinite());
  EXPECT_TRUE(s.pose_covariance.allFinite());
  EXPECT_EQ(s.health, lvi::Health::kOk);
  EXPECT_LT(lvi_slam_test::ateRmse(*data.scenario, (*slam)->trajectory()), 0.2);  // as above
}

TEST(LviSlam, HealthDegradesWithoutLidarAndImagesAreCountedAsDisabled) {
  const auto& data = simData(kDuration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, false);
  config.health.degraded_after = 0.5;
  config.health.lost_after = 3.0;
  auto slam = lvi::LviSlam::create(config);
  ASSERT_TRUE(slam.ok());
  std::vector<lvi::Health> seen;
  bool saw_initialising = false;
  for (const auto& e : data.events) {
    if (e.is_imu) {
      ASSERT_TRUE((*slam)->addImu(e.imu).ok());
    } else if (e.time < 3.0 || e.time > 4.5) {  // LiDAR blackout 3.0–4.5 s
      ASSERT_TRUE((*slam)->addLidar(e.cloud).ok());
    }
    const auto s = (*slam)->currentState();
    if (s.health == lvi::Health::kInitialising) saw_initialising = true;
    if (seen.empty() || seen.back() != s.health) seen.push_back(s.health);
    EXPECT_TRUE(s.T_world_imu.isFinite());
  }
  EXPECT_TRUE(saw_initialising);
  // initialising → ok → degraded (blackout) → ok (LiDAR back).
  const std::vector<lvi::Health> expected = {lvi::Health::kInitialising, lvi::Health::kOk,
                                             lvi::Health::kDegraded, lvi::Health::kOk};
  EXPECT_EQ(seen, expected);
  lvi::GrayImage img(8, 6);
  img.stamp = data.events.back().time;
  EXPECT_TRUE((*slam)->addImage(img).ok());
  lvi::GrayImage broken(8, 6);
  broken.data.resize(3);
  EXPECT_EQ((*slam)->addImage(broken).code(), lvi::StatusCode::kInvalidArgument);
  ASSERT_TRUE((*slam)->flush().ok());
  EXPECT_EQ((*slam)->counters().image.disabled, 1u);
  EXPECT_EQ((*slam)->counters().image.invalid, 1u);
  (*slam)->shutdown();
  EXPECT_EQ((*slam)->addImu(data.events.back().imu).code(), lvi::StatusCode::kFailedPrecondition);
}

}  // namespace
