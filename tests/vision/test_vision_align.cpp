// Two-view direct alignment on rendered images with exact depth: the convergence basin over
// initial pose perturbations (one-way and symmetric), the robustness to exposure (gain/offset)
// changes, and stereo depth on a rendered rectified pair.
#include <cmath>
#include <algorithm>
#include <cstdio>

#include <gtest/gtest.h>

#include "lvi/vision/stereo_depth.hpp"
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
  std::vector<Eigen::Vector3d> pts, pts_cur;  // depth points of ref / cur (own camera frames)
  AlignScene(double gain = 1.0, double offset = 0.0) {
    ref_img = test::renderView(*world, cam, T_world_ref, 1.0, 1.0, 1);
    cur_img = test::renderView(*world, cam, T_world_ref * T_ref_cur, 1.0, 1.0, 2);
    for (auto& v : cur_img.data)
      v = static_cast<std::uint8_t>(std::clamp(std::lround(gain * v + offset), 0l, 255l));
    ref = *ImagePyramid::create(ref_img, 3);
    cur = *ImagePyramid::create(cur_img, 3);
    pts = test::depthPoints(*world, cam, T_world_ref, ref.level(0));
    pts_cur = test::depthPoints(*world, cam, T_world_ref * T_ref_cur, cur.level(0));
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

// Symmetric alignment (both views' depth): exact from identity; inside the basin that one-way
// alignment must cover (ConvergenceBasin) every start converges; over the cells reported it
// converges from at least 70 % of the starts. With exact depth and no occlusion it is no better
// than one-way alignment here (both printed); it pays on real RGB-D frames
// (test_vision_real_images).
TEST(VisionDirectAlign, SymmetricUsesBothDepths) {
  AlignScene s;
  ASSERT_GT(s.pts_cur.size(), 200u);
  auto r0 = alignDirectSymmetric(s.ref, s.cur, s.cam, s.pts, s.pts_cur, SE3d());
  ASSERT_TRUE(r0.ok()) << r0.status().toString();
  std::printf("symmetric, identity start: %d used, rot err %.4f deg, trans err %.4f m\n",
              r0->patches_used, rotErrDeg(r0->T_ref_cur, s.T_ref_cur),
              transErr(r0->T_ref_cur, s.T_ref_cur));
  EXPECT_LT(rotErrDeg(r0->T_ref_cur, s.T_ref_cur), 0.05);
  EXPECT_LT(transErr(r0->T_ref_cur, s.T_ref_cur), 0.01);
  const Eigen::Vector3d axes[] = {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0),
                                  Eigen::Vector3d(0, 0, 1)};
  const std::pair<double, double> cells[] = {{1.5, 0.1}, {3.0, 0.0}, {3.0, 0.2}, {6.0, 0.5}};
  int ok_sym = 0, total = 0;
  for (const auto& [rd, tm] : cells) {
    int one = 0, sym = 0;
    for (const auto& a : axes) {
      for (int sign : {1, -1}) {
        const Eigen::Vector3d w = sign * rd * M_PI / 180.0 * a;
        const Eigen::Vector3d t = -sign * tm * Eigen::Vector3d(a.z(), a.x(), a.y()).normalized();
        const SE3d init(s.T_ref_cur.so3() * SO3d::exp(w), s.T_ref_cur.translation() + t);
        auto good = [&](const Expected<DirectAlignResult>& r) {
          return r.ok() && rotErrDeg(r->T_ref_cur, s.T_ref_cur) < 0.1 &&
                 transErr(r->T_ref_cur, s.T_ref_cur) < 0.02;
        };
        one += good(alignDirect(s.ref, s.cur, s.cam, s.pts, init)) ? 1 : 0;
        sym += good(alignDirectSymmetric(s.ref, s.cur, s.cam, s.pts, s.pts_cur, init)) ? 1 : 0;
      }
    }
    std::printf("basin: rot %4.1f deg, trans %4.2f m: one-way %d/6, symmetric %d/6\n", rd, tm, one, sym);
    if (rd <= 3.0 && tm <= 0.1) {
      EXPECT_EQ(sym, 6) << "rot " << rd << " deg, trans " << tm << " m";
    }
    ok_sym += sym;
    total += 6;
  }
  EXPECT_GE(ok_sym, 0.7 * total);
  EXPECT_FALSE(alignDirectSymmetric(s.ref, s.cur, s.cam, s.pts, {}, SE3d()).ok());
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

// Stereo depth (Eq. S1) on a rendered rectified pair (0.3 m baseline, the room at 3–7 m:
// disparities 10–25 px) against the ray-cast depth: most gradient pixels matched, median depth
// error below 2 %, 95 % below 8 %; bad input is an error.
TEST(VisionStereoDepth, MatchesRenderedPair) {
  auto world = test::makeRoom();
  const CameraIntrinsics cam = test::smallCamera();
  const SE3d T_world_left = test::forwardCamera({0.0, 0.0, 0.0});
  const double b = 0.3;
  const SE3d T_world_right = T_world_left * SE3d(SO3d(), Eigen::Vector3d(b, 0.0, 0.0));
  auto left = *ImagePyramid::create(test::renderView(*world, cam, T_world_left, 1.0, 1.0, 1), 1);
  auto right = *ImagePyramid::create(test::renderView(*world, cam, T_world_right, 1.0, 1.0, 2), 1);
  const auto px = selectGradientPixels(left.level(0), 6, 4.0, 4);
  StereoMatchConfig cfg;
  cfg.max_disparity = 60.0;
  auto m = matchStereoPoints(left.level(0), right.level(0), cam, b, px, cfg);
  ASSERT_TRUE(m.ok()) << m.status().toString();
  std::vector<double> rel;
  for (const auto& sp : *m) {
    const Eigen::Vector3d ray = unproject(cam, Eigen::Vector2d(sp.pixel.x(), sp.pixel.y()));
    auto hit = world->raycast(T_world_left.translation(), T_world_left.so3() * ray, 100.0);
    if (!hit) continue;
    const double z = (T_world_left.inverse() * hit->p_world).z();
    rel.push_back(std::abs(sp.p_left.z() - z) / z);
  }
  ASSERT_GT(rel.size(), 10u);
  std::sort(rel.begin(), rel.end());
  const double med = rel[rel.size() / 2], p95 = rel[rel.size() * 95 / 100];
  std::printf("stereo: %zu pixels, %zu matched, depth error median %.2f %%, 95th percentile %.2f %%\n",
              px.size(), m->size(), 100 * med, 100 * p95);
  EXPECT_GT(m->size(), 0.5 * px.size());
  EXPECT_LT(med, 0.02);
  EXPECT_LT(p95, 0.08);
  EXPECT_FALSE(matchStereoPoints(left.level(0), right.level(0), cam, 0.0, px).ok());
  CameraIntrinsics distorted = cam;
  distorted.model = DistortionModel::kRadialTangential;
  EXPECT_FALSE(matchStereoPoints(left.level(0), right.level(0), distorted, b, px).ok());
  const ImageF small(160, 120, 0.0f);
  EXPECT_FALSE(matchStereoPoints(left.level(0), small, cam, b, px).ok());
  StereoMatchConfig bad;
  bad.max_disparity = 2.0;
  EXPECT_FALSE(matchStereoPoints(left.level(0), right.level(0), cam, b, px, bad).ok());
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
