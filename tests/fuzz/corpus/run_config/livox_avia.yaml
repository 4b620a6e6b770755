# Livox Avia (non-repetitive, 70 deg field of view) with its built-in IMU; hand-held or on a small
# platform (`lvi_run --config examples/configs/livox_avia.yaml --sim handheld`).
name: Livox Avia
modules:
  imu: true
  backend: true
  loop_closure: true
lidar:
  model: avia
  deskew: true
  min_range: 0.5       # [m]
  max_range: 60.0      # [m] indoor / hand-held
  voxel_size: 0.2      # [m] small scenes: a finer grid
  time_mode: keep      # the Livox driver gives per-point times (from_index without them)
  scan_period: 0.1
map:
  voxel_size: 0.3
  max_distance: 80.0
registration:
  point_sigma: 0.05
  max_neighbour_distance: 0.6
  max_iterations: 5
