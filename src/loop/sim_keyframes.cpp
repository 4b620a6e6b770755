#include "lvi/loop/sim_keyframes.hpp"

#include <cmath>
#include <random>

#include "lvi/sim/random.hpp"

namespace lvi::loop {

Status SimKeyframeOptions::validate() const {
  if (!(spacing > 0.0)) return Status::InvalidArgument("SimKeyframeOptions: spacing must be > 0 [m]");
  if (!(sample_dt > 0.0)) return Status::InvalidArgument("SimKeyframeOptions: sample_dt must be > 0 [s]");
  if (!(odom_translation_noise >= 0.0) || !(odom_yaw_noise >= 0.0))
    return Status::InvalidArgument("SimKeyframeOptions: odometry noise must be >= 0");
  return Status::Ok();
}

Expected<SimKeyframeSource> SimKeyframeSource::create(std::shared_ptr<const sim::Scenario> scenario,
                                                      const SimKeyframeOptions& options) {
  LVI_RETURN_IF_ERROR(options.validate());
  if (!scenario || !scenario->world || !scenario->trajectory)
    return Status::InvalidArgument("SimKeyframeSource: scenario without world or trajectory");
  auto lidar = sim::LidarSimulator::create(scenario->sensors.lidar);
  if (!lidar.ok()) return lidar.status();
  SimKeyframeSource src(scenario, options, std::move(lidar).value());
  sim::Rng rng(sim::mixSeed(options.seed, 0x6f646f6d));  // portable normals
  double travelled = 0.0;
  Eigen::Vector3d last = scenario->T_world_lidar(scenario->t_start).translation();
  SE3d odom;
  SE3d last_gt;
  for (double t = scenario->t_start; t <= scenario->t_end; t += options.sample_dt) {
    const SE3d T = scenario->T_world_lidar(t);
    travelled += (T.translation() - last).norm();
    last = T.translation();
    if (!src.keyframes_.empty() && travelled < options.spacing) continue;
    travelled = 0.0;
    SimKeyframe k;
    k.id = src.keyframes_.size();
    k.t = t;
    k.T_world_lidar = T;
    if (src.keyframes_.empty()) {
      odom = T;
    } else {
      const SE3d inc = last_gt.inverse() * T;
      const double d = inc.translation().norm();
      Eigen::Vector3d dt;
      for (int a = 0; a < 3; ++a) dt[a] = rng.normal();  // fixed draw order
      const double dyaw = options.odom_yaw_noise * std::sqrt(d) * rng.normal();
      const SE3d noisy(inc.so3() * SO3d::exp(Eigen::Vector3d(0, 0, dyaw)),
                       inc.translation() + options.odom_translation_noise * d * dt);
      odom = odom * noisy;
    }
    k.T_world_lidar_odom = odom;
    last_gt = T;
    src.keyframes_.push_back(k);
    if (options.max_keyframes > 0 && src.keyframes_.size() >= options.max_keyframes) break;
  }
  return src;
}

PointCloud SimKeyframeSource::cloud(std::size_t i) const {
  const SimKeyframe& k = keyframes_.at(i);
  const SE3d T = k.T_world_lidar;
  auto pose = [T](double) { return T; };
  if (!options_.noise) return lidar_.simulate(*scenario_->world, pose, k.t, nullptr);
  std::mt19937_64 rng(sim::mixSeed(options_.seed, 0x6b66, i));
  PointCloud c = lidar_.simulate(*scenario_->world, pose, k.t, &rng);
  c.stamp = k.t;
  return c;
}

LoopKeyframe SimKeyframeSource::loopKeyframe(std::size_t i, const PointCloud* cloud) const {
  const SimKeyframe& k = keyframes_.at(i);
  LoopKeyframe f;
  f.id = k.id;
  f.stamp = k.t;
  f.T_world_lidar = k.T_world_lidar_odom;
  f.cloud = cloud;
  return f;
}

}  // namespace lvi::loop
