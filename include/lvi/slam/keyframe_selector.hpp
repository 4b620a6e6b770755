// KeyframeSelector: a sweep becomes a keyframe when the IMU moved more than `distance` [m],
// turned more than `angle` [rad] (‖Log(R_lastᵀ R)‖) or `max_interval` [s] passed since the last
// keyframe; the first sweep always is one. Poses are the front end's T_odom_imu.
#pragma once

#include <optional>

#include "lvi/core/se3.hpp"

namespace lvi::slam {

struct KeyframeThresholds {
  double distance = 1.0;      // [m]
  double angle = 0.2;         // [rad]
  double max_interval = 5.0;  // [s]
};

class KeyframeSelector {
 public:
  explicit KeyframeSelector(const KeyframeThresholds& t) : t_(t) {}

  // Whether the sweep at (stamp, T_odom_imu) is a keyframe; if so it becomes the reference.
  bool accept(double stamp, const SE3d& T_odom_imu) {
    if (last_pose_) {
      const SE3d d = last_pose_->inverse() * T_odom_imu;
      const bool moved = d.translation().norm() > t_.distance;
      const bool turned = d.so3().log().norm() > t_.angle;
      const bool waited = stamp - last_stamp_ > t_.max_interval;
      if (!(moved || turned || waited)) return false;
    }
    last_pose_ = T_odom_imu;
    last_stamp_ = stamp;
    return true;
  }
  void reset() { last_pose_.reset(); }

 private:
  KeyframeThresholds t_;
  std::optional<SE3d> last_pose_;
  double last_stamp_ = 0.0;
};

}  // namespace lvi::slam
