// The LIO's memory bound (docs/lio.md, "Memory"): over a drive many times longer than the local
// map's radius, every map point stays within map.max_distance + map_prune_distance + half a voxel
// diagonal of the sensor, and the map's voxel and point counts stop growing once the ball is
// filled (campus, VLP-16, a 20 m map so that the fill takes 40 m of a 182 m drive).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

TEST(LioMapMemory, MapStopsGrowingOnceItsBallIsFilled) {
  lvi::sim::ScenarioOptions opt;
  opt.duration = 30.0;  // [s]
  opt.lidar = "vlp16";
  auto scenario = lvi::sim::makeScenario("campus", opt);
  ASSERT_TRUE(scenario.ok()) << scenario.status();
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  shared->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(shared);
  ASSERT_TRUE(sim.ok()) << sim.status();
  lvi::LioConfig config;
  config.T_imu_lidar = shared->sensors.T_imu_lidar;
  config.imu.gravity_world = shared->sensors.imu.gravity_world;
  config.preprocess.voxel_size = 0.5;  // cheaper sweeps
  config.map.max_distance = 20.0;      // [m]
  auto odo = lvi::LioOdometry::create(config);
  ASSERT_TRUE(odo.ok()) << odo.status();
  const double R = config.map.max_distance;
  const double bound = R + config.map_prune_distance + 0.5 * std::sqrt(3.0) * config.map.voxel_size;

  struct Sample {
    double distance;  // [m] driven (ground truth)
    std::size_t voxels, points;
  };
  std::vector<Sample> samples;
  double distance = 0.0, worst_excess = -1e9;
  Eigen::Vector3d prev = Eigen::Vector3d::Zero();
  std::size_t sweeps = 0;
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      ASSERT_TRUE(odo->addImu(ev.imu).ok());
      continue;
    }
    if (ev.type != lvi::sim::SimEvent::Type::kLidar) continue;
    auto frame = odo->addLidar(ev.cloud);
    ASSERT_TRUE(frame.ok()) << frame.status();
    const Eigen::Vector3d p = shared->T_world_imu(frame->stamp_end).translation();
    if (sweeps > 0) distance += (p - prev).norm();
    prev = p;
    samples.push_back({distance, odo->map().numVoxels(), odo->map().numPoints()});
    EXPECT_EQ(frame->map_points, odo->map().numPoints());
    if (sweeps % 10 == 0) {
      // Every stored point within the bound of the sensor (estimate frame).
      const Eigen::Vector3d origin = (odo->pose() * odo->extrinsic()).translation();
      for (const auto& q : odo->map().points()) worst_excess = std::max(worst_excess, (q - origin).norm() - bound);
    }
    ++sweeps;
  }
  ASSERT_TRUE(sim->status().ok()) << sim->status();
  ASSERT_GT(distance, 6.0 * R) << "the drive must be several map radii long";
  EXPECT_LE(worst_excess, 0.0) << "a map point lies " << worst_excess << " m beyond the bound";

  // After the fill (2R driven): the largest count over the second half of the rest is no larger
  // than over its first half, up to the scene's variation (without eviction, max_distance 1000 m,
  // the same drive's map grows with the distance: 1.08 M points at 148 m, docs/lio.md).
  std::vector<Sample> filled;
  for (const auto& s : samples)
    if (s.distance >= 2.0 * R) filled.push_back(s);
  ASSERT_GT(filled.size(), 50u);
  const std::size_t mid = filled.size() / 2;
  std::size_t vox1 = 0, vox2 = 0, pts1 = 0, pts2 = 0;
  for (std::size_t i = 0; i < filled.size(); ++i) {
    (i < mid ? vox1 : vox2) = std::max(i < mid ? vox1 : vox2, filled[i].voxels);
    (i < mid ? pts1 : pts2) = std::max(i < mid ? pts1 : pts2, filled[i].points);
  }
  std::printf("campus %.0f m, %zu sweeps, map radius %.0f m: max voxels %zu then %zu, max points %zu then "
              "%zu (first vs second half after %.0f m)\n",
              distance, sweeps, R, vox1, vox2, pts1, pts2, 2.0 * R);
  EXPECT_LE(static_cast<double>(vox2), 1.3 * static_cast<double>(vox1));
  EXPECT_LE(static_cast<double>(pts2), 1.3 * static_cast<double>(pts1));
  EXPECT_GT(vox2, 0u);
}

}  // namespace
