#include "lvi/slam/keyframe_cloud.hpp"

#include <cmath>

namespace lvi::slam {

void makeKeyframeCloud(const PointCloud& sweep, const PreprocessConfig& filter, double voxel,
                       const SE3d& T_imu_lidar, double t_end, const SE3d& T_odom_imu_end,
                       const std::optional<PreviousPose>& previous, PointCloud* out,
                       const imu::ImuSweepTrajectory* motion) {
  PreprocessConfig cfg = filter;
  cfg.voxel_size = 0.0;  // downsample after deskew
  PointCloud filtered;
  out->clear();
  out->stamp = t_end;
  if (!preprocess(sweep, cfg, &filtered).ok() || filtered.empty()) return;
  bool deskew = false;
  Eigen::Matrix<double, 6, 1> xi = Eigen::Matrix<double, 6, 1>::Zero();
  double span = 0.0;
  if (previous && t_end - previous->stamp > 1e-6) {
    span = t_end - previous->stamp;
    xi = (previous->T_odom_imu.inverse() * T_odom_imu_end).log();
    deskew = xi.allFinite();
  }
  if (motion != nullptr && !(std::abs(motion->endTime() - t_end) < 1e-6)) motion = nullptr;
  const SE3d T_lidar_imu = T_imu_lidar.inverse();
  PointCloud deskewed;
  deskewed.stamp = t_end;
  deskewed.points.reserve(filtered.size());
  for (const auto& pt : filtered) {
    LidarPoint q = pt;
    q.time = 0.0f;
    if (motion != nullptr) {
      const SE3d T_end_t = motion->T_end_imu(filtered.stamp + static_cast<double>(pt.time));
      q.p = (T_lidar_imu * (T_end_t * (T_imu_lidar * pt.p.cast<double>()))).cast<float>();
    } else if (deskew) {
      const double s = (filtered.stamp + static_cast<double>(pt.time) - t_end) / span;  // <= 0
      const SE3d T_end_t = SE3d::exp(s * xi);
      q.p = (T_lidar_imu * (T_end_t * (T_imu_lidar * pt.p.cast<double>()))).cast<float>();
    }
    if (q.p.allFinite()) deskewed.push_back(q);
  }
  if (voxel > 0.0) {
    voxelDownsample(deskewed, voxel, out);
    out->stamp = t_end;
  } else {
    *out = std::move(deskewed);
  }
}

std::shared_ptr<const CompactCloud> compactCloud(const PointCloud& cloud) {
  auto out = std::make_shared<CompactCloud>();
  out->reserve(cloud.size());  // exact
  for (const auto& pt : cloud) out->push_back(pt.p);
  return out;
}

PointCloud expandCloud(const CompactCloud& cloud, double stamp) {
  PointCloud out;
  out.stamp = stamp;
  out.reserve(cloud.size());
  for (const auto& p : cloud) {
    LidarPoint q;
    q.p = p;
    out.push_back(q);
  }
  return out;
}

}  // namespace lvi::slam
