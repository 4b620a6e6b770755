name: vlp16 default
modules: {imu: true, lidar: true, vision: false, backend: true, loop_closure: false}
imu:
  gyro_noise_density: 1.7e-4
  acc_noise_density: 2.0e-3
  gyro_bias_random_walk: 1.9e-5
  acc_bias_random_walk: 3.0e-3
  gravity: 9.81
  max_dt: 0.05
lidar:
  model: vlp16
  deskew: true
  min_range: 1.0
  max_range: 100.0
  voxel_size: 0.5
  time_mode: keep
  spin_direction: ccw
map:
  voxel_size: 0.5
  max_points_per_voxel: 20
registration:
  num_neighbours: 5
  max_iterations: 5
  point_sigma: 0.05
odometry:
  init_velocity_std: 0.1
