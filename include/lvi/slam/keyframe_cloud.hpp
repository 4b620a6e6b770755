// The cloud stored with a keyframe (loop verification, global map, map file): the sweep filtered
// (non-finite, blind zone, max range), deskewed to the sweep's END in the LiDAR frame, and
// voxel-downsampled. Deskew: with the front end's IMU motion of this sweep when given
// (LioOdometry::lastSweepMotion(), the motion its own deskew used), else with a constant-velocity
// model between the previous sweep's end pose and this one's:
//
//   IMU:       p_lidar_end = T_lidar_imu · T_end_imu(t) · T_imu_lidar · p_lidar(t)
//   constant:  T_end_imu(t) = Exp(s ξ),  ξ = Log(T_prev⁻¹ T_end),  s = (t − t_end) / (t_end − t_prev)
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/point_cloud.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/imu/propagation.hpp"
#include "lvi/lidar/preprocess.hpp"

namespace lvi::slam {

struct PreviousPose {
  double stamp = 0.0;  // [s] end of the previous sweep
  SE3d T_odom_imu;
};

// `sweep`: stamps on the IMU clock. Without `previous` (or a non-positive interval) the points
// are kept as measured. The output's stamp is the sweep's end (t_end); its point times are 0.
// `motion` (optional): the sweep's IMU motion; used when its end time is t_end (within 1 µs),
// else the constant-velocity model.
void makeKeyframeCloud(const PointCloud& sweep, const PreprocessConfig& filter, double voxel,
                       const SE3d& T_imu_lidar, double t_end, const SE3d& T_odom_imu_end,
                       const std::optional<PreviousPose>& previous, PointCloud* out,
                       const imu::ImuSweepTrajectory* motion = nullptr);

// The stored form of a keyframe cloud (issue #10, memory): positions only in the LiDAR frame at
// the sweep's end (12 B a point instead of LidarPoint's 24), capacity == size. Loop verification
// and the outputs use positions only.
using CompactCloud = std::vector<Eigen::Vector3f>;
std::shared_ptr<const CompactCloud> compactCloud(const PointCloud& cloud);
// Back to a PointCloud (intensity, time, ring 0) for the verifier.
PointCloud expandCloud(const CompactCloud& cloud, double stamp);

}  // namespace lvi::slam
