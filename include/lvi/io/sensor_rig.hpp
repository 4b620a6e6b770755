// The calibration that every dataset writer needs and every dataset reader reports: extrinsics
// of the LiDAR and the camera in the IMU (body) frame, pinhole intrinsics with
// radial-tangential distortion, and the IMU's rate and continuous-time noise densities.
#pragma once

#include <string>

#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"

namespace lvi::io {

// Pinhole camera with radial-tangential (plumb-bob) distortion, as EuRoC's sensor.yaml and
// KITTI raw's K_xx / D_xx give it. (lvi::vision has its own camera model; this is the plain
// calibration record the file formats carry.)
struct CameraCalib {
  double fx = 0.0, fy = 0.0;  // focal lengths [px]
  double cx = 0.0, cy = 0.0;  // principal point [px]
  int width = 0, height = 0;  // image size [px]
  double k1 = 0.0, k2 = 0.0;  // radial distortion
  double p1 = 0.0, p2 = 0.0;  // tangential distortion

  bool valid() const { return fx > 0.0 && fy > 0.0 && width > 0 && height > 0; }
  Status validate() const;
};

// Continuous-time IMU noise densities (defaults: EuRoC's ADIS16448 sensor.yaml).
struct ImuNoiseDensities {
  double gyro_noise_density = 1.6968e-04;  // [rad/s/sqrt(Hz)]
  double gyro_random_walk = 1.9393e-05;    // [rad/s^2/sqrt(Hz)]
  double acc_noise_density = 2.0e-03;      // [m/s^2/sqrt(Hz)]
  double acc_random_walk = 3.0e-03;        // [m/s^3/sqrt(Hz)]
};

struct SensorRig {
  SE3d T_imu_lidar = SE3d::identity();  // p_imu = T_imu_lidar * p_lidar
  SE3d T_imu_cam = SE3d::identity();    // p_imu = T_imu_cam * p_cam (camera: x right, y down, z forward)
  CameraCalib camera;                   // camera 0 (fx = 0: no camera)
  // Camera 1 of a stereo pair (EuRoC cam1; fx = 0: none). p_imu = T_imu_cam1 * p_cam1.
  CameraCalib camera1;
  SE3d T_imu_cam1 = SE3d::identity();
  double imu_rate_hz = 200.0;           // [Hz]
  double lidar_rate_hz = 10.0;          // [Hz], sweeps per second
  double camera_rate_hz = 20.0;         // [Hz]
  ImuNoiseDensities imu_noise;

  // Empty when usable; otherwise says what is wrong (non-finite extrinsics, bad rates).
  Status validate() const;
};

}  // namespace lvi::io
