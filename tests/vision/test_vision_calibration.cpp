// Online camera calibration (docs/vision.md §8): the pixel and photometric-residual Jacobians of
// Eq. V6 with respect to the pose, velocity, camera extrinsic and time offset against central
// differences, the assembled calibrated normal equations against the stacked Jacobian, agreement
// with the pose-only system, and the configuration checks.
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/vision/camera_calibration.hpp"
#include "lvi/vision/image_pyramid.hpp"
#include "lvi/vision/photometric_residual.hpp"
#include "lvi/vision/photometric_system.hpp"
#include "lvi/vision/visual_update.hpp"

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

CameraIntrinsics distortedCamera() {
  auto c = CameraIntrinsics::pinhole(200, 150, 160, 158, 99.3, 74.6);
  c.model = DistortionModel::kRadialTangential;
  c.dist = {-0.05, 0.01, 1e-4, -2e-4};
  return c;
}

// A random linearisation point with motion and a non-zero Δ, and a world point ~3 m in front.
ImagePoseModel randomModel(std::mt19937_64& rng, Eigen::Vector3d* p_world) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto vec = [&](double s) { return Eigen::Vector3d(s * u(rng), s * u(rng), s * u(rng)); };
  ImagePoseModel m;
  m.R_world_imu = SO3d::exp(vec(1.0));
  m.p_world_imu = vec(2.0);
  m.v_world_imu = vec(3.0);
  m.omega_imu = vec(1.5);
  m.R_imu_cam = SO3d::exp(vec(0.1)) * SO3d::exp(Eigen::Vector3d(-1.2, 1.2, -1.2));
  m.t_imu_cam = vec(0.2);
  m.dt = 0.02 * u(rng);
  const Eigen::Vector3d p_cam(0.3 * u(rng), 0.2 * u(rng), 3.0 + 0.5 * u(rng));
  *p_world = m.T_world_imu_at_image() * (m.T_imu_cam() * p_cam);
  return m;
}

TEST(VisionCalibration, PixelJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(7);
  const CameraIntrinsics cam = distortedCamera();
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Vector3d pw;
    const ImagePoseModel m = randomModel(rng, &pw);
    Eigen::Vector2d uv;
    CalibratedJacobian J;
    ASSERT_TRUE(projectWithCalibrationJacobian(cam, m, pw, &uv, &J));
    const double h = 1e-6;
    CalibratedJacobian Jn;
    for (int i = 0; i < kCalibratedColumns; ++i) {
      CalibratedTangent d = CalibratedTangent::Zero();
      d(i) = h;
      Eigen::Vector2d up, um;
      ASSERT_TRUE(projectWithCalibrationJacobian(cam, m.plus(d), pw, &up, nullptr));
      ASSERT_TRUE(projectWithCalibrationJacobian(cam, m.plus(-d), pw, &um, nullptr));
      Jn.col(i) = (up - um) / (2 * h);
    }
    const double scale = Jn.cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 1.0);
    // Every block is exercised: extrinsic and time-offset columns are non-zero.
    EXPECT_GT((Jn.block<2, 3>(0, 9).norm()), 1.0);
    EXPECT_GT((Jn.block<2, 3>(0, 12).norm()), 1.0);
    EXPECT_GT(Jn.col(15).norm(), 1.0);
    EXPECT_LT((J - Jn).cwiseAbs().maxCoeff(), 1e-6 * scale) << "trial " << trial << "\nanalytic\n"
                                                            << J << "\nnumeric\n" << Jn;
  }
}

// An anchor cut by a random reference camera (its own pose, motion and calibration) seeing pw.
PatchAnchor randomAnchor(std::mt19937_64& rng, const ImagePoseModel& m, const Eigen::Vector3d& pw) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto vec = [&](double s) { return Eigen::Vector3d(s * u(rng), s * u(rng), s * u(rng)); };
  PatchAnchor a;
  a.R_world_imu_ref = m.R_world_imu * SO3d::exp(vec(0.2));
  a.p_world_imu_ref = m.p_world_imu + vec(0.5);
  a.omega_imu_ref = vec(1.5);
  a.v_world_ref = vec(3.0);
  a.t_d_ref = 0.01 * u(rng);
  const SE3d T_ic_ref(m.R_imu_cam * SO3d::exp(vec(0.03)), m.t_imu_cam + vec(0.05));
  a.p_cam_ref = (SE3d(a.R_world_imu_ref, a.p_world_imu_ref) * T_ic_ref).inverse() * pw;
  return a;
}

TEST(VisionCalibration, AnchoredPixelJacobianMatchesCentralDifferences) {
  std::mt19937_64 rng(11);
  const CameraIntrinsics cam = distortedCamera();
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Vector3d pw;
    ImagePoseModel m = randomModel(rng, &pw);
    m.t_d_base = 0.005 * (trial % 3);
    const PatchAnchor a = randomAnchor(rng, m, pw);
    Eigen::Vector2d uv;
    CalibratedJacobian J, J_fixed;
    ASSERT_TRUE(projectAnchoredWithCalibrationJacobian(cam, m, a, &uv, &J));
    const Eigen::Vector3d X = anchoredPoint(m, a, nullptr);
    ASSERT_TRUE(projectWithCalibrationJacobian(cam, m, X, &uv, &J_fixed));
    const double h = 1e-6;
    CalibratedJacobian Jn;
    for (int i = 0; i < kCalibratedColumns; ++i) {
      CalibratedTangent d = CalibratedTangent::Zero();
      d(i) = h;
      Eigen::Vector2d up, um;
      ASSERT_TRUE(projectAnchoredWithCalibrationJacobian(cam, m.plus(d), a, &up, nullptr));
      ASSERT_TRUE(projectAnchoredWithCalibrationJacobian(cam, m.plus(-d), a, &um, nullptr));
      Jn.col(i) = (up - um) / (2 * h);
    }
    const double scale = Jn.cwiseAbs().maxCoeff();
    ASSERT_GT(scale, 1.0);
    EXPECT_LT((J - Jn).cwiseAbs().maxCoeff(), 1e-6 * scale) << "trial " << trial << "\nanalytic\n"
                                                            << J << "\nnumeric\n" << Jn;
    // The anchor's terms change the calibration columns only (the pose columns are the fixed point's).
    EXPECT_LT((J.leftCols<9>() - J_fixed.leftCols<9>()).cwiseAbs().maxCoeff(), 1e-12 * scale);
    EXPECT_GT((J.rightCols<7>() - J_fixed.rightCols<7>()).norm(), 1e-3 * scale);
  }
}

TEST(VisionCalibration, AnchoredPointIsTheStoredOneAtTheReferenceCalibration) {
  // At the calibration the patch was cut with, Eq. V7 gives back the map point; at another
  // calibration it moves with the reference camera (rigidly: the distance to its centre is kept).
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    Eigen::Vector3d pw;
    ImagePoseModel m = randomModel(rng, &pw);
    PatchAnchor a;
    a.R_world_imu_ref = SO3d::exp(Eigen::Vector3d(0.1 * trial, -0.2, 0.3));
    a.p_world_imu_ref = Eigen::Vector3d(1.0, -2.0, 0.5 * trial);
    a.omega_imu_ref = Eigen::Vector3d(0.3, -0.2, 0.9);
    a.v_world_ref = Eigen::Vector3d(1.0, 2.0, -0.5);
    a.t_d_ref = 0.004;
    m.t_d_base = 0.001;
    m.dt = a.t_d_ref - m.t_d_base;
    a.p_cam_ref = (SE3d(a.R_world_imu_ref, a.p_world_imu_ref) * m.T_imu_cam()).inverse() * pw;
    EXPECT_LT((anchoredPoint(m, a, nullptr) - pw).norm(), 1e-12 * (1.0 + pw.norm()));
    ImagePoseModel m2 = m;
    m2.R_imu_cam = m.R_imu_cam * SO3d::exp(Eigen::Vector3d(0.02, -0.01, 0.03));
    m2.t_imu_cam = m.t_imu_cam + Eigen::Vector3d(0.03, 0.0, -0.02);
    const Eigen::Vector3d X2 = anchoredPoint(m2, a, nullptr);
    EXPECT_GT((X2 - pw).norm(), 1e-2);
    const Eigen::Vector3d c2 = SE3d(a.R_world_imu_ref, a.p_world_imu_ref) * m2.t_imu_cam;
    EXPECT_NEAR((X2 - c2).norm(), a.p_cam_ref.norm(), 1e-12 * (1.0 + pw.norm()));
  }
}

TEST(VisionCalibration, TimeOffsetModelIsTheFirstOrderMotion) {
  // With Δ the IMU pose at the image is (R Exp(ω Δ), p + v Δ): for constant ω and v exact.
  ImagePoseModel m;
  m.R_world_imu = SO3d::exp(Eigen::Vector3d(0.1, 0.2, -0.3));
  m.p_world_imu = Eigen::Vector3d(1, 2, 3);
  m.v_world_imu = Eigen::Vector3d(1.5, -0.5, 0.1);
  m.omega_imu = Eigen::Vector3d(0.0, 0.0, 0.8);
  m.dt = 0.015;
  const SE3d T = m.T_world_imu_at_image();
  EXPECT_NEAR((T.translation() - (m.p_world_imu + 0.015 * m.v_world_imu)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(T.so3().minus(m.R_world_imu).norm(), 0.8 * 0.015, 1e-12);
}

// Residuals r_k = I(u_c + A d_k) − (α Q_k + β) of one patch under the model, and ∇Iᵀ J_uv.
bool patchResiduals(const ImageF& img, const CameraIntrinsics& cam, const ImagePoseModel& m,
                    const Eigen::Vector3d& pw, const std::vector<float>& ref, const Eigen::Matrix2d& A,
                    const AffineBrightness& ab, Eigen::VectorXd* r,
                    Eigen::Matrix<double, Eigen::Dynamic, kCalibratedColumns>* J) {
  Eigen::Vector2d uv;
  CalibratedJacobian Juv;
  if (!projectWithCalibrationJacobian(cam, m, pw, &uv, &Juv)) return false;
  r->resize(64);
  if (J) J->resize(64, kCalibratedColumns);
  for (int k = 0; k < 64; ++k) {
    const Eigen::Vector2d u = uv + A * patchOffset(k, 8);
    double v;
    Eigen::Vector2d g;
    if (!sampleBilinear<double>(img, u.x(), u.y(), &v, &g)) return false;
    (*r)(k) = v - ab.apply(ref[static_cast<std::size_t>(k)]);
    if (J) J->row(k) = g.transpose() * Juv;
  }
  return true;
}

struct CalibFixture {
  ImageF img = smoothImage(200, 150);
  CameraIntrinsics cam = distortedCamera();
  std::vector<float> ref = std::vector<float>(64);
  Eigen::Matrix2d A = (Eigen::Matrix2d() << 1.1, 0.05, -0.03, 0.95).finished();
  AffineBrightness ab{1.2, -7.0};
  ImagePoseModel m;
  Eigen::Vector3d pw;
  CalibFixture() {
    std::mt19937_64 rng(3);
    m = randomModel(rng, &pw);
    for (int k = 0; k < 64; ++k) ref[static_cast<std::size_t>(k)] = static_cast<float>(100 + k);
  }
};

TEST(VisionCalibration, ResidualJacobianMatchesCentralDifferences) {
  CalibFixture f;
  Eigen::VectorXd r;
  Eigen::Matrix<double, Eigen::Dynamic, kCalibratedColumns> J;
  ASSERT_TRUE(patchResiduals(f.img, f.cam, f.m, f.pw, f.ref, f.A, f.ab, &r, &J));
  const double h = 1e-6;
  Eigen::Matrix<double, Eigen::Dynamic, kCalibratedColumns> Jn(64, kCalibratedColumns);
  for (int i = 0; i < kCalibratedColumns; ++i) {
    CalibratedTangent d = CalibratedTangent::Zero();
    d(i) = h;
    Eigen::VectorXd rp, rm;
    ASSERT_TRUE(patchResiduals(f.img, f.cam, f.m.plus(d), f.pw, f.ref, f.A, f.ab, &rp, nullptr));
    ASSERT_TRUE(patchResiduals(f.img, f.cam, f.m.plus(-d), f.pw, f.ref, f.A, f.ab, &rm, nullptr));
    Jn.col(i) = (rp - rm) / (2 * h);
  }
  const double scale = Jn.cwiseAbs().maxCoeff();
  ASSERT_GT(scale, 1.0);
  EXPECT_GT(Jn.rightCols<7>().cwiseAbs().maxCoeff(), 0.1 * scale);  // extrinsic / t_d columns matter
  EXPECT_LT((J - Jn).cwiseAbs().maxCoeff(), 1e-5 * scale) << "analytic\n"
                                                          << J.topRows(2) << "\nnumeric\n" << Jn.topRows(2);
}

TEST(VisionCalibration, CalibratedSystemEqualsStackedJacobianAndPoseSystem) {
  CalibFixture f;
  PatchTerm t;
  t.p_world = f.pw;
  t.reference = f.ref.data();
  t.A_cur_ref = f.A;
  PhotometricConfig cfg;
  cfg.estimate_brightness = false;
  cfg.huber_delta = 0.0;
  cfg.sigma = 2.0;
  cfg.min_ncc = -1.0;
  PhotometricSystem sys;
  PhotometricScratch scratch;
  buildCalibratedPhotometricSystem(f.img, f.cam, f.m, {t}, cfg, f.ab, &sys, &scratch);
  Eigen::VectorXd r;
  Eigen::Matrix<double, Eigen::Dynamic, kCalibratedColumns> J;
  ASSERT_TRUE(patchResiduals(f.img, f.cam, f.m, f.pw, f.ref, f.A, f.ab, &r, &J));
  EXPECT_EQ(sys.num_residuals, 64);
  EXPECT_EQ(sys.patches_used, 1);
  // (the system keeps sampled values as float: 1e-6 relative, as the pose-only test)
  EXPECT_LT((sys.H_calib - J.transpose() * J / 4.0).norm(), 1e-6 * sys.H_calib.norm());
  EXPECT_LT((sys.b_calib - J.transpose() * r / 4.0).norm(), 1e-6 * (1 + sys.b_calib.norm()));
  EXPECT_NEAR(sys.chi2, r.squaredNorm() / 4.0, 1e-6 * sys.chi2);
  EXPECT_EQ(sys.H.norm(), 0.0);

  // At Δ = 0 the pose columns are the pose-only system's (Eq. V3) at the same camera.
  ImagePoseModel m0 = f.m;
  m0.dt = 0.0;
  PhotometricSystem s6, s16;
  buildCalibratedPhotometricSystem(f.img, f.cam, m0, {t}, cfg, f.ab, &s16, &scratch);
  buildPhotometricSystem(f.img, f.cam, m0.T_world_imu_at_image(), m0.T_imu_cam(), {t}, cfg, f.ab, &s6, &scratch);
  ASSERT_EQ(s6.patches_used, 1);
  EXPECT_LT((s16.H_calib.topLeftCorner<6, 6>() - s6.H).norm(), 1e-9 * s6.H.norm());
  EXPECT_LT((s16.b_calib.head<6>() - s6.b).norm(), 1e-9 * (1 + s6.b.norm()));
  EXPECT_NEAR(s16.chi2, s6.chi2, 1e-9 * s6.chi2);
  EXPECT_EQ(s6.H_calib.norm(), 0.0);
}

TEST(VisionCalibration, ConfigurationIsChecked) {
  VisualUpdateConfig c;
  c.camera = CameraIntrinsics::pinhole(320, 240, 250, 250, 160, 120);
  EXPECT_TRUE(c.validate().ok());
  EXPECT_FALSE(c.estimateCalibration());
  c.estimate_time_offset = true;
  EXPECT_TRUE(c.estimateCalibration());
  VisualUpdateConfig bad = c;
  bad.time_offset_std = 0.0;
  EXPECT_EQ(bad.validate().code(), StatusCode::kInvalidArgument);
  bad = c;
  bad.extrinsic_rotation_std = std::nan("");
  EXPECT_FALSE(bad.validate().ok());
  bad = c;
  bad.extrinsic_translation_walk = -1.0;
  EXPECT_FALSE(bad.validate().ok());
  bad = c;
  bad.max_time_offset = 0.0;
  EXPECT_FALSE(bad.validate().ok());
  bad = c;
  bad.calibration_information_scale = 0.0;
  EXPECT_FALSE(bad.validate().ok());
}

}  // namespace
}  // namespace lvi::vision
