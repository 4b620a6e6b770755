# Velodyne VLP-16 with a MEMS IMU (the simulator's default rig; `lvi_run --sim parking`).
# Every key is optional: what is not given keeps the library's documented default.
# Extrinsics are not given here: the simulator / dataset calibration is used.
name: VLP-16 + ADIS16448-class IMU
modules:
  imu: true
  lidar: true
  vision: true         # LVIO where the source has a calibrated camera (--mode auto), else LIO
  backend: true
  loop_closure: true
imu:                   # continuous-time densities (EuRoC's ADIS16448 sensor.yaml)
  gyro_noise_density: 1.6968e-4     # [rad/s/sqrt(Hz)]
  acc_noise_density: 2.0e-3         # [m/s^2/sqrt(Hz)]
  gyro_bias_random_walk: 1.9393e-5  # [rad/s^2/sqrt(Hz)]
  acc_bias_random_walk: 3.0e-3      # [m/s^3/sqrt(Hz)]
  gravity: [0, 0, -9.81]            # [m/s^2] world z up
  max_dt: 0.05                      # [s] longer IMU gaps are refused
  init_window: 1.0                  # [s] static initialisation window
lidar:
  model: vlp16         # the simulator's LiDAR for --sim
  deskew: true
  min_range: 1.0       # [m] blind zone
  max_range: 100.0     # [m] the VLP-16's rated range
  voxel_size: 0.3      # [m] sweep downsampling (measured best on parking, docs/lio.md)
  time_mode: keep      # the driver gives per-point times
  scan_period: 0.1     # [s] 10 Hz
map:
  voxel_size: 0.5      # [m]
  max_points_per_voxel: 20
  max_distance: 150.0  # [m] voxels further away are dropped
registration:
  num_neighbours: 5
  max_neighbour_distance: 1.0  # [m]
  point_sigma: 0.1             # [m] point-to-plane residual sigma
  max_iterations: 5
camera:               # the visual update (docs/vision.md); intrinsics, T_imu_cam and time offset
                      # come from the simulator's rig / the dataset's calibration unless given here
  pyramid_levels: 3
  max_iterations: 10           # linearisations per image, coarse to fine
  max_points_per_frame: 500
  min_points: 15               # fewer usable patches: the image is skipped
  photometric_sigma: 8.0       # [grey levels]
  estimate_extrinsic: false    # online T_imu_cam (docs/vision.md §8; experimental)
  estimate_time_offset: false  # online camera time offset t_d
  extrinsic_rotation_std: 0.05     # [rad] prior sigma when estimated
  extrinsic_translation_std: 0.1   # [m]
  time_offset_std: 0.03            # [s]
  sim_width: 320               # [px] the simulator's camera for --sim (height 3/4 of it)
  sim_rate_hz: 10              # [Hz]
