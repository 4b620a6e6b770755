#include "lvi/lio/lio_odometry.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "lvi/imu/initialization.hpp"
#include "lvi/imu/propagation.hpp"
#include "lvi/lio/extrinsic_measurement.hpp"

namespace lvi {

namespace {

template <typename State>
SE3d poseOfNav(const State& x) {
  return SE3d(x.template get<imu::tag::R_world_imu>(), x.template get<imu::tag::p_world_imu>());
}

SE3d poseOfPose(const PoseState& x) {
  return SE3d(x.get<lio_tag::R_world_imu>(), x.get<lio_tag::p_world_imu>());
}

std::string num(double v) { return std::to_string(v); }

}  // namespace

Status LioConfig::validate() const {
  if (mode == OdometryMode::kLio) LVI_RETURN_IF_ERROR(imu.validate().withContext("LioConfig.imu"));
  if (!T_imu_lidar.isFinite()) return Status::InvalidArgument("LioConfig: T_imu_lidar is not finite");
  LVI_RETURN_IF_ERROR(preprocess.validate().withContext("LioConfig.preprocess"));
  LVI_RETURN_IF_ERROR(map.validate().withContext("LioConfig.map"));
  LVI_RETURN_IF_ERROR(scan_to_map.validate().withContext("LioConfig.scan_to_map"));
  LVI_RETURN_IF_ERROR(filter.validate(mode == OdometryMode::kLio
                                          ? (estimate_extrinsic ? imu::NavStateWithExtrinsics::kDoF
                                                                : imu::NavState::kDoF)
                                          : PoseState::kDoF)
                          .withContext("LioConfig.filter"));
  if (estimate_extrinsic) {
    if (mode != OdometryMode::kLio)
      return Status::InvalidArgument("LioConfig: estimate_extrinsic needs the IMU (mode kLio)");
    if (visual_update)
      return Status::InvalidArgument(
          "LioConfig: estimate_extrinsic is not supported with visual_update (yet)");
    const double e[] = {extrinsic_rotation_std, extrinsic_translation_std};
    for (double sd : e)
      if (!(sd > 0.0) || !std::isfinite(sd))
        return Status::InvalidArgument(
            "LioConfig: extrinsic_rotation_std [rad] / extrinsic_translation_std [m] must be finite "
            "and > 0");
    const double w[] = {extrinsic_rotation_walk, extrinsic_translation_walk};
    for (double sd : w)
      if (!(sd >= 0.0) || !std::isfinite(sd))
        return Status::InvalidArgument(
            "LioConfig: extrinsic_rotation_walk / extrinsic_translation_walk must be finite and >= 0");
  }
  if (!(map_prune_distance >= 0.0) || !std::isfinite(map_prune_distance))
    return Status::InvalidArgument("LioConfig: map_prune_distance must be finite and >= 0 [m]");
  if (!(map_insert_voxel >= 0.0))
    return Status::InvalidArgument("LioConfig: map_insert_voxel must be >= 0, got " + num(map_insert_voxel));
  if (!(init_window > 0.0))
    return Status::InvalidArgument("LioConfig: init_window must be > 0 s, got " + num(init_window));
  const double stds[] = {init_velocity_std, init_gyro_bias_std, init_acc_bias_std,
                         init_gravity_std,  init_attitude_std,  cv_rotation_std,
                         cv_position_std,   imu_gap_velocity_std};
  for (double s : stds)
    if (!(s > 0.0) || !std::isfinite(s))
      return Status::InvalidArgument("LioConfig: every initial/process standard deviation must be "
                                     "finite and > 0");
  if (degeneracy_report.enabled &&
      (!(degeneracy_report.min_eigenvalue >= 0.0) || !(degeneracy_report.min_relative_eigenvalue >= 0.0) ||
       !(degeneracy_report.min_relative_eigenvalue < 1.0)))
    return Status::InvalidArgument(
        "LioConfig: degeneracy_report thresholds must be >= 0 (the relative one < 1)");
  return Status::Ok();
}

LioOdometry::LioOdometry(const LioConfig& config, VoxelMap map)
    : config_(config), map_(std::move(map)), T_imu_lidar_(config.T_imu_lidar) {}

Expected<LioOdometry> LioOdometry::create(const LioConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  auto map = VoxelMap::create(config.map);
  if (!map) return map.status();
  return LioOdometry(config, std::move(*map));
}

Status LioOdometry::addImu(const ImuSample& sample) {
  if (!sample.isFinite()) {
    ++counters_.imu_rejected;
    return Status::InvalidArgument("LioOdometry::addImu: non-finite sample at t = " + num(sample.stamp));
  }
  if (!imu_.empty() && !(sample.stamp > imu_.back().stamp)) {
    ++counters_.imu_rejected;
    return Status::InvalidArgument("LioOdometry::addImu: stamp " + num(sample.stamp) +
                                   " s is not after the previous " + num(imu_.back().stamp) + " s");
  }
  imu_.push_back(sample);
  return Status::Ok();
}

SE3d LioOdometry::pose() const {
  if (nav_filter_) return poseOfNav(nav_filter_->state());
  if (pose_filter_) return poseOfPose(pose_filter_->state());
  return SE3d();
}

std::vector<ImuSample> LioOdometry::imuWindow(double t_from, double t_to) const {
  // The last sample at or before t_from (zero-order hold) through the first one after t_to.
  std::vector<ImuSample> out;
  std::size_t first = 0;
  for (std::size_t i = 0; i < imu_.size(); ++i)
    if (imu_[i].stamp <= t_from) first = i;
  for (std::size_t i = first; i < imu_.size(); ++i) {
    out.push_back(imu_[i]);
    if (imu_[i].stamp > t_to) break;
  }
  return out;
}

void LioOdometry::dropImuBefore(double t) {
  // Keep the last sample at or before t: it is the held measurement of the next interval.
  while (imu_.size() >= 2 && imu_[1].stamp <= t) imu_.pop_front();
}

namespace {

// Constant velocity over an IMU gap of dt [s], covariance inflated (random walk per second).
template <typename State>
void bridgeConstantVelocity(const LioConfig& config, double dt, State* x,
                            Eigen::Matrix<double, State::kDoF, State::kDoF>* P_out) {
  auto& P = *P_out;
  x->template get<imu::tag::p_world_imu>() += dt * x->template get<imu::tag::v_world_imu>();
  const int r = State::template offset<imu::tag::R_world_imu>();
  const int p = State::template offset<imu::tag::p_world_imu>();
  const int v = State::template offset<imu::tag::v_world_imu>();
  // p gains the velocity's uncertainty: P_pp += dt² P_vv + dt (P_pv + P_vp).
  const Eigen::Matrix3d Pvv = P.template block<3, 3>(v, v);
  const Eigen::Matrix3d Ppv = P.template block<3, 3>(p, v);
  P.template block<3, 3>(p, p) += dt * dt * Pvv + dt * (Ppv + Ppv.transpose());
  P.template block<3, 3>(p, v) += dt * Pvv;
  P.template block<3, 3>(v, p) += dt * Pvv;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  P.template block<3, 3>(r, r) += I * config.cv_rotation_std * config.cv_rotation_std * dt;
  P.template block<3, 3>(p, p) += I * config.cv_position_std * config.cv_position_std * dt;
  P.template block<3, 3>(v, v) += I * config.imu_gap_velocity_std * config.imu_gap_velocity_std * dt;
}

}  // namespace

void LioOdometry::bridgeImuGap(double t_end) {
  // Constant velocity over the gap, covariance inflated (random walk per second); the map and the
  // biases (and the extrinsic) are kept. The next sweep's LiDAR update corrects the pose.
  const double dt = t_end - state_time_;
  if (!(dt > 0.0)) return;
  if (ext_filter_) {
    imu::NavStateWithExtrinsics x = ext_filter_->state();
    auto P = ext_filter_->covariance();
    bridgeConstantVelocity(config_, dt, &x, &P);
    if (!ext_filter_->reset(x, P).ok() || !syncNavFromExtrinsic().ok()) return;
  } else {
    imu::NavState x = nav_filter_->state();
    auto P = nav_filter_->covariance();
    bridgeConstantVelocity(config_, dt, &x, &P);
    if (!nav_filter_->reset(x, P).ok()) return;
  }
  state_time_ = t_end;
  dropImuBefore(t_end);
}

Status LioOdometry::syncNavFromExtrinsic() {
  // NavStateWithExtrinsics = NavState + [R_imu_lidar, t_imu_lidar]: the first 17 DoF coincide.
  const imu::NavStateWithExtrinsics& xe = ext_filter_->state();
  imu::NavState x;
  x.get<imu::tag::R_world_imu>() = xe.get<imu::tag::R_world_imu>();
  x.get<imu::tag::p_world_imu>() = xe.get<imu::tag::p_world_imu>();
  x.get<imu::tag::v_world_imu>() = xe.get<imu::tag::v_world_imu>();
  x.get<imu::tag::bias_gyro>() = xe.get<imu::tag::bias_gyro>();
  x.get<imu::tag::bias_acc>() = xe.get<imu::tag::bias_acc>();
  x.get<imu::tag::gravity_dir>() = xe.get<imu::tag::gravity_dir>();
  constexpr int n = imu::NavState::kDoF;
  static_assert(imu::NavStateWithExtrinsics::offset<imu::tag::R_imu_lidar>() == n,
                "the extrinsic must follow the NavState components");
  T_imu_lidar_ = SE3d(xe.get<imu::tag::R_imu_lidar>(), xe.get<imu::tag::t_imu_lidar>());
  return nav_filter_->reset(x, ext_filter_->covariance().topLeftCorner<n, n>());
}

Status LioOdometry::initialiseLio(double t_end) {
  std::vector<ImuSample> window;
  for (const auto& s : imu_)
    if (s.stamp >= t_end - config_.init_window && s.stamp <= t_end) window.push_back(s);
  if (window.size() < 10)
    return Status::FailedPrecondition(
        "LioOdometry: initialisation needs at least 10 IMU samples in the " + num(config_.init_window) +
        " s before the first sweep's end, got " + std::to_string(window.size()));
  SO3d R_world_imu;
  Eigen::Vector3d b_g = Eigen::Vector3d::Zero(), b_a = Eigen::Vector3d::Zero();
  auto stat = imu::initializeStatic(window, 0, window.size() - 1, config_.imu);
  if (stat) {
    R_world_imu = stat->R_world_imu;
    b_g = stat->gyro_bias;
    b_a = stat->acc_bias;
  } else {
    // Not still: gravity from the averaged specific force (tilt error ≈ |Δv| / (|g| Δt)).
    Eigen::Vector3d f_mean = Eigen::Vector3d::Zero();
    for (const auto& s : window) f_mean += s.acc_imu;
    f_mean /= static_cast<double>(window.size());
    R_world_imu = imu::gravityAlignedRotation(-f_mean, config_.imu.gravity_world);
    log(config_.log, LogLevel::kWarning,
        "LioOdometry: the start is not still (" + stat.status().message() +
            "); gravity taken from the averaged specific force");
  }
  imu::NavState x;
  x.get<imu::tag::R_world_imu>() = R_world_imu;
  x.get<imu::tag::bias_gyro>() = b_g;
  x.get<imu::tag::bias_acc>() = b_a;
  x.get<imu::tag::gravity_dir>() = S2d(config_.imu.gravity_world);
  using Cov = IteratedKalmanFilter<imu::NavState>::Covariance;
  Cov P = Cov::Zero();
  auto seg = [&P](int off, int n, double sd) {
    P.block(off, off, n, n) = Eigen::MatrixXd::Identity(n, n) * sd * sd;
  };
  seg(imu::NavState::offset<imu::tag::R_world_imu>(), 3, config_.init_attitude_std);
  seg(imu::NavState::offset<imu::tag::p_world_imu>(), 3, 1e-3);
  seg(imu::NavState::offset<imu::tag::v_world_imu>(), 3, config_.init_velocity_std);
  seg(imu::NavState::offset<imu::tag::bias_gyro>(), 3, config_.init_gyro_bias_std);
  seg(imu::NavState::offset<imu::tag::bias_acc>(), 3, config_.init_acc_bias_std);
  seg(imu::NavState::offset<imu::tag::gravity_dir>(), 2, config_.init_gravity_std);
  auto filter = IteratedKalmanFilter<imu::NavState>::create(x, P, config_.filter);
  if (!filter) return filter.status();
  nav_filter_.emplace(std::move(*filter));
  if (config_.estimate_extrinsic) {
    // The same NavState prior, the extrinsic appended with its own prior (uncorrelated).
    imu::NavStateWithExtrinsics xe;
    xe.get<imu::tag::R_world_imu>() = x.get<imu::tag::R_world_imu>();
    xe.get<imu::tag::p_world_imu>() = x.get<imu::tag::p_world_imu>();
    xe.get<imu::tag::v_world_imu>() = x.get<imu::tag::v_world_imu>();
    xe.get<imu::tag::bias_gyro>() = x.get<imu::tag::bias_gyro>();
    xe.get<imu::tag::bias_acc>() = x.get<imu::tag::bias_acc>();
    xe.get<imu::tag::gravity_dir>() = x.get<imu::tag::gravity_dir>();
    xe.get<imu::tag::R_imu_lidar>() = config_.T_imu_lidar.so3();
    xe.get<imu::tag::t_imu_lidar>() = config_.T_imu_lidar.translation();
    using CovE = IteratedKalmanFilter<imu::NavStateWithExtrinsics>::Covariance;
    CovE Pe = CovE::Zero();
    Pe.topLeftCorner<imu::NavState::kDoF, imu::NavState::kDoF>() = P;
    const double sr = config_.extrinsic_rotation_std, st = config_.extrinsic_translation_std;
    imu::NavStateWithExtrinsics::block<imu::tag::R_imu_lidar>(Pe) = Eigen::Matrix3d::Identity() * sr * sr;
    imu::NavStateWithExtrinsics::block<imu::tag::t_imu_lidar>(Pe) = Eigen::Matrix3d::Identity() * st * st;
    auto fe = IteratedKalmanFilter<imu::NavStateWithExtrinsics>::create(xe, Pe, config_.filter);
    if (!fe) return fe.status();
    ext_filter_.emplace(std::move(*fe));
  }
  return Status::Ok();
}

Status LioOdometry::deskewAndCollect(const PointCloud& cloud, double t_end,
                                     const SE3d& T_world_imu_end,
                                     const std::optional<Eigen::Matrix<double, 6, 1>>& xi_sweep) {
  // Every point into the LiDAR frame at the sweep's end: p_end = T_lidar_imu · T_end_imu(t) ·
  // T_imu_lidar · p.
  const SE3d T_lidar_imu = T_imu_lidar_.inverse();
  points_lidar_end_.resize(cloud.size());
  if (!config_.deskew) {
    for (std::size_t i = 0; i < cloud.size(); ++i) points_lidar_end_[i] = cloud[i].p.cast<double>();
    return Status::Ok();
  }
  if (config_.mode == OdometryMode::kLio) {
    const double t_start = cloud.stamp;
    auto samples = imuWindow(t_start, t_end);
    const auto anchor = imu::anchorFromState(nav_filter_->state(), config_.imu.gravityMagnitude());
    (void)T_world_imu_end;
    auto traj = imu::ImuSweepTrajectory::fromEnd(samples, t_start, std::max(t_end, t_start + 1e-6),
                                                 anchor, config_.imu.max_dt);
    if (!traj) return traj.status().withContext("LioOdometry: deskew");
    // Points are not necessarily sorted by time: cache the interval of the previous point, and
    // its pose while the time repeats (points of one firing share it). Same values as
    // traj->T_end_imu(t) = T_end_world · poseInInterval(intervalIndex(t), t), bit for bit.
    const SE3d T_end_world = SE3d(anchor.R_world_imu, anchor.p_world_imu).inverse();
    const std::size_t num_intervals = traj->numIntervals();
    std::size_t k = 0;
    float t_cached = 0.0f;
    bool have_cached = false;
    SE3d T_end_imu_t;
    for (std::size_t i = 0; i < cloud.size(); ++i) {
      const float time = cloud[i].time;
      if (!have_cached || !(time == t_cached)) {
        const double t = t_start + time;
        const bool in_k = t >= traj->intervalStart(k) &&
                          (k + 1 >= num_intervals || t < traj->intervalStart(k + 1));
        if (!in_k) k = traj->intervalIndex(t);
        T_end_imu_t = T_end_world * traj->poseInInterval(k, t);
        t_cached = time;
        have_cached = true;
      }
      points_lidar_end_[i] = T_lidar_imu * (T_end_imu_t * (T_imu_lidar_ * cloud[i].p.cast<double>()));
    }
    last_sweep_motion_ = std::move(*traj);  // lastSweepMotion()
    return Status::Ok();
  }
  // kLidarOnly: constant velocity over the sweep, xi_sweep = Log(T_prev⁻¹ T_end) per second.
  if (!xi_sweep) {
    for (std::size_t i = 0; i < cloud.size(); ++i) points_lidar_end_[i] = cloud[i].p.cast<double>();
    return Status::Ok();
  }
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const double s = (cloud.stamp + cloud[i].time) - t_end;  // <= 0
    const SE3d T_end_imu_t = SE3d::exp(s * *xi_sweep);
    points_lidar_end_[i] = T_lidar_imu * (T_end_imu_t * (T_imu_lidar_ * cloud[i].p.cast<double>()));
  }
  return Status::Ok();
}

void LioOdometry::insertIntoMap(const SE3d& T_world_imu) {
  const SE3d T_world_lidar = T_world_imu * T_imu_lidar_;
  // Points further than map.max_distance from the sensor are not inserted: removeFar() would
  // drop their voxels at the next prune anyway (with the defaults, max_range 120 m < 150 m, none).
  const double max_sq = config_.map.max_distance * config_.map.max_distance;
  points_world_.resize(points_lidar_end_.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < points_lidar_end_.size(); ++i)
    if (points_lidar_end_[i].squaredNorm() <= max_sq) points_world_[n++] = T_world_lidar * points_lidar_end_[i];
  points_world_.resize(n);
  map_.insert(points_world_);
  const Eigen::Vector3d origin = T_world_lidar.translation();
  if (!((origin - last_prune_origin_).norm() < config_.map_prune_distance)) {
    map_.removeFar(origin);
    last_prune_origin_ = origin;
  }
}

Expected<LioFrame> LioOdometry::addLidar(const PointCloud& sweep) {
  LioFrame frame;
  if (!std::isfinite(sweep.stamp)) {
    ++counters_.sweeps_rejected;
    return Status::InvalidArgument("LioOdometry::addLidar: the sweep's stamp is not finite");
  }
  LVI_RETURN_IF_ERROR(
      preprocess(sweep, config_.preprocess, &filtered_, &frame.preprocess, &preprocess_ws_));
  if (filtered_.empty()) {
    ++counters_.sweeps_rejected;
    return Status::InvalidArgument(
        "LioOdometry::addLidar: no valid point left after preprocessing (input " +
        std::to_string(frame.preprocess.input) + ", non-finite " +
        std::to_string(frame.preprocess.non_finite) + ", out of range " +
        std::to_string(frame.preprocess.too_close + frame.preprocess.too_far) + ")");
  }
  const double t_end = filtered_.stamp + static_cast<double>(filtered_.maxTime());
  if (initialized_ && !(t_end > state_time_)) {
    ++counters_.sweeps_rejected;
    return Status::InvalidArgument("LioOdometry::addLidar: sweep end " + num(t_end) +
                                   " s is not after the current state time " + num(state_time_) + " s");
  }
  frame.stamp_end = t_end;

  // ---- Prediction to the sweep's end.
  std::optional<Eigen::Matrix<double, 6, 1>> xi_per_s;  // kLidarOnly constant velocity
  if (config_.mode == OdometryMode::kLio) {
    if (imu_.empty() || imu_.back().stamp < t_end - config_.imu.max_dt) {
      ++counters_.sweeps_rejected;
      return Status::FailedPrecondition(
          "LioOdometry::addLidar: the IMU does not cover the sweep's end (" + num(t_end) +
          " s; last IMU sample " + (imu_.empty() ? std::string("none") : num(imu_.back().stamp) + " s") +
          "): add the IMU samples first");
    }
    if (!initialized_) {
      LVI_RETURN_IF_ERROR(initialiseLio(t_end));
    } else if (ext_filter_) {
      imu::NavStateWithExtrinsics x = ext_filter_->state();
      auto P = ext_filter_->covariance();
      const auto samples = imuWindow(state_time_, t_end);
      const Status st = imu::propagateSamples(config_.imu, samples, state_time_, t_end, &x, &P);
      if (!st.ok()) {
        ++counters_.sweeps_rejected;
        if (st.code() == StatusCode::kOutOfRange) {
          ++counters_.imu_gaps;
          bridgeImuGap(t_end);
        }
        return st.withContext("LioOdometry::addLidar: IMU propagation");
      }
      // The extrinsic is constant under the IMU model; an optional random walk over the interval.
      const double dt = t_end - state_time_;
      const double wr = config_.extrinsic_rotation_walk, wt = config_.extrinsic_translation_walk;
      imu::NavStateWithExtrinsics::block<imu::tag::R_imu_lidar>(P) += Eigen::Matrix3d::Identity() * wr * wr * dt;
      imu::NavStateWithExtrinsics::block<imu::tag::t_imu_lidar>(P) += Eigen::Matrix3d::Identity() * wt * wt * dt;
      LVI_RETURN_IF_ERROR(ext_filter_->reset(x, P));
      LVI_RETURN_IF_ERROR(syncNavFromExtrinsic());
    } else {
      imu::NavState x = nav_filter_->state();
      auto P = nav_filter_->covariance();
      const auto samples = imuWindow(state_time_, t_end);
      const Status st = imu::propagateSamples(config_.imu, samples, state_time_, t_end, &x, &P);
      if (!st.ok()) {
        ++counters_.sweeps_rejected;
        if (st.code() == StatusCode::kOutOfRange) {
          // A gap in the IMU stream: refuse this sweep, carry the state over the gap.
          ++counters_.imu_gaps;
          bridgeImuGap(t_end);
        }
        return st.withContext("LioOdometry::addLidar: IMU propagation");
      }
      LVI_RETURN_IF_ERROR(nav_filter_->reset(x, P));
    }
  } else {
    if (!initialized_) {
      using Cov = IteratedKalmanFilter<PoseState>::Covariance;
      auto filter = IteratedKalmanFilter<PoseState>::create(PoseState(), Cov::Identity() * 1e-6,
                                                            config_.filter);
      if (!filter) return filter.status();
      pose_filter_.emplace(std::move(*filter));
    } else {
      const SE3d T_last = poseOfPose(pose_filter_->state());
      const double dt = t_end - state_time_;
      Eigen::Matrix<double, 6, 1> xi = Eigen::Matrix<double, 6, 1>::Zero();
      if (have_prev_ && state_time_ - t_prev_ > 1e-6)
        xi = (T_prev_.inverse() * T_last).log() / (state_time_ - t_prev_);
      xi_per_s = xi;
      const SE3d T_pred = T_last * SE3d::exp(xi * dt);
      PoseState x;
      x.get<lio_tag::R_world_imu>() = T_pred.so3();
      x.get<lio_tag::p_world_imu>() = T_pred.translation();
      auto P = pose_filter_->covariance();
      P.block<3, 3>(0, 0) += Eigen::Matrix3d::Identity() * config_.cv_rotation_std * config_.cv_rotation_std * dt;
      P.block<3, 3>(3, 3) += Eigen::Matrix3d::Identity() * config_.cv_position_std * config_.cv_position_std * dt;
      T_prev_ = T_last;
      t_prev_ = state_time_;
      have_prev_ = true;
      LVI_RETURN_IF_ERROR(pose_filter_->reset(x, P));
    }
  }

  // ---- Deskew with the predicted motion, then the iterated update.
  {
    const Status st = deskewAndCollect(filtered_, t_end, pose(), xi_per_s);
    if (!st.ok()) {
      ++counters_.sweeps_rejected;
      return st;
    }
  }
  if (!initialized_) {
    initialized_ = true;
    state_time_ = t_end;
    frame.initialising = true;
    insertIntoMap(pose());
    frame.T_world_imu = pose();
    frame.T_imu_lidar = T_imu_lidar_;
    if (ext_filter_)
      frame.extrinsic_std << Eigen::Vector3d::Constant(config_.extrinsic_rotation_std),
          Eigen::Vector3d::Constant(config_.extrinsic_translation_std);
    frame.map_points = map_.numPoints();
    dropImuBefore(t_end);
    return frame;
  }

  auto runUpdate = [&](auto& filter, auto pose_of, int rot_off, int pos_off) -> Status {
    using State = std::decay_t<decltype(filter.state())>;
    PointToPlaneMeasurement<State, decltype(pose_of)> model(map_, points_lidar_end_, config_.T_imu_lidar,
                                                            config_.scan_to_map, pose_of, rot_off, pos_off);
    const auto before = filter.state();
    const auto P_before = filter.covariance();
    auto report = filter.update(model);
    frame.association = model.stats();
    frame.associations = model.numAssociations();
    if (!report) {
      ++counters_.updates_failed;
      (void)filter.reset(before, P_before);
      return Status::Ok();  // keep the prediction; reported through counters and `updated`
    }
    if (static_cast<std::size_t>(report->num_residuals) < config_.min_matched_points) {
      ++counters_.updates_skipped;
      (void)filter.reset(before, P_before);
      return Status::Ok();
    }
    frame.updated = true;
    frame.converged = report->converged;
    frame.iterations = report->iterations;
    if (config_.degeneracy_report.enabled) {
      // The pose block [δθ; δp] of the measurement information at the last iterate.
      Eigen::Matrix<double, 6, 6> A;
      const int off[2] = {rot_off, pos_off};
      for (int bi = 0; bi < 2; ++bi)
        for (int bj = 0; bj < 2; ++bj)
          A.template block<3, 3>(3 * bi, 3 * bj) =
              report->measurement_information.template block<3, 3>(off[bi], off[bj]);
      const DegeneracyReport d = analyseDegeneracy(A, config_.degeneracy_report);
      if (d.analysed) {
        frame.information_eigenvalues = d.eigenvalues;
        frame.weakest_direction = d.eigenvectors.col(0);
        frame.degenerate_directions = d.num_degenerate;
        frame.degenerate = d.degenerate();
        if (frame.degenerate) ++counters_.degenerate_sweeps;
      }
    }
    const auto& P = filter.covariance();
    frame.pose_covariance.template block<3, 3>(0, 0) = P.template block<3, 3>(rot_off, rot_off);
    frame.pose_covariance.template block<3, 3>(0, 3) = P.template block<3, 3>(rot_off, pos_off);
    frame.pose_covariance.template block<3, 3>(3, 0) = P.template block<3, 3>(pos_off, rot_off);
    frame.pose_covariance.template block<3, 3>(3, 3) = P.template block<3, 3>(pos_off, pos_off);
    return Status::Ok();
  };
  if (!config_.lidar_update) {
    // VIO-only: no LiDAR update; the sweep only feeds the map below.
  } else if (ext_filter_) {
    LVI_RETURN_IF_ERROR(runExtrinsicUpdate(&frame));
  } else if (config_.mode == OdometryMode::kLio) {
    LVI_RETURN_IF_ERROR(runUpdate(*nav_filter_, [](const imu::NavState& x) { return poseOfNav(x); },
                                  imu::NavState::offset<imu::tag::R_world_imu>(),
                                  imu::NavState::offset<imu::tag::p_world_imu>()));
  } else {
    LVI_RETURN_IF_ERROR(runUpdate(*pose_filter_, [](const PoseState& x) { return poseOfPose(x); },
                                  PoseState::offset<lio_tag::R_world_imu>(),
                                  PoseState::offset<lio_tag::p_world_imu>()));
  }

  state_time_ = t_end;
  frame.T_world_imu = pose();
  frame.T_imu_lidar = T_imu_lidar_;
  if (ext_filter_) {
    using XE = imu::NavStateWithExtrinsics;
    const auto& P = ext_filter_->covariance();
    frame.extrinsic_std << XE::block<imu::tag::R_imu_lidar>(P).diagonal().cwiseSqrt(),
        XE::block<imu::tag::t_imu_lidar>(P).diagonal().cwiseSqrt();
  }
  // Re-deskew with the updated motion is not needed for insertion: the points are expressed at
  // the sweep's end, whose pose the update just corrected.
  if (config_.map_insert_voxel > 0.0) {
    PointCloud tmp;
    tmp.stamp = t_end;
    tmp.points.resize(points_lidar_end_.size());
    for (std::size_t i = 0; i < points_lidar_end_.size(); ++i) tmp.points[i].p = points_lidar_end_[i].cast<float>();
    PointCloud down;
    voxelDownsample(tmp, config_.map_insert_voxel, &down, &preprocess_ws_);
    points_lidar_end_.resize(down.size());
    for (std::size_t i = 0; i < down.size(); ++i) points_lidar_end_[i] = down[i].p.cast<double>();
  }
  insertIntoMap(frame.T_world_imu);
  frame.map_points = map_.numPoints();
  dropImuBefore(t_end);
  return frame;
}

Status LioOdometry::runExtrinsicUpdate(LioFrame* frame) {
  // The iterated update on the 23-DoF state: point-to-plane residuals with the extrinsic's
  // Jacobian (lvi/lio/extrinsic_measurement.hpp); same bookkeeping as the 17-DoF update.
  using XE = imu::NavStateWithExtrinsics;
  PointToPlaneExtrinsicMeasurement<XE> model(map_, points_lidar_end_, config_.scan_to_map);
  const XE before = ext_filter_->state();
  const auto P_before = ext_filter_->covariance();
  auto report = ext_filter_->update(model);
  frame->association = model.stats();
  frame->associations = model.numAssociations();
  if (!report || static_cast<std::size_t>(report->num_residuals) < config_.min_matched_points) {
    ++(report ? counters_.updates_skipped : counters_.updates_failed);
    (void)ext_filter_->reset(before, P_before);
    return syncNavFromExtrinsic();
  }
  frame->updated = true;
  frame->converged = report->converged;
  frame->iterations = report->iterations;
  constexpr int r = XE::offset<imu::tag::R_world_imu>();
  constexpr int p = XE::offset<imu::tag::p_world_imu>();
  static_assert(p == r + 3, "the pose block [δθ; δp] must be contiguous");
  if (config_.degeneracy_report.enabled) {
    const Eigen::Matrix<double, 6, 6> A = report->measurement_information.block<6, 6>(r, r);
    const DegeneracyReport d = analyseDegeneracy(A, config_.degeneracy_report);
    if (d.analysed) {
      frame->information_eigenvalues = d.eigenvalues;
      frame->weakest_direction = d.eigenvectors.col(0);
      frame->degenerate_directions = d.num_degenerate;
      frame->degenerate = d.degenerate();
      if (frame->degenerate) ++counters_.degenerate_sweeps;
    }
  }
  frame->pose_covariance = ext_filter_->covariance().block<6, 6>(r, r);
  return syncNavFromExtrinsic();
}

}  // namespace lvi
