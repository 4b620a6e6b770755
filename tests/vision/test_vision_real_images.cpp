// Direct alignment on real images (../shared/data/images, see its README for the intrinsics):
// the KITTI stereo baseline, stereo depth against KITTI's disparity map, the five KITTI frames,
// the RGB-D frames against their poses and the TUM RGB-D pair (forward/backward consistency).
// Skipped without LVI_DATA_DIR.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "lvi/io/image_io.hpp"
#include "lvi/vision/direct_align.hpp"
#include "lvi/vision/stereo_depth.hpp"
#include "lvi/vision/visual_map.hpp"
#include "lvi_test/data.hpp"

#ifdef LVI_TEST_WITH_OPENCV
#include <opencv2/imgcodecs.hpp>
#endif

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

// Stereo depth (Eq. S1) on the KITTI pair against the given disparity map (8-bit, integer px),
// then the first KITTI frame aligned with the stereo points instead of the map's: the same
// motion within 2 cm and 0.1°.
TEST(VisionRealImages, KittiStereoDepthMatchesDisparityMap) {
  const auto dir = LVI_REQUIRE_DATA("images/kitti_stereo");
  const GrayImage left = load(dir / "left.png"), right = load(dir / "right.png"),
                  disp = load(dir / "disparity_left.png"),
                  next = load(dir.parent_path() / "kitti_seq" / "000001.png");
  ASSERT_FALSE(left.empty() || right.empty() || disp.empty() || next.empty());
  auto l = ImagePyramid::create(left, 5);
  auto r = ImagePyramid::create(right, 1);
  auto n = ImagePyramid::create(next, 5);
  ASSERT_TRUE(l.ok() && r.ok() && n.ok());
  const auto px = selectGradientPixels(l->level(0), 8, 8.0, 8);
  auto m = matchStereoPoints(l->level(0), r->level(0), kittiCamera(), kKittiBaseline, px);
  ASSERT_TRUE(m.ok()) << m.status().toString();
  std::vector<double> err;
  std::vector<Eigen::Vector3d> pts;
  for (const auto& sp : *m) {
    const double d = disp.at(sp.pixel.x(), sp.pixel.y());
    if (sp.disparity >= 5.0) pts.push_back(sp.p_left);  // as kittiPoints: z < ~80 m
    if (d >= 5.0) err.push_back(std::abs(sp.disparity - d));
  }
  ASSERT_GT(err.size(), 200u);
  std::sort(err.begin(), err.end());
  const double within1 =
      static_cast<double>(std::upper_bound(err.begin(), err.end(), 1.0) - err.begin()) / err.size();
  auto a_map = alignDirect(*l, *n, kittiCamera(), kittiPoints(l->level(0), disp, 8), SE3d());
  auto a_st = alignDirect(*l, *n, kittiCamera(), pts, SE3d());
  ASSERT_TRUE(a_map.ok() && a_st.ok());
  const Eigen::Vector3d t = a_st->T_ref_cur.translation();
  const double dt = (a_st->T_ref_cur.translation() - a_map->T_ref_cur.translation()).norm();
  const double dr = a_st->T_ref_cur.so3().minus(a_map->T_ref_cur.so3()).norm() * 180 / M_PI;
  std::printf("KITTI stereo depth: %zu pixels, %zu matched, %zu with map disparity: |d - d_map| "
              "median %.2f px, %.1f %% within 1 px; frame 1 with stereo points t_0_1 = (%.3f %.3f "
              "%.3f) m, vs map points %.4f m %.3f deg\n",
              px.size(), m->size(), err.size(), err[err.size() / 2], 100 * within1, t.x(), t.y(),
              t.z(), dt, dr);
  EXPECT_GT(m->size(), 0.4 * px.size());
  EXPECT_LT(err[err.size() / 2], 0.7);
  EXPECT_GT(within1, 0.8);
  EXPECT_LT(dt, 0.02);
  EXPECT_LT(dr, 0.1);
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

// Points at gradient pixels (one per cell × cell block) with valid depth z = raw / scale in
// [0.3, 6] m, away from depth edges: every depth within ±`edge_win` px must be within
// `edge_rel` · z (a patch across a silhouette mixes two depths and breaks under parallax).
std::vector<Eigen::Vector3d> depthPoints(const ImageF& img, const std::vector<std::uint16_t>& depth,
                                         int w, double scale, const CameraIntrinsics& cam, int cell,
                                         int edge_win, double edge_rel) {
  std::vector<Eigen::Vector3d> pts;
  const int h = static_cast<int>(depth.size()) / w;
  for (const auto& px : selectGradientPixels(img, cell, 8.0, 8)) {
    const double z = depth[static_cast<std::size_t>(px.y()) * w + px.x()] / scale;
    if (z < 0.3 || z > 6.0) continue;
    bool ok = true;
    for (int dv = -edge_win; dv <= edge_win && ok; ++dv)
      for (int du = -edge_win; du <= edge_win && ok; ++du) {
        const int u = px.x() + du, v = px.y() + dv;
        if (u < 0 || v < 0 || u >= w || v >= h) {
          ok = false;
          break;
        }
        const double zz = depth[static_cast<std::size_t>(v) * w + u] / scale;
        ok = std::abs(zz - z) <= edge_rel * z;
      }
    if (!ok) continue;
    pts.push_back(z * Eigen::Vector3d((px.x() - cam.cx) / cam.fx, (px.y() - cam.cy) / cam.fy, 1.0));
  }
  return pts;
}

// Mean level-0 NCC of the reference points' patches (warped at T_warp) in `cur` at poses T_a and
// T_b, over the patches in view at both; `good_*` count NCC > 0.8.
struct NccCompare {
  double mean_a = 0, mean_b = 0;
  int n = 0, good_a = 0, good_b = 0;
};
NccCompare compareNcc(const ImageF& ref, const ImageF& cur, const CameraIntrinsics& cam,
                      const std::vector<Eigen::Vector3d>& pts, const SE3d& T_warp, const SE3d& T_a,
                      const SE3d& T_b) {
  std::vector<PatchTerm> terms;
  std::vector<float> buf(pts.size() * 64);
  for (const auto& p : pts) {
    Eigen::Vector2d uv;
    Eigen::Matrix2d A;
    float* q = buf.data() + terms.size() * 64;
    if (!project(cam, p, &uv) || !affineWarp(cam, SE3d(), uv, T_warp, p, Eigen::Vector3d::Zero(), &A) ||
        !extractPatch(ref, uv, 8, Eigen::Matrix2d::Identity(), q))
      continue;
    PatchTerm t;
    t.p_world = p;
    t.reference = q;
    t.A_cur_ref = A;
    terms.push_back(t);
  }
  PhotometricConfig pc;
  pc.min_ncc = -1.0;
  PhotometricSystem sa, sb;
  PhotometricScratch scratch;
  buildPhotometricSystem(cur, cam, T_a, SE3d(), terms, pc, AffineBrightness{}, &sa, &scratch);
  buildPhotometricSystem(cur, cam, T_b, SE3d(), terms, pc, AffineBrightness{}, &sb, &scratch);
  NccCompare c;
  for (std::size_t k = 0; k < terms.size(); ++k) {
    if (sa.status[k] != PatchStatus::kUsed || sb.status[k] != PatchStatus::kUsed) continue;
    c.mean_a += sa.ncc[k];
    c.mean_b += sb.ncc[k];
    c.good_a += sa.ncc[k] > 0.8f;
    c.good_b += sb.ncc[k] > 0.8f;
    ++c.n;
  }
  if (c.n > 0) {
    c.mean_a /= c.n;
    c.mean_b /= c.n;
  }
  return c;
}

double rotDeg(const SE3d& a, const SE3d& b) { return a.so3().minus(b.so3()).norm() * 180 / M_PI; }
double transM(const SE3d& a, const SE3d& b) { return (a.translation() - b.translation()).norm(); }

// Consecutive RGB-D frames against pose.txt (T_world_cam as tx ty tz qx qy qz qw). The frames are
// 4–25° and 0.2–0.7 m apart, beyond a direct method's basin from identity, so each alignment starts
// from the given relative pose perturbed by 1.9° and 5 cm. Symmetric alignment (both frames'
// depth, depth-edge points, docs/vision.md §6) must land within 1.2° and 4 cm of the given pose on
// all four pairs and improve on the start; the one-directional alignment is printed for
// comparison. The given poses are not exact: on every pair the estimate's patches match better
// (higher mean NCC at level 0) than at the given pose.
TEST(VisionRealImages, RgbdFramesAgainstTheirPoses) {
  const auto dir = LVI_REQUIRE_DATA("images/rgbd_5frames");
  std::ifstream pf(dir / "pose.txt");
  std::vector<SE3d> poses;
  double v[7];
  while (pf >> v[0] >> v[1] >> v[2] >> v[3] >> v[4] >> v[5] >> v[6])
    poses.emplace_back(Eigen::Quaterniond(v[6], v[3], v[4], v[5]), Eigen::Vector3d(v[0], v[1], v[2]));
  ASSERT_EQ(poses.size(), 5u);
  const auto cam = CameraIntrinsics::pinhole(640, 480, 518.0, 519.0, 325.5, 253.5);
  std::vector<ImagePyramid> pyr;
  std::vector<std::vector<std::uint16_t>> depth(5);
  int w = 0, h = 0;
  for (int i = 1; i <= 5; ++i) {
    auto p = ImagePyramid::create(load(dir / "color" / (std::to_string(i) + ".png")), 4);
    ASSERT_TRUE(p.ok());
    pyr.push_back(std::move(*p));
    ASSERT_TRUE(readPgm16(dir / "depth" / (std::to_string(i) + ".pgm"), &w, &h, &depth[i - 1]));
  }
  for (int i = 1; i <= 4; ++i) {
    const ImagePyramid& ref = pyr[i - 1];
    const ImagePyramid& cur = pyr[i];
    const SE3d T_gt = poses[i - 1].inverse() * poses[i];
    const SE3d init(T_gt.so3() * SO3d::exp(Eigen::Vector3d(0.02, -0.025, 0.01)),
                    T_gt.translation() + Eigen::Vector3d(0.03, -0.03, 0.03));
    const double rot0 = rotDeg(init, T_gt), tr0 = transM(init, T_gt);
    // One direction, the previous selection (8-px cells, no depth-edge test): for comparison.
    const auto pts_old = depthPoints(ref.level(0), depth[i - 1], w, 1000.0, cam, 8, 0, 0.0);
    auto r1 = alignDirect(ref, cur, cam, pts_old, init);
    ASSERT_TRUE(r1.ok()) << r1.status().toString();
    // Symmetric, depth-edge points.
    const auto pts_ref = depthPoints(ref.level(0), depth[i - 1], w, 1000.0, cam, 6, 3, 0.05);
    const auto pts_cur = depthPoints(cur.level(0), depth[i], w, 1000.0, cam, 6, 3, 0.05);
    auto r = alignDirectSymmetric(ref, cur, cam, pts_ref, pts_cur, init);
    ASSERT_TRUE(r.ok()) << r.status().toString();
    const double rot = rotDeg(r->T_ref_cur, T_gt), tr = transM(r->T_ref_cur, T_gt);
    const NccCompare ncc =
        compareNcc(ref.level(0), cur.level(0), cam, pts_ref, T_gt, T_gt, r->T_ref_cur);
    std::printf("RGB-D %d->%d: gt motion %.3f m %.2f deg; start error %.3f m %.2f deg; one-way "
                "error %.4f m %.3f deg (%zu points, %d used); symmetric error %.4f m %.3f deg "
                "(%zu + %zu points, %d used, |r| %.2f); level-0 NCC over %d patches: given pose "
                "%.3f (%d > 0.8), estimate %.3f (%d > 0.8)\n",
                i, i + 1, T_gt.translation().norm(), T_gt.so3().log().norm() * 180 / M_PI, tr0, rot0,
                transM(r1->T_ref_cur, T_gt), rotDeg(r1->T_ref_cur, T_gt), pts_old.size(),
                r1->patches_used, tr, rot, pts_ref.size(), pts_cur.size(), r->patches_used,
                r->mean_abs_residual, ncc.n, ncc.mean_a, ncc.good_a, ncc.mean_b, ncc.good_b);
    EXPECT_LT(rot, 1.2) << "pair " << i;
    EXPECT_LT(tr, 0.04) << "pair " << i;
    EXPECT_LT(rot, rot0) << "pair " << i;
    EXPECT_LT(tr, tr0) << "pair " << i;
    EXPECT_GT(ncc.mean_b, ncc.mean_a) << "pair " << i;
  }
}

#ifdef LVI_TEST_WITH_OPENCV
// 16-bit depth PNG (TUM: raw / 5000 = m).
bool readDepthPng16(const std::filesystem::path& p, int* w, std::vector<std::uint16_t>* out) {
  const cv::Mat m = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  if (m.empty() || m.type() != CV_16UC1) return false;
  *w = m.cols;
  out->assign(m.ptr<std::uint16_t>(0), m.ptr<std::uint16_t>(0) + m.total());
  return true;
}

// The TUM fr1 pair (no pose given): from identity, the one-way alignments in both directions
// (each with its own frame's depth) must agree with each other and with the symmetric alignment
// within 1 cm and 0.3°, and the estimate must match the patches better than identity does.
TEST(VisionRealImages, TumRgbdPairForwardBackwardAgree) {
  const auto dir = LVI_REQUIRE_DATA("images/tum_rgbd_pair");
  const auto cam = CameraIntrinsics::pinhole(640, 480, 520.9, 521.0, 325.1, 249.7);
  auto a = ImagePyramid::create(load(dir / "1.png"), 4);
  auto b = ImagePyramid::create(load(dir / "2.png"), 4);
  ASSERT_TRUE(a.ok() && b.ok());
  int w = 0;
  std::vector<std::uint16_t> da, db;
  ASSERT_TRUE(readDepthPng16(dir / "1_depth.png", &w, &da));
  ASSERT_TRUE(readDepthPng16(dir / "2_depth.png", &w, &db));
  const auto pa = depthPoints(a->level(0), da, w, 5000.0, cam, 6, 3, 0.05);
  const auto pb = depthPoints(b->level(0), db, w, 5000.0, cam, 6, 3, 0.05);
  ASSERT_GT(pa.size(), 200u);
  ASSERT_GT(pb.size(), 200u);
  auto f = alignDirect(*a, *b, cam, pa, SE3d());
  auto r = alignDirect(*b, *a, cam, pb, SE3d());
  auto s = alignDirectSymmetric(*a, *b, cam, pa, pb, SE3d());
  ASSERT_TRUE(f.ok() && r.ok() && s.ok());
  const SE3d fw = f->T_ref_cur, bw = r->T_ref_cur.inverse(), sy = s->T_ref_cur;
  const NccCompare ncc = compareNcc(a->level(0), b->level(0), cam, pa, sy, SE3d(), sy);
  const Eigen::Vector3d t = sy.translation();
  std::printf("TUM pair: symmetric t_1_2 = (%.4f %.4f %.4f) m, rotation %.3f deg (%zu + %zu points, "
              "%d used, |r| %.2f); forward vs inverse backward %.4f m %.3f deg; symmetric vs "
              "forward %.4f m %.3f deg, vs backward %.4f m %.3f deg; level-0 NCC over %d patches: "
              "identity %.3f, estimate %.3f\n",
              t.x(), t.y(), t.z(), sy.so3().log().norm() * 180 / M_PI, pa.size(), pb.size(),
              s->patches_used, s->mean_abs_residual, transM(fw, bw), rotDeg(fw, bw), transM(sy, fw),
              rotDeg(sy, fw), transM(sy, bw), rotDeg(sy, bw), ncc.n, ncc.mean_a, ncc.mean_b);
  EXPECT_LT(transM(fw, bw), 0.01);
  EXPECT_LT(rotDeg(fw, bw), 0.3);
  EXPECT_LT(transM(sy, fw), 0.01);
  EXPECT_LT(rotDeg(sy, fw), 0.3);
  EXPECT_GT(ncc.mean_b, ncc.mean_a);
}
#endif

}  // namespace
}  // namespace lvi::vision
