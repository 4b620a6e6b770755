name: with extrinsics
extrinsics:
  T_imu_lidar:
    translation: [0.1, 0.0, -0.2]
    rpy_deg: [0, 0, 90]
  T_imu_cam:
    translation: [0, 0, 0]
    quaternion_wxyz: [1, 0, 0, 0]
