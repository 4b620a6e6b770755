// Two-view direct alignment on rendered images with exact depth: the convergence basin over
// initial pose perturbations and the robustness to exposure (gain/offset) changes.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "vision_test_scene.hpp"

namespace lvi::vision {
namespace {

struct AlignScene {
  std::shared_ptr<sim::World> world = test::makeRoom();
  CameraIntrinsics cam = test::smallCamera();
  SE3d T_world_ref = test::forwardCamera({0.0, 0.0, 0.0});
  // The true motion: 0.3 m forward, 0.1 m left, small rotation.
  SE3d T_ref_cur = SE3d(SO3d::exp(Eigen::Vector3d(0.02, -0.03, 0.015)), Eigen::Vector3d(-0.1, 0.02, 0.3));
  GrayImage ref_img, cur_img;
  ImagePyramid ref, cur;
  std::vector<Eigen::Vector3d> pts;
  AlignScene(double gain = 1.0, double offset = 0.0) {
    ref_img = test::renderView(*world, cam, T_world_ref, 1.0, 1.0, 1);
    cur_img = test::renderView(*world, cam, T_world_ref * T_ref_cur, 1.0, 1.0, 2);
    for (auto& v : cur_img.data)
      v = static_cast<std::uint8_t>(std::clamp(std::lround(gain * v + offset), 0l, 255l));
    ref = *ImagePyramid::create(ref_img, 3);
    cur = *ImagePyramid::create(cur_img, 3);
    pts = test::depthPoints(*world, cam, T_world_ref, ref.level(0));
  }
};

double rotErrDeg(const SE3d& a, const SE3d& b) { return a.so3().minus(b.so3()).norm() * 180.0 / M_PI; }
double transErr(const SE3d& a, const SE3d& b) { return (a.translation() - b.translation()).norm(); }

TEST(VisionDirectAlign, RecoversTheRenderedMotion) {
  AlignScene s;
  ASSERT_GT(s.pts.size(), 200u);
  auto r = alignDirect(s.ref, s.cur, s.cam, s.pts, SE3d());
  ASSERT_TRUE(r.ok()) << r.status().toString();
  std::printf("identity start: %zu points, %d used, rot err %.4f deg, trans err %.4f m, |r| %.2f\n",
              s.pts.size(), r->patches_used, rotErrDeg(r->T_ref_cur, s.T_ref_cur),
              transErr(r->T_ref_cur, s.T_ref_cur), r->mean_abs_residual);
  EXPECT_LT(rotErrDeg(r->T_ref_cur, s.T_ref_cur), 0.05);
  EXPECT_LT(transErr(r->T_ref_cur, s.T_ref_cur), 0.01);
}

// Perturbations of the initial guess around the truth: rotations about each axis (both signs)
// combined with a translation along another axis. Inside the basin (rotation ≤ 1.5° with
// translation ≤ 0.1 m, or rotation ≤ 3° alone, on this 320 × 240 view at 3–7 m with 3 levels)
// every start converges; over the whole grid at least 70 %. The table goes to docs/vision.md.
TEST(VisionDirectAlign, ConvergenceBasin) {
  AlignScene s;
  const double rots_deg[] = {0.0, 1.5, 3.0, 6.0};
  const double trans_m[] = {0.0, 0.1, 0.2, 0.5};
  const Eigen::Vector3d axes[] = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0),
                                  Eigen::Vector3d(0, 0, 1)};
  int total_ok = 0, total = 0;
  for (double rd : rots_deg) {
    for (double tm : trans_m) {
      int ok = 0, n = 0;
      for (const auto& a : axes) {
        for (int sign : {1, -1}) {
          const Eigen::Vector3d w = sign * rd * M_PI / 180.0 * a;
          const Eigen::Vector3d t = -sign * tm * Eigen::Vector3d(a.z(), a.x(), a.y()).normalized();
          const SE3d init(s.T_ref_cur.so3() * SO3d::exp(w), s.T_ref_cur.translation() + t);
          auto r = alignDirect(s.ref, s.cur, s.cam, s.pts, init);
          ++n;
          const bool good = r.ok() && rotErrDeg(r->T_ref_cur, s.T_ref_cur) < 0.1 &&
                            transErr(r->T_ref_cur, s.T_ref_cur) < 0.02;
          ok += good ? 1 : 0;
        }
      }
      std::printf("basin: rot %4.1f deg, trans %4.2f m: %d/%d converged\n", rd, tm, ok, n);
      total_ok += ok;
      total += n;
      if ((rd <= 1.5 && tm <= 0.1) || (rd <= 3.0 && tm == 0.0)) {
        EXPECT_EQ(ok, n) << "rot " << rd << " deg, trans " << tm << " m";
      }
    }
  }
  EXPECT_GE(total_ok, 0.7 * total);
}

TEST(VisionDirectAlign, RobustToExposureChange) {
  for (auto [gain, offset] : {std::pair{1.2, -25.0}, std::pair{0.6, 25.0}}) {
    AlignScene s(gain, offset);
    auto r = alignDirect(s.ref, s.cur, s.cam, s.pts, SE3d());
    ASSERT_TRUE(r.ok());
    std::printf("gain %.1f offset %.0f: alpha %.3f beta %.1f, rot err %.4f deg, trans err %.4f m\n",
                gain, offset, r->brightness.alpha, r->brightness.beta,
                rotErrDeg(r->T_ref_cur, s.T_ref_cur), transErr(r->T_ref_cur, s.T_ref_cur));
    EXPECT_LT(rotErrDeg(r->T_ref_cur, s.T_ref_cur), 0.05);
    EXPECT_LT(transErr(r->T_ref_cur, s.T_ref_cur), 0.01);
    EXPECT_NEAR(r->brightness.alpha, gain, 0.05 * gain);
    // Without the compensation the same problem is solved worse (the test is not trivial).
    DirectAlignConfig off;
    off.photometric.estimate_brightness = false;
    auto r_off = alignDirect(s.ref, s.cur, s.cam, s.pts, SE3d(), off);
    const double err_off = r_off.ok() ? transErr(r_off->T_ref_cur, s.T_ref_cur) : 1e9;
    std::printf("  without compensation: trans err %.4f m\n", err_off);
    EXPECT_GT(err_off, transErr(r->T_ref_cur, s.T_ref_cur));
  }
}

TEST(VisionDirectAlign, BadInputIsAnError) {
  AlignScene s;
  EXPECT_FALSE(alignDirect(s.ref, s.cur, s.cam, {}, SE3d()).ok());
  auto small = *ImagePyramid::create(GrayImage(160, 120, 100), 3);
  EXPECT_FALSE(alignDirect(s.ref, small, s.cam, s.pts, SE3d()).ok());
  CameraIntrinsics bad = s.cam;
  bad.fx = 0.0;
  EXPECT_FALSE(alignDirect(s.ref, s.cur, bad, s.pts, SE3d()).ok());
}

}  // namespace
}  // namespace lvi::vision
