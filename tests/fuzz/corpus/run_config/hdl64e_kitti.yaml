# Velodyne HDL-64E as in KITTI. KITTI odometry (`lvi_run --kitti`) has no IMU and its scans are
# already motion-compensated (lvi_run switches the IMU and deskew off for it); KITTI raw
# (`--kitti-raw`) has the OXTS IMU and un-compensated scans, and its calibration files give
# T_imu_lidar.
name: HDL-64E (KITTI)
modules:
  imu: true
  vision: false
  backend: true
  loop_closure: true
lidar:
  model: hdl64e
  deskew: true
  min_range: 3.0       # [m] the car itself
  max_range: 100.0     # [m]
  voxel_size: 0.5      # [m] 64 beams: a coarser grid keeps the time per sweep down
  kitti_vertical_correction: true   # rotate points up by 0.205 deg about p x z (KITTI odometry)
  kitti_correction_deg: 0.205
  time_mode: keep
map:
  voxel_size: 0.5
  max_distance: 150.0
registration:
  point_sigma: 0.1
  max_iterations: 5
