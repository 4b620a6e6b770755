// The photometric residual (Eq. V2), its analytic Jacobian (Eq. V3) against numeric differences
// and ceres::Jet, bilinear sampling, pyramids, brightness fitting, reference selection and the
// affine warp.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/vision/exposure.hpp"
#include "lvi/vision/image_pyramid.hpp"
#include "lvi/vision/photometric_residual.hpp"
#include "lvi/vision/photometric_system.hpp"
#include "lvi/vision/visual_map.hpp"

#ifdef LVI_TEST_WITH_CERES
#include <ceres/jet.h>
#endif

namespace lvi::vision {
namespace {

ImageF smoothImage(int w, int h) {
  ImageF img(w, h);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u)
      img.at(u, v) = static_cast<float>(128.0 + 50.0 * std::sin(0.21 * u + 0.3) * std::cos(0.17 * v) +
                                        30.0 * std::sin(0.05 * (u + 2 * v)));
  return img;
}

TEST(VisionBilinear, ValueAndGradientMatchNumericDifferences) {
  const ImageF img = smoothImage(64, 48);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> U(2.0, 60.0), V(2.0, 44.0), F(0.2, 0.8);
  for (int i = 0; i < 50; ++i) {
    const double u = std::floor(U(rng)) + F(rng), v = std::floor(V(rng)) + F(rng);
    double val;
    Eigen::Vector2d g;
    ASSERT_TRUE(sampleBilinear<double>(img, u, v, &val, &g));
    const double h = 1e-6;
    double a, b;
    sampleBilinear<double>(img, u + h, v, &a);
    sampleBilinear<double>(img, u - h, v, &b);
    EXPECT_NEAR(g.x(), (a - b) / (2 * h), 1e-5);
    sampleBilinear<double>(img, u, v + h, &a);
    sampleBilinear<double>(img, u, v - h, &b);
    EXPECT_NEAR(g.y(), (a - b) / (2 * h), 1e-5);
  }
  // At pixel centres the value is the pixel.
  double val;
  ASSERT_TRUE(sampleBilinear<double>(img, 10.0, 7.0, &val));
  EXPECT_NEAR(val, img.at(10, 7), 1e-9);
}

TEST(VisionBilinear, RefusesOutsideAndNaN) {
  const ImageF img = smoothImage(16, 16);
  double v = -1;
  EXPECT_FALSE(sampleBilinear<double>(img, -0.01, 3.0, &v));
  EXPECT_FALSE(sampleBilinear<double>(img, 3.0, 15.0, &v));
  EXPECT_FALSE(sampleBilinear<double>(img, std::nan(""), 3.0, &v));
  EXPECT_EQ(v, -1);
  EXPECT_TRUE(sampleBilinear<double>(img, 14.99, 14.99, &v));
}

TEST(VisionPyramid, LevelsAverageAndIntrinsicsFollow) {
  GrayImage g(64, 48);
  for (int v = 0; v < 48; ++v)
    for (int u = 0; u < 64; ++u) g.at(u, v) = static_cast<std::uint8_t>((u * 3 + v * 5) % 256);
  auto p = ImagePyramid::create(g, 3);
  ASSERT_TRUE(p.ok());
  ASSERT_EQ(p->numLevels(), 3);
  EXPECT_EQ(p->level(2).width, 16);
  EXPECT_EQ(p->level(2).height, 12);
  EXPECT_FLOAT_EQ(p->level(1).at(3, 2),
                  0.25f * (g.at(6, 4) + g.at(7, 4) + g.at(6, 5) + g.at(7, 5)));
  EXPECT_FALSE(ImagePyramid::create(g, 4).ok());  // 8 x 6 top level
  EXPECT_FALSE(ImagePyramid::create(GrayImage(), 2).ok());
  // A 3-D point projects at level l where the level-0 pixel maps to.
  const auto cam = CameraIntrinsics::pinhole(64, 48, 50, 52, 31.2, 23.9);
  const Eigen::Vector3d p_cam(0.3, -0.2, 2.0);
  Eigen::Vector2d uv0, uv2;
  ASSERT_TRUE(project(cam, p_cam, &uv0));
  ASSERT_TRUE(project(levelIntrinsics(cam, 2), p_cam, &uv2));
  EXPECT_NEAR((uv2 - toLevel(uv0, 2)).norm(), 0.0, 1e-12);
}

struct PatchFixture {
  ImageF img = smoothImage(200, 150);
  CameraIntrinsics cam = [] {
    auto c = CameraIntrinsics::pinhole(200, 150, 160, 158, 99.3, 74.6);
    c.model = DistortionModel::kRadialTangential;
    c.dist = {-0.05, 0.01, 1e-4, -2e-4};
    return c;
  }();
  SE3d T_imu_cam = SE3d(SO3d::exp(Eigen::Vector3d(0.02, -0.01, 0.03)), Eigen::Vector3d(0.1, 0.05, -0.02));
  SO3d R = SO3d::exp(Eigen::Vector3d(0.1, -0.2, 0.05));
  Eigen::Vector3d p = Eigen::Vector3d(0.3, -0.1, 0.2);
  std::vector<float> ref = std::vector<float>(64);
  Eigen::Matrix2d A = (Eigen::Matrix2d() << 1.1, 0.05, -0.03, 0.95).finished();
  Eigen::Vector3d p_world;
  PatchFixture() {
    // A world point 3 m in front of the camera, slightly off-centre.
    const SE3d T_world_cam = SE3d(R, p) * T_imu_cam;
    p_world = T_world_cam * Eigen::Vector3d(0.2, -0.15, 3.0);
    for (int k = 0; k < 64; ++k) ref[k] = static_cast<float>(100 + k);
  }
  PatchResidual residual() const {
    return PatchResidual(&img, &cam, T_imu_cam.inverse(), p_world, ref.data(), 8, A, 1.2, -7.0);
  }
};

TEST(VisionPatchResidual, AnalyticJacobianMatchesNumericDifferences) {
  PatchFixture f;
  const PatchResidual res = f.residual();
  std::vector<double> r(64);
  Eigen::Matrix<double, Eigen::Dynamic, 6> J(64, 6);
  ASSERT_TRUE(res.evaluate(f.R, f.p, r.data(), &J));
  // The templated path gives the same residuals.
  std::vector<double> r2(64);
  ASSERT_TRUE(res(f.R, f.p, r2.data()));
  for (int k = 0; k < 64; ++k) EXPECT_NEAR(r[k], r2[k], 1e-9);
  // Central differences on the pose: R · Exp(δθ), p + δp.
  const double h = 1e-6;
  Eigen::Matrix<double, Eigen::Dynamic, 6> Jn(64, 6);
  for (int i = 0; i < 6; ++i) {
    Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
    d(i) = h;
    std::vector<double> rp(64), rm(64);
    ASSERT_TRUE(res(f.R.plus(d.head<3>()), Eigen::Vector3d(f.p + d.tail<3>()), rp.data()));
    ASSERT_TRUE(res(f.R.plus(-d.head<3>()), Eigen::Vector3d(f.p - d.tail<3>()), rm.data()));
    for (int k = 0; k < 64; ++k) Jn(k, i) = (rp[k] - rm[k]) / (2 * h);
  }
  const double scale = Jn.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 1.0);  // the patch sees gradient: the check is not trivial
  EXPECT_LT((J - Jn).cwiseAbs().maxCoeff(), 1e-5 * scale) << "analytic\n" << J.topRows(3) << "\nnumeric\n" << Jn.topRows(3);
}

TEST(VisionPatchResidual, FloatAgreesWithDouble) {
  PatchFixture f;
  const PatchResidual res = f.residual();
  std::vector<double> rd(64);
  std::vector<float> rf(64);
  ASSERT_TRUE(res(f.R, f.p, rd.data()));
  ASSERT_TRUE(res(f.R.cast<float>(), Eigen::Vector3f(f.p.cast<float>()), rf.data()));
  for (int k = 0; k < 64; ++k) EXPECT_NEAR(rd[k], rf[k], 0.05);
}

#ifdef LVI_TEST_WITH_CERES
TEST(VisionPatchResidual, JetDerivativesEqualAnalyticJacobian) {
  PatchFixture f;
  const PatchResidual res = f.residual();
  using Jet = ceres::Jet<double, 6>;
  Eigen::Matrix<Jet, 3, 1> dth, dp;
  for (int i = 0; i < 3; ++i) {
    dth(i) = Jet(0.0, i);
    dp(i) = Jet(0.0, 3 + i);
  }
  const SO3<Jet> Rj = f.R.cast<Jet>() * SO3<Jet>::exp(dth);
  const Eigen::Matrix<Jet, 3, 1> pj = f.p.cast<Jet>() + dp;
  std::vector<Jet> rj(64);
  ASSERT_TRUE(res(Rj, pj, rj.data()));
  std::vector<double> r(64);
  Eigen::Matrix<double, Eigen::Dynamic, 6> J(64, 6);
  ASSERT_TRUE(res.evaluate(f.R, f.p, r.data(), &J));
  for (int k = 0; k < 64; ++k) {
    EXPECT_NEAR(rj[k].a, r[k], 1e-9);
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(rj[k].v(i), J(k, i), 1e-7 * (1 + std::abs(J(k, i))));
  }
}
#endif

TEST(VisionPatchResidual, OutOfImageOrBehindCameraIsRefused) {
  PatchFixture f;
  f.p_world = (SE3d(f.R, f.p) * f.T_imu_cam) * Eigen::Vector3d(0, 0, -2.0);  // behind
  std::vector<double> r(64);
  EXPECT_FALSE(f.residual()(f.R, f.p, r.data()));
  f.p_world = (SE3d(f.R, f.p) * f.T_imu_cam) * Eigen::Vector3d(1.95, 0, 3.0);  // beyond the edge
  EXPECT_FALSE(f.residual()(f.R, f.p, r.data()));
}

TEST(VisionPhotometricSystem, NormalEquationsEqualStackedJacobian) {
  PatchFixture f;
  const PatchResidual res = f.residual();
  // The reference equals the image under (α, β) = (1, 0) plus known residual 3: then the system
  // with estimation off must hold H = Σ JᵀJ/σ², b = Σ Jᵀr/σ².
  std::vector<double> r(64);
  Eigen::Matrix<double, Eigen::Dynamic, 6> J(64, 6);
  PatchTerm t;
  t.p_world = f.p_world;
  t.reference = f.ref.data();
  t.A_cur_ref = f.A;
  PhotometricConfig cfg;
  cfg.estimate_brightness = false;
  cfg.huber_delta = 0.0;
  cfg.sigma = 2.0;
  cfg.min_ncc = -1.0;  // the synthetic reference is not a view of the image: no gate
  PhotometricSystem sys;
  PhotometricScratch scratch;
  AffineBrightness ab{1.2, -7.0};
  buildPhotometricSystem(f.img, f.cam, SE3d(f.R, f.p), f.T_imu_cam, {t}, cfg, ab, &sys, &scratch);
  ASSERT_TRUE(res.evaluate(f.R, f.p, r.data(), &J));
  const Eigen::Map<Eigen::VectorXd> rv(r.data(), 64);
  EXPECT_EQ(sys.num_residuals, 64);
  EXPECT_LT((sys.H - J.transpose() * J / 4.0).norm(), 1e-6 * sys.H.norm());
  EXPECT_LT((sys.b - J.transpose() * rv / 4.0).norm(), 1e-6 * (1 + sys.b.norm()));
  EXPECT_NEAR(sys.chi2, rv.squaredNorm() / 4.0, 1e-6 * sys.chi2);
}

TEST(VisionExposure, AffineFitRecoversGainAndOffset) {
  std::vector<float> Q(100), I(100);
  for (int k = 0; k < 100; ++k) {
    Q[k] = static_cast<float>(20 + 2 * k);
    I[k] = static_cast<float>(1.7 * Q[k] - 12.0);
  }
  AffineBrightness ab;
  ASSERT_TRUE(fitAffineBrightness(I.data(), Q.data(), nullptr, 100, &ab));
  EXPECT_NEAR(ab.alpha, 1.7, 1e-6);
  EXPECT_NEAR(ab.beta, -12.0, 1e-4);
  EXPECT_NEAR(ab.normalise(ab.apply(42.0)), 42.0, 1e-9);
  std::vector<float> flat(100, 50.0f);
  EXPECT_FALSE(fitAffineBrightness(I.data(), flat.data(), nullptr, 100, &ab));  // no spread
}

TEST(VisionExposure, NccIsInvariantToGainAndOffset) {
  std::vector<float> a(64), b(64);
  for (int k = 0; k < 64; ++k) {
    a[k] = static_cast<float>(std::sin(0.3 * k) * 40 + 100);
    b[k] = 2.0f * a[k] + 13.0f;
  }
  EXPECT_NEAR(normalisedCrossCorrelation(a.data(), b.data(), 64), 1.0, 1e-6);
  for (int k = 0; k < 64; ++k) b[k] = -a[k];
  EXPECT_NEAR(normalisedCrossCorrelation(a.data(), b.data(), 64), -1.0, 1e-6);
}

TEST(VisionVisualMap, ReferenceIsTheNearestViewingAngle) {
  VisualMap map;
  VisualPoint pt;
  pt.p_world = Eigen::Vector3d(5, 0, 0);
  for (double yaw : {-0.6, 0.0, 0.4, 0.9}) {
    PatchObservation o;
    o.view_dir_world = Eigen::Vector3d(-std::cos(yaw), std::sin(yaw), 0);
    pt.observations.push_back(o);
  }
  // A camera at yaw 0.35 from the point sees it closest to the 0.4 observation.
  const Eigen::Vector3d cam = pt.p_world + 4.0 * Eigen::Vector3d(-std::cos(0.35), std::sin(0.35), 0);
  EXPECT_EQ(VisualMap::referenceIndex(pt, cam), 2);
  const Eigen::Vector3d cam2 = pt.p_world + 4.0 * Eigen::Vector3d(-std::cos(-0.5), std::sin(-0.5), 0);
  EXPECT_EQ(VisualMap::referenceIndex(pt, cam2), 0);
  map.addPoint(pt);
  PatchObservation near;
  near.view_dir_world = Eigen::Vector3d(-1, 0.01, 0).normalized();
  EXPECT_FALSE(map.addObservation(0, near));  // within new_observation_angle of yaw 0
}

TEST(VisionVisualMap, AffineWarpMatchesThePlaneHomography) {
  const auto cam = CameraIntrinsics::pinhole(640, 480, 500, 500, 319.5, 239.5);
  // A plane x_w = 5 (normal −x) seen from two cameras looking along +x.
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const SE3d T_ref(SO3d(Eigen::Quaterniond(R)), Eigen::Vector3d::Zero());
  const SE3d T_cur = SE3d(SO3d::exp(Eigen::Vector3d(0.0, 0.0, 0.3)), Eigen::Vector3d(1.0, 0.5, 0.1)) * T_ref;
  const Eigen::Vector3d p_world(5.0, 0.4, -0.3);
  Eigen::Vector2d uv_ref;
  ASSERT_TRUE(project(cam, Eigen::Vector3d(T_ref.inverse() * p_world), &uv_ref));
  Eigen::Matrix2d A;
  ASSERT_TRUE(affineWarp(cam, T_ref, uv_ref, T_cur, p_world, Eigen::Vector3d(-1, 0, 0), &A));
  // Transfer of a pixel 3 px away through the exact plane vs the affine prediction.
  const Eigen::Vector2d d(3.0, -2.0);
  const Eigen::Vector3d ray = unproject(cam, Eigen::Vector2d(uv_ref + d));
  const Eigen::Vector3d o = T_ref.translation();
  const Eigen::Vector3d dir = T_ref.so3() * ray;
  const Eigen::Vector3d hit = o + (5.0 - o.x()) / dir.x() * dir;
  Eigen::Vector2d uv_c, uv_d;
  ASSERT_TRUE(project(cam, Eigen::Vector3d(T_cur.inverse() * p_world), &uv_c));
  ASSERT_TRUE(project(cam, Eigen::Vector3d(T_cur.inverse() * hit), &uv_d));
  EXPECT_LT((uv_c + A * d - uv_d).norm(), 0.02);
  EXPECT_GT((A - Eigen::Matrix2d::Identity()).norm(), 0.05);  // the views differ: a real warp
}

}  // namespace
}  // namespace lvi::vision
