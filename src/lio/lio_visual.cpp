// LioOdometry's camera update (docs/vision.md §5): IMU propagation to the image's time, then the
// iterated photometric update (the paper's Eq. 2 in Eq. 3) on the same NavState filter as the
// LiDAR update, sequentially with it. New visual map points come from the last sweep's points
// (LiDAR depth), their normals from the LiDAR map.
#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "lvi/imu/propagation.hpp"
#include "lvi/lidar/plane_fit.hpp"
#include "lvi/lio/lio_odometry.hpp"

namespace lvi {

namespace {

// The calibration in use (and its σ where estimated) into the frame.
void reportCalibration(const vision::VisualUpdateConfig& vc, const vision::VisualTracker& tracker,
                       vision::VisualFrame* frame) {
  const vision::CameraCalibrationEstimate& cal = tracker.calibration();
  frame->T_imu_cam = tracker.extrinsic();
  frame->time_offset = vc.time_offset - cal.t_d;
  frame->calibration_std.setZero();
  const Eigen::Matrix<double, 7, 1> sd = cal.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
  if (vc.estimate_extrinsic) frame->calibration_std.head<6>() = sd.head<6>();
  if (vc.estimate_time_offset) frame->calibration_std(6) = sd(6);
}

// The outcome of an iterated camera update (both branches): true when it must not be taken (the
// update failed, too few patches at the finest level, or a non-finite state), with the counter
// bumped and frame->skip_reason set. finite() is only evaluated when the first two checks pass.
template <typename Report, typename FiniteFn>
bool rejectUpdate(const Expected<Report>& report, int patches_used, std::size_t min_points,
                  const FiniteFn& finite, LioCounters* counters, vision::VisualFrame* frame) {
  if (!report) {
    ++counters->updates_failed;
    frame->skip_reason = "visual update failed: " + report.status().message();
    return true;
  }
  if (static_cast<std::size_t>(patches_used) < min_points) {
    ++counters->updates_skipped;
    frame->skip_reason = "too few patches matched at the finest level (" + std::to_string(patches_used) + ")";
    return true;
  }
  if (!finite()) {
    ++counters->updates_failed;
    frame->skip_reason = "visual update gave a non-finite state";
    return true;
  }
  return false;
}

}  // namespace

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
  // Online calibration (docs/vision.md §8): the state goes to the image time with the current t_d.
  const bool calibrate = config_.vision.estimateCalibration();
  const double t_d_prop = calibrate ? tracker_->calibration().t_d : 0.0;
  const double t_img = calibrate ? image.stamp - config_.vision.time_offset + t_d_prop
                                 : image.stamp - config_.vision.time_offset;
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
  if (calibrate) {
    reportCalibration(config_.vision, *tracker_, &frame);
  } else {
    frame.T_imu_cam = config_.vision.T_imu_cam;
    frame.time_offset = config_.vision.time_offset;
  }
  if (!reason.empty()) {
    frame.skip_reason = reason;
    frame.T_world_imu = pose();
    return frame;
  }

  // ---- The iterated photometric update, coarse to fine (the model moves down the levels).
  const SE3d T_pred = pose();
  frame.points_in_view = tracker_->selectPoints(T_pred);
  SE3d T_capture = T_pred;  // calibrate: the IMU pose at the capture time (t_img + Δ)
  // calibrate: ω at the image, the IMU sample at or before t_img, bias-corrected (an input of Eq.
  // V6), and v at the capture time (both go with the new patches' anchors, Eq. V7).
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_capture = nav_filter_->state().get<imu::tag::v_world_imu>();
  if (calibrate) {
    omega = imu_.empty() ? Eigen::Vector3d::Zero() : imu_.front().gyro_imu;
    for (auto it = imu_.rbegin(); it != imu_.rend(); ++it)
      if (it->stamp <= t_img) {
        omega = it->gyro_imu;
        break;
      }
    omega -= nav_filter_->state().get<imu::tag::bias_gyro>();
  }
  bool updated = false;
  const std::size_t min_points = config_.vision.min_points;
  if (static_cast<std::size_t>(frame.points_in_view) < min_points) {
    frame.skip_reason = "too few visual map points in view (" + std::to_string(frame.points_in_view) +
                        " < " + std::to_string(min_points) + ")";
  } else if (calibrate) {
    // NavStateWithCamera: the NavState and the calibration, uncorrelated at the image's start.
    using XC = vision::NavStateWithCamera;
    vision::CameraCalibrationEstimate& cal = tracker_->calibration();
    const auto& vc = config_.vision;
    if (cal.have_stamp && t_img > cal.last_stamp) {
      const double dt = t_img - cal.last_stamp;
      for (int i = 0; i < 3; ++i) {
        cal.covariance(i, i) += vc.extrinsic_rotation_walk * vc.extrinsic_rotation_walk * dt;
        cal.covariance(3 + i, 3 + i) += vc.extrinsic_translation_walk * vc.extrinsic_translation_walk * dt;
      }
      cal.covariance(6, 6) += vc.time_offset_walk * vc.time_offset_walk * dt;
    }
    cal.last_stamp = t_img;
    cal.have_stamp = true;
    const imu::NavState& xn = nav_filter_->state();
    XC xc;
    xc.get<imu::tag::R_world_imu>() = xn.get<imu::tag::R_world_imu>();
    xc.get<imu::tag::p_world_imu>() = xn.get<imu::tag::p_world_imu>();
    xc.get<imu::tag::v_world_imu>() = xn.get<imu::tag::v_world_imu>();
    xc.get<imu::tag::bias_gyro>() = xn.get<imu::tag::bias_gyro>();
    xc.get<imu::tag::bias_acc>() = xn.get<imu::tag::bias_acc>();
    xc.get<imu::tag::gravity_dir>() = xn.get<imu::tag::gravity_dir>();
    xc.get<vision::tag::R_imu_cam>() = cal.T_imu_cam.so3();
    xc.get<vision::tag::t_imu_cam>() = cal.T_imu_cam.translation();
    xc.get<vision::tag::time_offset>()(0) = cal.t_d;
    constexpr int n = imu::NavState::kDoF;
    static_assert(XC::offset<vision::tag::R_imu_cam>() == n, "the calibration must follow the NavState");
    IteratedKalmanFilter<XC>::Covariance Pc = IteratedKalmanFilter<XC>::Covariance::Zero();
    Pc.topLeftCorner<n, n>() = nav_filter_->covariance();
    Pc.bottomRightCorner<7, 7>() = cal.covariance;
    IteratedKalmanFilterConfig fc = config_.filter;
    fc.max_iterations = vc.max_iterations;
    IteratedKalmanFilter<XC> filter(xc, Pc, fc);
    vision::CalibratedVisualMeasurement<XC> model(*tracker_, omega, t_d_prop, vc.estimate_extrinsic,
                                                  vc.estimate_time_offset, vc.calibration_information_scale);
    auto report = filter.update(model);
    frame.points_used = model.lastPatchesUsed();
    if (!rejectUpdate(report, model.lastPatchesUsed(), min_points,
                      [&] { return filter.state().minus(xc).allFinite(); }, &counters_, &frame)) {
      const XC& xp = filter.state();
      imu::NavState x;
      x.get<imu::tag::R_world_imu>() = xp.get<imu::tag::R_world_imu>();
      x.get<imu::tag::p_world_imu>() = xp.get<imu::tag::p_world_imu>();
      x.get<imu::tag::v_world_imu>() = xp.get<imu::tag::v_world_imu>();
      x.get<imu::tag::bias_gyro>() = xp.get<imu::tag::bias_gyro>();
      x.get<imu::tag::bias_acc>() = xp.get<imu::tag::bias_acc>();
      x.get<imu::tag::gravity_dir>() = xp.get<imu::tag::gravity_dir>();
      LVI_RETURN_IF_ERROR(nav_filter_->reset(x, filter.covariance().topLeftCorner<n, n>()));
      // The calibration's marginal (cross-covariances with the NavState are dropped).
      const auto& Pp = filter.covariance();
      if (vc.estimate_extrinsic) {
        cal.T_imu_cam = SE3d(xp.get<vision::tag::R_imu_cam>(), xp.get<vision::tag::t_imu_cam>());
        cal.covariance.topLeftCorner<6, 6>() = Pp.block<6, 6>(n, n);
        tracker_->setExtrinsic(cal.T_imu_cam);
      }
      if (vc.estimate_time_offset) {
        cal.t_d = std::clamp(xp.get<vision::tag::time_offset>()(0), -vc.max_time_offset, vc.max_time_offset);
        cal.covariance(6, 6) = Pp(n + 6, n + 6);
      }
      updated = true;
      frame.converged = report->converged;
      frame.iterations = report->iterations;
      reportCalibration(vc, *tracker_, &frame);
    }
    // Bookkeeping at the camera's pose at the capture time (Eq. V6's first-order motion).
    const vision::ImagePoseModel m = model.modelOf(updated ? filter.state() : xc);
    T_capture = m.T_world_imu_at_image();
    v_capture = m.v_world_imu;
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
    if (!rejectUpdate(report, model.lastPatchesUsed(), min_points,
                      [&] { return filter.state().minus(nav_filter_->state()).allFinite(); }, &counters_,
                      &frame)) {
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
  if (calibrate) tracker_->setCaptureMotion(omega, v_capture);  // the new patches' anchors (Eq. V7)
  tracker_->finishFrame(calibrate ? T_capture : pose(), updated, points_world_, normal_of, &frame);
  frame.updated = updated;
  frame.T_world_imu = pose();
  return frame;
}

}  // namespace lvi
