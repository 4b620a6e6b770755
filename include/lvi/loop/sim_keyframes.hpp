// Keyframes with ground truth from a simulator scenario, for evaluating loop detectors (target
// lvi::loop_sim, which links lvi::sim).
//
// A keyframe is taken every `spacing` metres of LiDAR travel along the scenario's trajectory
// (sampled every `sample_dt`). Its cloud is a sweep cast from the keyframe's ground-truth pose
// held still (a deskewed sweep), with the sensor's noise drawn from a generator seeded by
// (seed, keyframe index) — so cloud(i) can be regenerated on demand, identically, and the
// whole run is never held in memory.
//
// Odometry poses: the ground-truth increments between keyframes corrupted by a random walk
// (relative translation noise σ_t · d on each axis, yaw noise σ_ψ · √d, d the increment's length),
// so the distance-based detector sees drift the way it would behind a real odometry.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/loop/loop_detector.hpp"
#include "lvi/sim/lidar_model.hpp"
#include "lvi/sim/scenario.hpp"

namespace lvi::loop {

struct SimKeyframeOptions {
  double spacing = 2.0;                  // [m] of LiDAR travel between keyframes
  double sample_dt = 0.05;               // [s] trajectory sampling for the travel distance
  bool noise = true;                     // sensor range noise (the model's); false: noise free
  double odom_translation_noise = 0.01;  // σ_t [m per m of increment]
  double odom_yaw_noise = 0.002;         // σ_ψ [rad per √m]
  std::uint64_t seed = 7;
  std::size_t max_keyframes = 0;         // 0: all
  Status validate() const;
};

struct SimKeyframe {
  KeyframeId id = 0;              // = index
  double t = 0.0;                 // [s] true time
  SE3d T_world_lidar;             // ground truth
  SE3d T_world_lidar_odom;        // drifting odometry
};

class SimKeyframeSource {
 public:
  static Expected<SimKeyframeSource> create(std::shared_ptr<const sim::Scenario> scenario,
                                            const SimKeyframeOptions& options = {});
  const std::vector<SimKeyframe>& keyframes() const { return keyframes_; }
  std::size_t size() const { return keyframes_.size(); }
  // The LiDAR-frame cloud of keyframe i (deterministic).
  PointCloud cloud(std::size_t i) const;
  // LoopKeyframe view (cloud pointer left null; odometry pose).
  LoopKeyframe loopKeyframe(std::size_t i, const PointCloud* cloud) const;
  const sim::Scenario& scenario() const { return *scenario_; }

 private:
  SimKeyframeSource(std::shared_ptr<const sim::Scenario> s, SimKeyframeOptions o, sim::LidarSimulator l)
      : scenario_(std::move(s)), options_(o), lidar_(std::move(l)) {}
  std::shared_ptr<const sim::Scenario> scenario_;
  SimKeyframeOptions options_;
  sim::LidarSimulator lidar_;
  std::vector<SimKeyframe> keyframes_;
};

}  // namespace lvi::loop
