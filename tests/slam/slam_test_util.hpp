// Shared helpers of the facade tests: a short simulator run held in memory (so that several runs
// can be fed the same input in different orders), the facade config for it, and ground truth.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/eval/ate.hpp"
#include "lvi/lvi_slam.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace lvi_slam_test {

struct Event {
  bool is_imu = true;
  double time = 0.0;  // simulator order key (IMU clock for this scenario: offsets are 0 or applied)
  lvi::ImuSample imu;
  lvi::PointCloud cloud;
};

struct SimData {
  std::shared_ptr<lvi::sim::Scenario> scenario;
  std::vector<Event> events;
};

// `parking` cut to `duration` seconds, camera off; cached per (duration, t_start shift).
inline const SimData& simData(double duration, double start_shift = 0.0) {
  static std::map<std::pair<double, double>, SimData> cache;
  auto key = std::make_pair(duration, start_shift);
  auto it = cache.find(key);
  if (it != cache.end()) return it->second;
  SimData d;
  lvi::sim::ScenarioOptions opt;
  opt.duration = 0.0;
  auto scenario = lvi::sim::makeScenario("parking", opt);
  EXPECT_TRUE(scenario.ok()) << scenario.status();
  d.scenario = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  d.scenario->sensors.enable_camera = false;
  d.scenario->t_start += start_shift;
  d.scenario->t_end = std::min(d.scenario->t_end, d.scenario->t_start + duration);
  auto sim = lvi::sim::Simulator::create(d.scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    Event e;
    e.time = ev.time;
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      e.imu = ev.imu;
    } else if (ev.type == lvi::sim::SimEvent::Type::kLidar) {
      e.is_imu = false;
      e.cloud = ev.cloud;
    } else {
      continue;
    }
    d.events.push_back(std::move(e));
  }
  EXPECT_TRUE(sim->status().ok()) << sim->status();
  return cache.emplace(key, std::move(d)).first->second;
}

inline lvi::LviSlamConfig makeConfig(const lvi::sim::Scenario& s, lvi::OdometryMode mode, bool threaded) {
  lvi::LviSlamConfig c;
  c.lio.mode = mode;
  c.lio.T_imu_lidar = s.sensors.T_imu_lidar;
  c.lio.imu.gravity_world = s.sensors.imu.gravity_world;
  // t_imu_clock = t_sensor + offset: the simulator reports t_true + its own offset.
  c.sync.imu_time_offset = 0.0;
  c.sync.lidar_time_offset = s.sensors.imu.time_offset - s.sensors.lidar_time_offset;
  c.threaded = threaded;
  return c;
}

// Ground truth of IMU-clock stamps.
inline std::vector<lvi::SE3d> groundTruth(const lvi::sim::Scenario& s,
                                          const std::vector<lvi::io::StampedPose>& traj) {
  std::vector<lvi::SE3d> gt;
  for (const auto& p : traj) gt.push_back(s.T_world_imu(p.stamp - s.sensors.imu.time_offset));
  return gt;
}

inline double ateRmse(const lvi::sim::Scenario& s, const std::vector<lvi::io::StampedPose>& traj) {
  std::vector<lvi::SE3d> est;
  for (const auto& p : traj) est.push_back(p.T_world_body);
  auto ate = lvi::eval::computeAte(groundTruth(s, traj), est, lvi::eval::Alignment::kSE3);
  EXPECT_TRUE(ate.ok()) << ate.status();
  return ate ? ate->translation_m.rmse : std::numeric_limits<double>::infinity();
}

// Feeds the events in the given order (indices into data.events; empty: as generated).
inline void feed(lvi::LviSlam* slam, const SimData& data, const std::vector<std::size_t>& order = {}) {
  const std::size_t n = order.empty() ? data.events.size() : order.size();
  for (std::size_t k = 0; k < n; ++k) {
    const Event& e = data.events[order.empty() ? k : order[k]];
    const lvi::Status st = e.is_imu ? slam->addImu(e.imu) : slam->addLidar(e.cloud);
    EXPECT_TRUE(st.ok()) << st;
  }
}

// Max translation / rotation difference between two trajectories of equal length.
inline std::pair<double, double> maxDifference(const std::vector<lvi::io::StampedPose>& a,
                                               const std::vector<lvi::io::StampedPose>& b) {
  double dt = 0.0, dr = 0.0;
  EXPECT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i) {
    const lvi::SE3d d = a[i].T_world_body.inverse() * b[i].T_world_body;
    dt = std::max(dt, d.translation().norm());
    dr = std::max(dr, d.so3().log().norm());
  }
  return {dt, dr};
}

inline bool bitIdentical(const std::vector<lvi::io::StampedPose>& a, const std::vector<lvi::io::StampedPose>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].stamp != b[i].stamp) return false;
    if (a[i].T_world_body.matrix() != b[i].T_world_body.matrix()) return false;
  }
  return true;
}

}  // namespace lvi_slam_test
