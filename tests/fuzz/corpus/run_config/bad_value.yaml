lidar: {voxel_size: -1}
