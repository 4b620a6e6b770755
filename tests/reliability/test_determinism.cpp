// Determinism (issue #10): the same input in single-threaded mode gives a bit-identical
// trajectory. LioOdometry runs twice on one recorded simulator stream (and once more on a second
// simulator built from the same scenario): every pose, covariance and map size must match bit for
// bit, not just to a tolerance.
#include <cstring>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

struct Recording {
  std::shared_ptr<lvi::sim::Scenario> scenario;
  std::vector<lvi::sim::SimEvent> events;
};

Recording record(double duration) {
  lvi::sim::ScenarioOptions opt;
  opt.duration = duration;
  auto scenario = lvi::sim::makeScenario("parking", opt);
  EXPECT_TRUE(scenario.ok()) << scenario.status();
  Recording r;
  r.scenario = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  r.scenario->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(r.scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu || ev.type == lvi::sim::SimEvent::Type::kLidar) r.events.push_back(ev);
  }
  EXPECT_TRUE(sim->status().ok()) << sim->status();
  return r;
}

struct LioRun {
  std::vector<lvi::LioFrame> frames;
  std::size_t refused = 0;
};

LioRun runLio(const Recording& rec, lvi::OdometryMode mode) {
  lvi::LioConfig config;
  config.mode = mode;
  config.T_imu_lidar = rec.scenario->sensors.T_imu_lidar;
  config.imu.gravity_world = rec.scenario->sensors.imu.gravity_world;
  auto odo = lvi::LioOdometry::create(config);
  EXPECT_TRUE(odo.ok()) << odo.status();
  LioRun run;
  for (const auto& ev : rec.events) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      if (mode == lvi::OdometryMode::kLio) {
        EXPECT_TRUE(odo->addImu(ev.imu).ok());
      }
    } else {
      auto f = odo->addLidar(ev.cloud);
      if (f.ok()) {
        run.frames.push_back(*f);
      } else {
        ++run.refused;
      }
    }
  }
  return run;
}

template <typename Derived>
bool bitEqual(const Eigen::MatrixBase<Derived>& a, const Eigen::MatrixBase<Derived>& b) {
  using Scalar = typename Derived::Scalar;
  const Eigen::Matrix<Scalar, Derived::RowsAtCompileTime, Derived::ColsAtCompileTime> x = a, y = b;
  return std::memcmp(x.data(), y.data(), sizeof(Scalar) * static_cast<std::size_t>(x.size())) == 0;
}

void expectBitIdentical(const LioRun& a, const LioRun& b) {
  ASSERT_EQ(a.frames.size(), b.frames.size());
  EXPECT_EQ(a.refused, b.refused);
  for (std::size_t k = 0; k < a.frames.size(); ++k) {
    const lvi::LioFrame& x = a.frames[k];
    const lvi::LioFrame& y = b.frames[k];
    ASSERT_EQ(std::memcmp(&x.stamp_end, &y.stamp_end, sizeof(double)), 0) << "frame " << k;
    ASSERT_TRUE(bitEqual(x.T_world_imu.matrix(), y.T_world_imu.matrix())) << "pose differs at frame " << k;
    ASSERT_TRUE(bitEqual(x.pose_covariance, y.pose_covariance)) << "covariance differs at frame " << k;
    ASSERT_EQ(x.iterations, y.iterations) << k;
    ASSERT_EQ(x.map_points, y.map_points) << k;
    ASSERT_EQ(x.updated, y.updated) << k;
  }
}

TEST(Determinism, LioTwiceOnTheSameInputIsBitIdentical) {
  const Recording rec = record(6.0);
  const LioRun a = runLio(rec, lvi::OdometryMode::kLio);
  const LioRun b = runLio(rec, lvi::OdometryMode::kLio);
  ASSERT_GT(a.frames.size(), 40u);
  // The run must have done real work (the filter updated), or equality would prove nothing.
  std::size_t updated = 0;
  for (const auto& f : a.frames) updated += f.updated ? 1 : 0;
  EXPECT_GT(updated, a.frames.size() / 2);
  expectBitIdentical(a, b);
}

TEST(Determinism, LidarOnlyTwiceIsBitIdentical) {
  const Recording rec = record(3.0);
  expectBitIdentical(runLio(rec, lvi::OdometryMode::kLidarOnly), runLio(rec, lvi::OdometryMode::kLidarOnly));
}

TEST(Determinism, TheSimulatorRegeneratesTheSameStreamAndTrajectory) {
  const Recording r1 = record(3.0);
  const Recording r2 = record(3.0);
  ASSERT_EQ(r1.events.size(), r2.events.size());
  for (std::size_t i = 0; i < r1.events.size(); ++i) {
    const auto& a = r1.events[i];
    const auto& b = r2.events[i];
    ASSERT_EQ(a.type, b.type) << i;
    if (a.type == lvi::sim::SimEvent::Type::kImu) {
      ASSERT_EQ(a.imu.stamp, b.imu.stamp) << i;
      ASSERT_TRUE(bitEqual(a.imu.acc_imu, b.imu.acc_imu)) << i;
      ASSERT_TRUE(bitEqual(a.imu.gyro_imu, b.imu.gyro_imu)) << i;
    } else {
      ASSERT_EQ(a.cloud.points.size(), b.cloud.points.size()) << i;
      for (std::size_t k = 0; k < a.cloud.points.size(); ++k) {
        ASSERT_TRUE(bitEqual(a.cloud.points[k].p, b.cloud.points[k].p)) << i << " point " << k;
      }
    }
  }
  expectBitIdentical(runLio(r1, lvi::OdometryMode::kLio), runLio(r2, lvi::OdometryMode::kLio));
}

}  // namespace
