# Ouster OS1-64 as in MulRan (`lvi_run --mulran SEQ`). MulRan does not carry the Ouster-to-base
# calibration in its sequence folders: the reader uses the published one
# (t = (1.7042, -0.021, 1.8047) m, rpy = (0.0001, 0.0003, 179.6654) deg), or our writer's
# sensor_data/lvi_calibration.txt. Given here explicitly, it overrides the dataset's.
name: Ouster OS1-64 (MulRan)
modules:
  imu: true
  vision: false        # MulRan has no camera
  backend: true
  loop_closure: true
extrinsics:
  T_imu_lidar:         # base (= IMU) <- Ouster
    translation: [1.7042, -0.021, 1.8047]
    rpy_deg: [0.0001, 0.0003, 179.6654]
imu:
  max_dt: 0.05         # [s] the Xsens logs at 100 Hz
lidar:
  model: os1_64
  deskew: true
  min_range: 2.0       # [m]
  max_range: 120.0     # [m]
  voxel_size: 0.4      # [m]
  time_mode: keep
map:
  voxel_size: 0.5
registration:
  point_sigma: 0.1
