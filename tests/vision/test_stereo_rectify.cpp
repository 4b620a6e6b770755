// Stereo rectification and the stereo point source (docs/vision.md §7): the rectified geometry
// (same row, disparity = f b / z, Eq. S1) for a distorted, slightly rotated pair; depth points of a
// rendered distorted pair against ray-cast depth; bad calibration is an error.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "lvi/vision/stereo_points.hpp"
#include "lvi/vision/stereo_rectify.hpp"
#include "vision_test_scene.hpp"

namespace lvi::vision {
namespace {

CameraIntrinsics distortedCamera(double fx, double cx_shift) {
  CameraIntrinsics c = CameraIntrinsics::pinhole(320, 240, fx, fx + 3.0, 159.5 + cx_shift, 119.5 - 1.2);
  c.model = DistortionModel::kRadialTangential;
  c.dist = {-0.08, 0.012, 2.0e-4, -1.5e-4};
  return c;
}

// The right camera 0.3 m along the left's x (plus a little y, z), rotated by ~1.2 deg.
SE3d pairExtrinsic() {
  return SE3d(SO3d::exp(Eigen::Vector3d(0.01, -0.015, 0.008)), Eigen::Vector3d(0.3, 0.004, -0.006));
}

TEST(VisionStereoRectify, SameRowAndDisparityFromDepth) {
  const CameraIntrinsics L = distortedCamera(250.0, 0.4), R = distortedCamera(246.0, -0.8);
  const SE3d T_lr = pairExtrinsic();
  auto rect = StereoRectification::create(L, R, T_lr);
  ASSERT_TRUE(rect.ok()) << rect.status().toString();
  const CameraIntrinsics& K = rect->rectified();
  EXPECT_EQ(K.model, DistortionModel::kNone);
  EXPECT_NEAR(rect->baseline(), T_lr.translation().norm(), 1e-12);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> ux(-2.0, 2.0), uz(2.0, 15.0);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p_left(ux(rng), 0.6 * ux(rng), uz(rng));
    const Eigen::Vector3d p_rect_l = rect->R_left_rect().inverse() * p_left;
    const Eigen::Vector3d p_right = T_lr.inverse() * p_left;
    const Eigen::Vector3d p_rect_r = rect->R_right_rect().inverse() * p_right;
    // The two rectified frames differ by the baseline along x only.
    EXPECT_LT((p_rect_l - p_rect_r - Eigen::Vector3d(rect->baseline(), 0, 0)).norm(), 1e-9);
    Eigen::Vector2d ul, ur;
    ASSERT_TRUE(project<double>(K, p_rect_l, &ul));
    ASSERT_TRUE(project<double>(K, p_rect_r, &ur));
    EXPECT_NEAR(ul.y(), ur.y(), 1e-9);
    EXPECT_NEAR(ul.x() - ur.x(), K.fx * rect->baseline() / p_rect_l.z(), 1e-9);  // Eq. S1
    // The maps: the rectified pixel's source is where the distorted camera sees the point.
    const int u = static_cast<int>(std::lround(ul.x())), v = static_cast<int>(std::lround(ul.y()));
    if (u < 0 || v < 0 || u >= K.width || v >= K.height) continue;
    const Eigen::Vector3d ray_rect((u - K.cx) / K.fx, (v - K.cy) / K.fy, 1.0);
    Eigen::Vector2d src;
    ASSERT_TRUE(project<double>(L, Eigen::Vector3d(rect->R_left_rect() * ray_rect), &src));
    EXPECT_LT((rect->leftSource(u, v).cast<double>() - src).norm(), 1e-3);
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

// A distorted pair rendered by the simulator (room at 3-7 m, 0.3 m baseline, the right camera
// rotated ~1.2 deg): after rectification and matching, most cells give a point, with median depth
// error below 2 % and 90 % below 6 % against the ray-cast depth along each point's ray.
TEST(VisionStereoPoints, DepthOfARenderedDistortedPair) {
  auto world = test::makeRoom();
  const CameraIntrinsics L = distortedCamera(250.0, 0.4), R = distortedCamera(246.0, -0.8);
  const SE3d T_lr = pairExtrinsic();
  const SE3d T_world_left = test::forwardCamera({0.0, 0.0, 0.0});
  const GrayImage left = test::renderView(*world, L, T_world_left, 1.0, 1.0, 1);
  const GrayImage right = test::renderView(*world, R, T_world_left * T_lr, 1.0, 1.0, 2);
  StereoPointsConfig cfg;
  cfg.cell = 12;
  cfg.match.max_disparity = 60.0;
  auto src = StereoPointSource::create(L, R, T_lr, cfg);
  ASSERT_TRUE(src.ok()) << src.status().toString();
  StereoPointsStats st;
  auto pts = src->points(left, right, &st);
  ASSERT_TRUE(pts.ok()) << pts.status().toString();
  std::vector<double> rel;
  for (const auto& p : *pts) {
    auto hit = world->raycast(T_world_left.translation(), T_world_left.so3() * p.normalized(), 100.0);
    if (!hit) continue;
    rel.push_back(std::abs(p.norm() - hit->range) / hit->range);
  }
  ASSERT_GT(rel.size(), 50u);
  std::sort(rel.begin(), rel.end());
  const double med = rel[rel.size() / 2], p90 = rel[rel.size() * 90 / 100];
  std::printf("stereo points: %d candidates, %d matched, %d kept; range error median %.2f %%, 90th %.2f %%\n",
              st.candidates, st.matched, st.kept, 100 * med, 100 * p90);
  EXPECT_GT(st.kept, st.candidates / 3);
  EXPECT_EQ(static_cast<std::size_t>(st.kept), pts->size());
  EXPECT_LT(med, 0.02);
  EXPECT_LT(p90, 0.06);
  // Wrong image sizes are errors.
  const GrayImage small(160, 120);
  EXPECT_FALSE(src->points(small, right).ok());
  EXPECT_FALSE(src->points(left, small).ok());
}

TEST(VisionStereoRectify, BadCalibrationIsAnError) {
  const CameraIntrinsics L = distortedCamera(250.0, 0.0);
  EXPECT_TRUE(StereoRectification::create(L, L, pairExtrinsic()).ok());
  // No baseline, the right camera on the left, above/below, a large rotation, bad intrinsics.
  EXPECT_FALSE(StereoRectification::create(L, L, SE3d(SO3d(), Eigen::Vector3d(0.0, 0.0, 0.0))).ok());
  EXPECT_FALSE(StereoRectification::create(L, L, SE3d(SO3d(), Eigen::Vector3d(-0.3, 0.0, 0.0))).ok());
  EXPECT_FALSE(StereoRectification::create(L, L, SE3d(SO3d(), Eigen::Vector3d(0.0, 0.3, 0.0))).ok());
  EXPECT_FALSE(StereoRectification::create(L, L, SE3d(SO3d::exp(Eigen::Vector3d(0.0, 0.7, 0.0)),
                                                      Eigen::Vector3d(0.3, 0.0, 0.0))).ok());
  CameraIntrinsics bad = L;
  bad.fx = 0.0;
  EXPECT_FALSE(StereoRectification::create(bad, L, pairExtrinsic()).ok());
  StereoPointsConfig cfg;
  cfg.cell = 2;
  EXPECT_FALSE(StereoPointSource::create(L, L, pairExtrinsic(), cfg).ok());
  cfg = StereoPointsConfig();
  cfg.max_depth = 0.1;
  EXPECT_FALSE(StereoPointSource::create(L, L, pairExtrinsic(), cfg).ok());
}

}  // namespace
}  // namespace lvi::vision
