#include "lvi/io/sensor_rig.hpp"

#include <cmath>

namespace lvi::io {

Status CameraCalib::validate() const {
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy))
    return Status::InvalidArgument("CameraCalib: focal lengths fx, fy must be finite and > 0");
  if (!std::isfinite(cx) || !std::isfinite(cy))
    return Status::InvalidArgument("CameraCalib: principal point cx, cy must be finite");
  if (width <= 0 || height <= 0)
    return Status::InvalidArgument("CameraCalib: width and height must be > 0");
  if (!std::isfinite(k1) || !std::isfinite(k2) || !std::isfinite(p1) || !std::isfinite(p2))
    return Status::InvalidArgument("CameraCalib: distortion k1 k2 p1 p2 must be finite");
  return Status::Ok();
}

Status SensorRig::validate() const {
  if (!T_imu_lidar.isFinite()) return Status::InvalidArgument("SensorRig: T_imu_lidar is not finite");
  if (!T_imu_cam.isFinite()) return Status::InvalidArgument("SensorRig: T_imu_cam is not finite");
  if (camera.fx != 0.0) LVI_RETURN_IF_ERROR(camera.validate());
  if (camera1.fx != 0.0) LVI_RETURN_IF_ERROR(camera1.validate().withContext("SensorRig camera1"));
  if (!T_imu_cam1.isFinite()) return Status::InvalidArgument("SensorRig: T_imu_cam1 is not finite");
  if (!(imu_rate_hz > 0.0) || !std::isfinite(imu_rate_hz))
    return Status::InvalidArgument("SensorRig: imu_rate_hz must be finite and > 0");
  if (!(lidar_rate_hz > 0.0) || !std::isfinite(lidar_rate_hz))
    return Status::InvalidArgument("SensorRig: lidar_rate_hz must be finite and > 0");
  if (!(camera_rate_hz > 0.0) || !std::isfinite(camera_rate_hz))
    return Status::InvalidArgument("SensorRig: camera_rate_hz must be finite and > 0");
  const auto& n = imu_noise;
  if (!(n.gyro_noise_density >= 0.0) || !(n.gyro_random_walk >= 0.0) ||
      !(n.acc_noise_density >= 0.0) || !(n.acc_random_walk >= 0.0))
    return Status::InvalidArgument("SensorRig: IMU noise densities must be finite and >= 0");
  return Status::Ok();
}

}  // namespace lvi::io
