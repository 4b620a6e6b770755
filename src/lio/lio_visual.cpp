// LioOdometry's camera update (docs/vision.md §5): IMU propagation to the image's time, then the
// iterated photometric update (the paper's Eq. 2 in Eq. 3) on the same NavState filter as the
// LiDAR update, sequentially with it. New visual map points come from the last sweep's points
// (LiDAR depth), their normals from the LiDAR map.
#include <cmath>
#include <string>
#include <utility>

#include "lvi/imu/propagation.hpp"
#include "lvi/lidar/plane_fit.hpp"
#include "lvi/lio/lio_odometry.hpp"

namespace lvi {

Expected<vision::VisualFrame> LioOdometry::addImage(const GrayImage& image) {
  vision::VisualFrame frame;
  if (!config_.visual_update)
    return Status::FailedPrecondition(
        "LioOdometry::addImage: LioConfig::visual_update is off (set it and LioConfig::vision)");
  if (config_.mode != OdometryMode::kLio)
    return Status::FailedPrecondition("LioOdometry::addImage: the visual update needs the IMU (kLio)");
  if (!tracker_) {
    auto tracker = vision::VisualTracker::create(config_.vision);
    if (!tracker) return tracker.status().withContext("LioOdometry::addImage");
    tracker_.emplace(std::move(*tracker));
  }
  if (!initialized_ || !nav_filter_)
    return Status::FailedPrecondition(
        "LioOdometry::addImage: not initialised (the first LiDAR sweep initialises the state and "
        "the map)");
  const double t_img = image.stamp - config_.vision.time_offset;
  if (!std::isfinite(t_img))
    return Status::InvalidArgument("LioOdometry::addImage: the image stamp is not finite");
  if (t_img < state_time_)
    return Status::InvalidArgument("LioOdometry::addImage: image time " + std::to_string(t_img) +
                                   " s is before the state time " + std::to_string(state_time_) +
                                   " s (images must come in time order with the sweeps)");
  if (imu_.empty() || imu_.back().stamp < t_img - config_.imu.max_dt)
    return Status::FailedPrecondition(
        "LioOdometry::addImage: the IMU does not cover the image time " + std::to_string(t_img) +
        " s: add the IMU samples first");
  std::string reason;
  LVI_RETURN_IF_ERROR(tracker_->prepare(image, &reason).withContext("LioOdometry::addImage"));

  // ---- Propagation to the image's time.
  if (t_img > state_time_) {
    imu::NavState x = nav_filter_->state();
    auto P = nav_filter_->covariance();
    const auto samples = imuWindow(state_time_, t_img);
    LVI_RETURN_IF_ERROR(imu::propagateSamples(config_.imu, samples, state_time_, t_img, &x, &P)
                            .withContext("LioOdometry::addImage: IMU propagation"));
    LVI_RETURN_IF_ERROR(nav_filter_->reset(x, P));
    state_time_ = t_img;
  }
  frame.stamp = t_img;
  if (!reason.empty()) {
    frame.skip_reason = reason;
    frame.T_world_imu = pose();
    return frame;
  }

  // ---- The iterated photometric update, coarse to fine (the model moves down the levels).
  const SE3d T_pred = pose();
  frame.points_in_view = tracker_->selectPoints(T_pred);
  bool updated = false;
  const std::size_t min_points = config_.vision.min_points;
  if (static_cast<std::size_t>(frame.points_in_view) < min_points) {
    frame.skip_reason = "too few visual map points in view (" + std::to_string(frame.points_in_view) +
                        " < " + std::to_string(min_points) + ")";
  } else {
    IteratedKalmanFilterConfig fc = config_.filter;
    fc.max_iterations = config_.vision.max_iterations;
    IteratedKalmanFilter<imu::NavState> filter(nav_filter_->state(), nav_filter_->covariance(), fc);
    auto pose_of = [](const imu::NavState& x) {
      return SE3d(x.get<imu::tag::R_world_imu>(), x.get<imu::tag::p_world_imu>());
    };
    vision::VisualMeasurement<imu::NavState, decltype(pose_of)> model(
        *tracker_, pose_of, imu::NavState::offset<imu::tag::R_world_imu>(),
        imu::NavState::offset<imu::tag::p_world_imu>());
    auto report = filter.update(model);
    frame.points_used = model.lastPatchesUsed();
    if (!report) {
      ++counters_.updates_failed;
      frame.skip_reason = "visual update failed: " + report.status().message();
    } else if (static_cast<std::size_t>(model.lastPatchesUsed()) < min_points) {
      ++counters_.updates_skipped;
      frame.skip_reason = "too few patches matched at the finest level (" +
                          std::to_string(model.lastPatchesUsed()) + ")";
    } else if (!filter.state().minus(nav_filter_->state()).allFinite()) {
      ++counters_.updates_failed;
      frame.skip_reason = "visual update gave a non-finite state";
    } else {
      LVI_RETURN_IF_ERROR(nav_filter_->reset(filter.state(), filter.covariance()));
      updated = true;
      frame.converged = report->converged;
      frame.iterations = report->iterations;
    }
  }

  // ---- Bookkeeping and new points from the last sweep (LiDAR depth), normals from the map.
  PlaneFitConfig plane_cfg;
  plane_cfg.max_point_distance = 0.05;
  auto normal_of = [this, &plane_cfg](const Eigen::Vector3d& p, Eigen::Vector3d* n) {
    Eigen::Vector3d nb[5];
    double d2[5];
    const int k = map_.knn(p, 5, 0.5, nb, d2);
    Plane<double> plane;
    if (k < 5 || fitPlane<double>(nb, static_cast<std::size_t>(k), plane_cfg, &plane) != PlaneFitResult::kOk)
      return false;
    *n = plane.normal;
    return true;
  };
  tracker_->finishFrame(pose(), updated, points_world_, normal_of, &frame);
  frame.updated = updated;
  frame.T_world_imu = pose();
  return frame;
}

}  // namespace lvi
