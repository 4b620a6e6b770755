// LioOdometry (LiDAR-only mode) on real KITTI 00 scans, and scan-to-map registration of the real
// HDL-32E pair through the library's VoxelMap + PointToPlaneMeasurement + filter. Both need
// LVI_DATA_DIR (../shared/data); they skip without it.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/io/kitti.hpp"
#include "lvi/io/ply.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi_test/data.hpp"

namespace {

using lvi::SE3d;
using lvi::SO3d;
using Vec3 = Eigen::Vector3d;

std::vector<double> readColumn(const std::filesystem::path& path) {
  std::ifstream f(path);
  std::vector<double> v;
  double x;
  while (f >> x) v.push_back(x);
  return v;
}

// KITTI 00, scans 0..5: the car drives straight ahead (+x of the Velodyne) at about 0.7 m per
// frame (scan matching and stereo agree on 0.67–0.76 m; the official first poses, ~0.86 m, are
// known to be off: shared/data/README.md).
TEST(LioRealData, Kitti00FirstSixScansFrameToFrameMotion) {
  const auto dir = LVI_REQUIRE_DATA("kitti_00_first6");
  const std::vector<double> times = readColumn(dir / "times_00_first6.txt");
  ASSERT_EQ(times.size(), 6u);
  lvi::LioConfig config;
  config.mode = lvi::OdometryMode::kLidarOnly;
  config.deskew = false;  // KITTI odometry scans are motion-compensated
  config.preprocess.kitti_vertical_correction = true;
  config.preprocess.time_mode = lvi::PointTimeMode::kKeep;
  auto odo = lvi::LioOdometry::create(config);
  ASSERT_TRUE(odo.ok()) << odo.status();
  std::vector<SE3d> poses;
  for (int i = 0; i < 6; ++i) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d.bin", i);
    auto cloud = lvi::io::readKittiBin(dir / name, times[static_cast<std::size_t>(i)]);
    ASSERT_TRUE(cloud.ok()) << cloud.status();
    ASSERT_GT(cloud->size(), 100000u);
    auto frame = odo->addLidar(*cloud);
    ASSERT_TRUE(frame.ok()) << frame.status();
    if (i > 0) {
      EXPECT_TRUE(frame->updated) << "scan " << i;
      EXPECT_GT(frame->association.matched, 5000u) << "scan " << i;
    }
    poses.push_back(frame->T_world_imu);
  }
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const SE3d d = poses[i - 1].inverse() * poses[i];  // motion in the previous scan's frame
    const Vec3 t = d.translation();
    std::printf("kitti 00 frame %zu->%zu: %.3f m (x %.3f, y %.3f, z %.3f), %.3f deg\n", i - 1, i,
                t.norm(), t.x(), t.y(), t.z(), d.so3().log().norm() * 180.0 / M_PI);
    EXPECT_GT(t.norm(), 0.6) << "frame " << i;
    EXPECT_LT(t.norm(), 0.8) << "frame " << i;
    EXPECT_GT(t.x() / t.norm(), 0.99) << "the car drives forward along +x, frame " << i;
    EXPECT_LT(d.so3().log().norm(), 0.5 * M_PI / 180.0) << "straight road, frame " << i;
  }
  EXPECT_EQ(odo->counters().sweeps_rejected, 0u);
  EXPECT_EQ(odo->counters().updates_failed, 0u);
}

// gicp_pair (HDL-32E): the source scan registered to the target scan's VoxelMap from identity
// agrees with T_target_source.txt to 2 cm and 0.2°.
TEST(LioRealData, Hdl32ePairRegistersToTheReference) {
  const auto dir = LVI_REQUIRE_DATA("gicp_pair");
  auto target = lvi::io::readPly(dir / "target.ply");
  auto source = lvi::io::readPly(dir / "source.ply");
  ASSERT_TRUE(target.ok()) << target.status();
  ASSERT_TRUE(source.ok()) << source.status();
  ASSERT_GT(target->size(), 10000u);
  std::ifstream tf(dir / "T_target_source.txt");
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) tf >> M(r, c);
  ASSERT_FALSE(tf.fail());
  const SE3d T_ref(M);

  lvi::VoxelMapConfig mcfg;
  mcfg.voxel_size = 1.0;
  mcfg.max_points_per_voxel = 30;
  auto map = lvi::VoxelMap::create(mcfg);
  ASSERT_TRUE(map.ok());
  std::vector<Vec3> tgt;
  for (const auto& p : target->points) tgt.push_back(p.p.cast<double>());
  map->insert(tgt);

  lvi::PreprocessConfig pcfg;
  pcfg.min_range = 1.0;
  pcfg.voxel_size = 0.3;
  lvi::PointCloud src_ds;
  ASSERT_TRUE(lvi::preprocess(*source, pcfg, &src_ds).ok());
  std::vector<Vec3> scan;
  for (const auto& p : src_ds) scan.push_back(p.p.cast<double>());

  using lvi::PoseState;
  lvi::IteratedKalmanFilterConfig fcfg;
  fcfg.max_iterations = 40;
  fcfg.convergence_eps = 1e-7;
  auto filter = lvi::IteratedKalmanFilter<PoseState>::create(
      PoseState(), Eigen::Matrix<double, 6, 6>::Identity() * 100.0, fcfg);
  ASSERT_TRUE(filter.ok());
  lvi::ScanToMapConfig scfg;
  scfg.max_residual = 0.3;
  scfg.range_bearing_noise = true;
  auto pose_of = [](const PoseState& x) {
    return SE3d(x.get<lvi::lio_tag::R_world_imu>(), x.get<lvi::lio_tag::p_world_imu>());
  };
  lvi::PointToPlaneMeasurement<PoseState, decltype(pose_of)> model(
      *map, scan, SE3d(), scfg, pose_of, PoseState::offset<lvi::lio_tag::R_world_imu>(),
      PoseState::offset<lvi::lio_tag::p_world_imu>());
  auto report = filter->update(model);
  ASSERT_TRUE(report.ok()) << report.status();
  const SE3d est = pose_of(filter->state());
  const double dt = (est.translation() - T_ref.translation()).norm();
  const double dr = (est.so3().inverse() * T_ref.so3()).log().norm() * 180.0 / M_PI;
  std::printf("gicp_pair: %zu points, %zu matched, error %.2f cm, %.3f deg\n", scan.size(),
              model.stats().matched, dt * 100.0, dr);
  EXPECT_LT(dt, 0.02);
  EXPECT_LT(dr, 0.2);
}

}  // namespace
