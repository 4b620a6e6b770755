# EuRoC MAV (ADIS16448 IMU, MT9M034 cameras, no LiDAR). lvi_run --euroc runs stereo VIO and takes
# the calibration from mav0/cam0, cam1 and imu0/sensor.yaml (docs/usage.md "EuRoC"); with this file
# (--config) the camera.intrinsics and T_imu_cam below replace cam0's. The file documents the EuRoC
# rig for library users (LioConfig::vision) and other tools.
name: EuRoC MAV (VIO)
modules:
  imu: true
  lidar: false         # EuRoC has no LiDAR
  vision: true
  backend: true
  loop_closure: false
imu:                   # mav0/imu0/sensor.yaml
  gyro_noise_density: 1.6968e-4
  acc_noise_density: 2.0e-3
  gyro_bias_random_walk: 1.9393e-5
  acc_bias_random_walk: 3.0e-3
  gravity: [0, 0, -9.81]
  max_dt: 0.05
extrinsics:
  T_imu_cam:           # mav0/cam0/sensor.yaml T_BS (row-major 4x4)
    matrix: [0.0148655429818, -0.999880929698, 0.00414029679422, -0.0216401454975,
             0.999557249008, 0.0149672133247, 0.025715529948, -0.064676986768,
             -0.0257744366974, 0.00375618835797, 0.999660727178, 0.00981073058949,
             0.0, 0.0, 0.0, 1.0]
camera:               # mav0/cam0/sensor.yaml
  intrinsics:
    width: 752
    height: 480
    fx: 458.654
    fy: 457.296
    cx: 367.215
    cy: 248.375
    distortion_model: radtan
    distortion: [-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05]
  time_offset: 0.0     # [s] camera stamp - IMU clock
  estimate_extrinsic: false    # online T_imu_cam (docs/vision.md §8; experimental)
  estimate_time_offset: false  # online camera time offset t_d
  extrinsic_rotation_std: 0.05     # [rad] prior sigma when estimated
  extrinsic_translation_std: 0.1   # [m]
  time_offset_std: 0.03            # [s]
