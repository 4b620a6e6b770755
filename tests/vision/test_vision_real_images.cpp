// Direct alignment on real images (../shared/data/images, see its README for the intrinsics):
// the KITTI stereo baseline, the five KITTI frames after it, and the RGB-D frames against their
// poses. Skipped without LVI_DATA_DIR.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "lvi/io/image_io.hpp"
#include "lvi/vision/direct_align.hpp"
#include "lvi_test/data.hpp"

namespace lvi::vision {
namespace {

constexpr double kKittiFx = 718.856, kKittiCx = 607.1928, kKittiCy = 185.2157;
constexpr double kKittiBaseline = 0.5372;  // [m]

CameraIntrinsics kittiCamera() {
  return CameraIntrinsics::pinhole(1241, 376, kKittiFx, kKittiFx, kKittiCx, kKittiCy);
}

GrayImage load(const std::filesystem::path& p) {
  auto img = io::readGrayImage(p);
  EXPECT_TRUE(img.ok()) << p << ": " << img.status().toString();
  return img.ok() ? *img : GrayImage();
}

// KITTI left points with depth fx·b / disparity at gradient pixels.
std::vector<Eigen::Vector3d> kittiPoints(const ImageF& left, const GrayImage& disparity, int cell) {
  std::vector<Eigen::Vector3d> pts;
  const auto cam = kittiCamera();
  for (const auto& px : selectGradientPixels(left, cell, 8.0, 8)) {
    const double d = disparity.at(px.x(), px.y());
    if (d < 5.0) continue;  // no disparity or beyond ~80 m
    const double z = kKittiFx * kKittiBaseline / d;
    pts.push_back(z * Eigen::Vector3d((px.x() - cam.cx) / cam.fx, (px.y() - cam.cy) / cam.fy, 1.0));
  }
  return pts;
}

TEST(VisionRealImages, KittiStereoBaseline) {
  const auto dir = LVI_REQUIRE_DATA("images/kitti_stereo");
  const GrayImage left = load(dir / "left.png"), right = load(dir / "right.png"),
                  disp = load(dir / "disparity_left.png");
  ASSERT_FALSE(left.empty() || right.empty() || disp.empty());
  auto ref = ImagePyramid::create(left, 4);
  auto cur = ImagePyramid::create(right, 4);
  ASSERT_TRUE(ref.ok() && cur.ok());
  const auto pts = kittiPoints(ref->level(0), disp, 8);
  ASSERT_GT(pts.size(), 500u);
  DirectAlignConfig cfg;
  cfg.warp_from_plane = false;
  auto r = alignDirect(*ref, *cur, kittiCamera(), pts, SE3d(), cfg);  // from identity
  ASSERT_TRUE(r.ok()) << r.status().toString();
  const Eigen::Vector3d t = r->T_ref_cur.translation();
  const double rot_deg = r->T_ref_cur.so3().log().norm() * 180.0 / M_PI;
  std::printf("KITTI stereo: %zu points, %d used, t_left_right = (%.4f %.4f %.4f) m, |t| %.4f m "
              "(baseline %.4f: error %.4f m = %.2f %%), rotation %.4f deg, |r| %.2f\n",
              pts.size(), r->patches_used, t.x(), t.y(), t.z(), t.norm(), kKittiBaseline,
              t.norm() - kKittiBaseline, 100.0 * (t.norm() - kKittiBaseline) / kKittiBaseline,
              rot_deg, r->mean_abs_residual);
  EXPECT_NEAR(t.x(), kKittiBaseline, 0.02);
  EXPECT_LT(std::hypot(t.y(), t.z()), 0.03);
  EXPECT_LT(rot_deg, 0.2);
}

// The five frames after the stereo pair's left image, each aligned to the left image (its
// disparity gives the depth), chained: the previous estimate starts the next. KITTI sequence 00
// moves ≈ 0.7–0.9 m per frame forward (README): the estimates must move forward monotonically at
// a steady rate with a low residual.
TEST(VisionRealImages, KittiSequenceFiveFrames) {
  const auto dir = LVI_REQUIRE_DATA("images/kitti_seq");
  const auto sdir = dir.parent_path() / "kitti_stereo";
  const GrayImage left = load(sdir / "left.png"), disp = load(sdir / "disparity_left.png");
  auto ref = ImagePyramid::create(left, 5);
  ASSERT_TRUE(ref.ok());
  const auto pts = kittiPoints(ref->level(0), disp, 8);
  SE3d T = SE3d();
  SE3d T_prev;
  std::vector<double> forward;
  for (int i = 1; i <= 5; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.png", i);
    const GrayImage img = load(dir / name);
    auto cur = ImagePyramid::create(img, 5);
    ASSERT_TRUE(cur.ok());
    // Constant velocity from the previous two estimates.
    const SE3d init = i == 1 ? SE3d() : T * (T_prev.inverse() * T);
    auto r = alignDirect(*ref, *cur, kittiCamera(), pts, init);
    ASSERT_TRUE(r.ok()) << r.status().toString();
    T_prev = i == 1 ? SE3d() : T;
    T = r->T_ref_cur;
    const Eigen::Vector3d t = T.translation();
    forward.push_back(t.z());
    std::printf("KITTI frame %d: t_0_%d = (%.3f %.3f %.3f) m, rotation %.3f deg, %d patches, |r| %.2f, "
                "alpha %.3f\n",
                i, i, t.x(), t.y(), t.z(), T.so3().log().norm() * 180 / M_PI, r->patches_used,
                r->mean_abs_residual, r->brightness.alpha);
    EXPECT_LT(r->mean_abs_residual, 20.0) << "frame " << i;
  }
  for (std::size_t i = 1; i < forward.size(); ++i) {
    const double step = forward[i] - forward[i - 1];
    EXPECT_GT(step, 0.5) << "frame " << i + 1;
    EXPECT_LT(step, 1.1) << "frame " << i + 1;
  }
}

// 16-bit binary PGM (P5, big-endian) depth.
bool readPgm16(const std::filesystem::path& p, int* w, int* h, std::vector<std::uint16_t>* out) {
  std::ifstream f(p, std::ios::binary);
  std::string magic;
  int maxv = 0;
  f >> magic >> *w >> *h >> maxv;
  f.get();
  if (magic != "P5" || maxv < 256 || *w <= 0 || *h <= 0) return false;
  std::vector<unsigned char> buf(static_cast<std::size_t>(*w) * *h * 2);
  f.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(buf.size()));
  if (!f) return false;
  out->resize(static_cast<std::size_t>(*w) * *h);
  for (std::size_t i = 0; i < out->size(); ++i)
    (*out)[i] = static_cast<std::uint16_t>((buf[2 * i] << 8) | buf[2 * i + 1]);
  return true;
}

// Consecutive RGB-D frames: the depth of frame i, the image of frame i+1, against pose.txt
// (T_world_cam as tx ty tz qx qy qz qw). The frames are 4–25° and 0.2–0.7 m apart, beyond a direct
// method's basin from identity, so each alignment starts from the given relative pose perturbed
// by 1.9° and 5 cm. Pairs 3→4 and 4→5 must land within 1° and 3 cm of the given pose; 1→2 (25°)
// and 2→3 (0.73 m at 1–3 m depth, half the patches occluded or out of view) are reported only
// (docs/vision.md).
TEST(VisionRealImages, RgbdFramesAgainstTheirPoses) {
  const auto dir = LVI_REQUIRE_DATA("images/rgbd_5frames");
  std::ifstream pf(dir / "pose.txt");
  std::vector<SE3d> poses;
  double v[7];
  while (pf >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6])
    poses.emplace_back(Eigen::Quaterniond(v[6], v[3], v[4], v[5]), Eigen::Vector3d(v[0], v[1], v[2]));
  ASSERT_EQ(poses.size(), 5u);
  const auto cam = CameraIntrinsics::pinhole(640, 480, 518.0, 519.0, 325.5, 253.5);
  for (int i = 1; i <= 4; ++i) {
    const GrayImage a = load(dir / "color" / (std::to_string(i) + ".png"));
    const GrayImage b = load(dir / "color" / (std::to_string(i + 1) + ".png"));
    int w = 0, h = 0;
    std::vector<std::uint16_t> depth;
    ASSERT_TRUE(readPgm16(dir / "depth" / (std::to_string(i) + ".pgm"), &w, &h, &depth));
    auto ref = ImagePyramid::create(a, 4);
    auto cur = ImagePyramid::create(b, 4);
    ASSERT_TRUE(ref.ok() && cur.ok());
    std::vector<Eigen::Vector3d> pts;
    for (const auto& px : selectGradientPixels(ref->level(0), 8, 8.0, 8)) {
      const double z = depth[static_cast<std::size_t>(px.y()) * w + px.x()] / 1000.0;
      if (z < 0.3 || z > 6.0) continue;
      pts.push_back(z * Eigen::Vector3d((px.x() - cam.cx) / cam.fx, (px.y() - cam.cy) / cam.fy, 1.0));
    }
    const SE3d T_gt = poses[i - 1].inverse() * poses[i];
    const SE3d init(T_gt.so3() * SO3d::exp(Eigen::Vector3d(0.02, -0.025, 0.01)),
                    T_gt.translation() + Eigen::Vector3d(0.03, -0.03, 0.03));
    auto r = alignDirect(*ref, *cur, cam, pts, init);
    ASSERT_TRUE(r.ok()) << r.status().toString();
    const double rot0 = init.so3().minus(T_gt.so3()).norm() * 180 / M_PI;
    const double tr0 = (init.translation() - T_gt.translation()).norm();
    const double rot = r->T_ref_cur.so3().minus(T_gt.so3()).norm() * 180 / M_PI;
    const double tr = (r->T_ref_cur.translation() - T_gt.translation()).norm();
    std::printf("RGB-D %d->%d: gt motion %.3f m %.2f deg; start error %.3f m %.2f deg; aligned "
                "error %.4f m %.3f deg (%zu points, %d used, |r| %.2f)\n",
                i, i + 1, T_gt.translation().norm(), T_gt.so3().log().norm() * 180 / M_PI, tr0, rot0,
                tr, rot, pts.size(), r->patches_used, r->mean_abs_residual);
    if (i >= 3) {
      EXPECT_LT(rot, 1.0);
      EXPECT_LT(tr, 0.03);
    }
  }
}

}  // namespace
}  // namespace lvi::vision
