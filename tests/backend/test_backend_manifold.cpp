// SE3Manifold: Ceres' manifold invariants (Hertzberg et al.) at identity, near identity, at
// random poses and near rotation angle π, plus the library's convention x ⊞ δ = X·Exp(δ).
#include <random>

#include <ceres/manifold_test_utils.h>
#include <gtest/gtest.h>

#include "lvi/backend/se3_manifold.hpp"
#include "lvi/core/se3.hpp"

// Ceres' matcher macro uses unqualified names from namespace ceres (Vector, the matchers), so it
// is wrapped once here, inside that namespace.
namespace ceres::lvi_test {
inline void expectManifoldInvariants(const Manifold& manifold, const Vector& x, const Vector& delta,
                                     const Vector& y, double tolerance) {
  EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD(manifold, x, delta, y, tolerance);
}
}  // namespace ceres::lvi_test

namespace lvi::backend {
namespace {

using Vector7d = Eigen::Matrix<double, 7, 1>;

Vector7d toVector(const SE3d& T) {
  Vector7d x;
  T.toArray(x.data());
  return x;
}

TEST(SE3Manifold, InvariantsHoldAtRandomPoints) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  const SE3Manifold manifold;
  for (int trial = 0; trial < 50; ++trial) {
    const double scale = trial < 10 ? 1e-4 : (trial < 30 ? 0.3 : 1.0);
    const Vector7d x = toVector(trial == 0 ? SE3d::identity() : SE3d::sampleUniform(rng, 5.0));
    Eigen::VectorXd delta(6), y(7);
    for (int k = 0; k < 6; ++k) delta[k] = scale * n01(rng);
    y = toVector(SE3d::sampleUniform(rng, 5.0));
    // q and −q are the same rotation; x ⊞ (y ⊟ x) returns the representative in x's hemisphere
    // (Log picks the shortest rotation), so compare against that representative of y.
    if (x.head<4>().dot(y.head<4>()) < 0) y.head<4>() *= -1.0;
    const Eigen::VectorXd xv = x;
    ceres::lvi_test::expectManifoldInvariants(manifold, xv, delta, y, 1e-9);
  }
}

// The planar manifold: Ceres' invariants at planar poses, and steps that keep z, roll, pitch.
TEST(PlanarSE3Manifold, InvariantsHoldAndStepsStayInThePlane) {
  std::mt19937 rng(11);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> yaw(-M_PI, M_PI);
  const PlanarSE3Manifold manifold;
  auto planar = [&]() {
    return SE3d(SO3d::exp(Eigen::Vector3d(0, 0, yaw(rng))), Eigen::Vector3d(5 * n01(rng), 5 * n01(rng), 0.7));
  };
  for (int trial = 0; trial < 30; ++trial) {
    const Vector7d x = toVector(planar());
    Vector7d y = toVector(planar());
    if (x.head<4>().dot(y.head<4>()) < 0) y.head<4>() *= -1.0;
    Eigen::VectorXd delta(3);
    for (int k = 0; k < 3; ++k) delta[k] = (trial < 10 ? 1e-4 : 0.5) * n01(rng);
    const Eigen::VectorXd xv = x, yv = y;
    ceres::lvi_test::expectManifoldInvariants(manifold, xv, delta, yv, 1e-9);
    Vector7d z;
    ASSERT_TRUE(manifold.Plus(x.data(), delta.data(), z.data()));
    const SE3d Z = SE3d::fromArray(z.data());
    EXPECT_NEAR(Z.translation().z(), 0.7, 1e-12);
    EXPECT_NEAR(Z.rotationMatrix()(2, 2), 1.0, 1e-12);
    // The step is the [ω_z, v_x, v_y] part of the SE(3) step.
    Eigen::Matrix<double, 6, 1> d6 = Eigen::Matrix<double, 6, 1>::Zero();
    d6[2] = delta[0];
    d6[3] = delta[1];
    d6[4] = delta[2];
    EXPECT_LT((Z.matrix() - (SE3d::fromArray(x.data()) * SE3d::exp(d6)).matrix()).norm(), 1e-12);
  }
}

TEST(SE3Manifold, InvariantsHoldNearRotationByPi) {
  const SE3Manifold manifold;
  // X = Exp([π−ε, 0, 0]); δ small; Y near X (rotation difference below π so Minus is smooth).
  const SE3d X = SE3d::exp((Eigen::Matrix<double, 6, 1>() << M_PI - 1e-3, 0, 0, 1, 2, 3).finished());
  const SE3d Y = X * SE3d::exp((Eigen::Matrix<double, 6, 1>() << 0.1, -0.2, 0.3, 0.5, 0.1, -1).finished());
  Eigen::VectorXd delta(6);
  delta << 0.01, 0.02, -0.03, 0.1, 0.2, 0.3;
  const Eigen::VectorXd x = toVector(X), y = toVector(Y);
  ceres::lvi_test::expectManifoldInvariants(manifold, x, delta, y, 1e-8);
}

TEST(SE3Manifold, PlusIsRightPerturbationWithRotationFirst) {
  std::mt19937 rng(3);
  const SE3Manifold manifold;
  const SE3d X = SE3d::sampleUniform(rng, 3.0);
  Eigen::Matrix<double, 6, 1> d;
  d << 0.1, -0.2, 0.3, 1.0, 2.0, -0.5;  // [ω; v]
  const Vector7d x = toVector(X);
  Vector7d y;
  ASSERT_TRUE(manifold.Plus(x.data(), d.data(), y.data()));
  const SE3d expected = X * SE3d::exp(d);
  EXPECT_TRUE(SE3d::fromArray(y.data()).isApprox(expected, 1e-12));
  // A pure ω step leaves the translation unchanged (rotation first, right perturbation).
  Eigen::Matrix<double, 6, 1> dw = Eigen::Matrix<double, 6, 1>::Zero();
  dw.head<3>() << 0.3, 0.1, -0.2;
  ASSERT_TRUE(manifold.Plus(x.data(), dw.data(), y.data()));
  EXPECT_LT((y.tail<3>() - x.tail<3>()).norm(), 1e-12);
}

TEST(SE3Manifold, LiftedJacobianTimesPlusJacobianIsTangentJacobian) {
  std::mt19937 rng(11);
  const SE3Manifold manifold;
  const Vector7d x = toVector(SE3d::sampleUniform(rng, 2.0));
  Eigen::Matrix<double, 6, 6> J_tangent = Eigen::Matrix<double, 6, 6>::Random();
  Eigen::Matrix<double, 6, 7, Eigen::RowMajor> J_ambient;
  liftTangentJacobian<6>(x.data(), J_tangent, J_ambient.data());
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
  ASSERT_TRUE(manifold.PlusJacobian(x.data(), P.data()));
  EXPECT_LT((J_ambient * P - J_tangent).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SE3Manifold, RejectsNonFiniteStep) {
  const SE3Manifold manifold;
  const Vector7d x = toVector(SE3d::identity());
  Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
  d[2] = std::numeric_limits<double>::quiet_NaN();
  Vector7d y;
  EXPECT_FALSE(manifold.Plus(x.data(), d.data(), y.data()));
}

}  // namespace
}  // namespace lvi::backend
