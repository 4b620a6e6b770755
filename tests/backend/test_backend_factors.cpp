// Every analytic factor against its autodiff twin and against central numeric differences of
// r(x ⊞ δ) w.r.t. δ, at random poses (large and small residuals). The ambient Jacobians are
// compared after multiplication by PlusJacobian, i.e. in the tangent space Ceres solves in.
#include <functional>
#include <memory>
#include <random>
#include <vector>

#include <ceres/cost_function.h>
#include <gtest/gtest.h>

#include "lvi/backend/between_factor.hpp"
#include "lvi/backend/chordal_between_factor.hpp"
#include "lvi/backend/information.hpp"
#include "lvi/backend/pose_prior_factor.hpp"
#include "lvi/backend/position_prior_factor.hpp"
#include "lvi/backend/se3_manifold.hpp"

namespace lvi::backend {
namespace {

using Vector7d = Eigen::Matrix<double, 7, 1>;
using MatrixXd = Eigen::MatrixXd;

Vector7d toVector(const SE3d& T) {
  Vector7d x;
  T.toArray(x.data());
  return x;
}

Matrix6d randomInformation(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Matrix6d A;
  for (int i = 0; i < 36; ++i) A.data()[i] = u(rng);
  return A * A.transpose() + 0.5 * Matrix6d::Identity();
}

// Tangent Jacobians (rows x 6 per block) of `cost` at `blocks`: J_ambient · PlusJacobian.
std::vector<MatrixXd> tangentJacobians(const ceres::CostFunction& cost,
                                       std::vector<Vector7d> blocks) {
  const int rows = cost.num_residuals();
  std::vector<MatrixXd> J_amb(blocks.size(), MatrixXd(rows, 7));
  std::vector<Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>> J_rm(
      blocks.size(), Eigen::Matrix<double, Eigen::Dynamic, 7, Eigen::RowMajor>(rows, 7));
  std::vector<const double*> params;
  std::vector<double*> jac;
  for (size_t b = 0; b < blocks.size(); ++b) {
    params.push_back(blocks[b].data());
    jac.push_back(J_rm[b].data());
  }
  Eigen::VectorXd r(rows);
  EXPECT_TRUE(cost.Evaluate(params.data(), r.data(), jac.data()));
  const SE3Manifold manifold;
  std::vector<MatrixXd> out;
  for (size_t b = 0; b < blocks.size(); ++b) {
    Eigen::Matrix<double, 7, 6, Eigen::RowMajor> P;
    manifold.PlusJacobian(blocks[b].data(), P.data());
    out.push_back(MatrixXd(J_rm[b]) * P);
  }
  return out;
}

// Central differences of r(x_b ⊞ δ) w.r.t. δ.
std::vector<MatrixXd> numericJacobians(const ceres::CostFunction& cost,
                                       const std::vector<Vector7d>& blocks) {
  const int rows = cost.num_residuals();
  const SE3Manifold manifold;
  auto eval = [&](const std::vector<Vector7d>& x) {
    std::vector<const double*> params;
    for (const auto& b : x) params.push_back(b.data());
    Eigen::VectorXd r(rows);
    EXPECT_TRUE(cost.Evaluate(params.data(), r.data(), nullptr));
    return r;
  };
  std::vector<MatrixXd> out;
  const double h = 1e-6;
  for (size_t b = 0; b < blocks.size(); ++b) {
    MatrixXd J(rows, 6);
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      auto xp = blocks, xm = blocks;
      d[k] = h;
      manifold.Plus(blocks[b].data(), d.data(), xp[b].data());
      d[k] = -h;
      manifold.Plus(blocks[b].data(), d.data(), xm[b].data());
      J.col(k) = (eval(xp) - eval(xm)) / (2 * h);
    }
    out.push_back(J);
  }
  return out;
}

void expectJacobiansAgree(const ceres::CostFunction& analytic, const ceres::CostFunction& autodiff,
                          const std::vector<Vector7d>& blocks, double numeric_tol) {
  // Residuals agree.
  std::vector<const double*> params;
  for (const auto& b : blocks) params.push_back(b.data());
  Eigen::VectorXd ra(analytic.num_residuals()), rb(autodiff.num_residuals());
  ASSERT_TRUE(analytic.Evaluate(params.data(), ra.data(), nullptr));
  ASSERT_TRUE(autodiff.Evaluate(params.data(), rb.data(), nullptr));
  EXPECT_LT((ra - rb).cwiseAbs().maxCoeff(), 1e-10 * (1 + ra.norm()));

  const auto Ja = tangentJacobians(analytic, blocks);
  const auto Jad = tangentJacobians(autodiff, blocks);
  const auto Jn = numericJacobians(analytic, blocks);
  for (size_t b = 0; b < blocks.size(); ++b) {
    const double scale = 1.0 + Ja[b].cwiseAbs().maxCoeff();
    EXPECT_LT((Ja[b] - Jad[b]).cwiseAbs().maxCoeff(), 1e-9 * scale)
        << "block " << b << "\nanalytic\n" << Ja[b] << "\nautodiff\n" << Jad[b];
    EXPECT_LT((Ja[b] - Jn[b]).cwiseAbs().maxCoeff(), numeric_tol * scale)
        << "block " << b << "\nanalytic\n" << Ja[b] << "\nnumeric\n" << Jn[b];
  }
}

class FactorJacobians : public ::testing::TestWithParam<double> {};  // residual scale

TEST_P(FactorJacobians, BetweenFactor) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 20; ++trial) {
    const SE3d X_i = SE3d::sampleUniform(rng, 10.0);
    const SE3d T_i_j = SE3d::sampleUniform(rng, 2.0);
    // The measurement differs from the estimate by a perturbation of size GetParam().
    Eigen::Matrix<double, 6, 1> noise = Eigen::Matrix<double, 6, 1>::Random() * GetParam();
    const SE3d X_j = X_i * T_i_j * SE3d::exp(noise);
    const Matrix6d U = *sqrtInformation<6>(randomInformation(rng));
    const BetweenFactor analytic(T_i_j, U);
    std::unique_ptr<ceres::CostFunction> autodiff(BetweenResidual::createAutoDiff(T_i_j, U));
    expectJacobiansAgree(analytic, *autodiff, {toVector(X_i), toVector(X_j)}, 1e-6);
  }
}

TEST_P(FactorJacobians, PosePriorFactor) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 20; ++trial) {
    const SE3d prior = SE3d::sampleUniform(rng, 10.0);
    Eigen::Matrix<double, 6, 1> noise = Eigen::Matrix<double, 6, 1>::Random() * GetParam();
    const SE3d X = prior * SE3d::exp(noise);
    const Matrix6d U = *sqrtInformation<6>(randomInformation(rng));
    const PosePriorFactor analytic(prior, U);
    std::unique_ptr<ceres::CostFunction> autodiff(PosePriorResidual::createAutoDiff(prior, U));
    expectJacobiansAgree(analytic, *autodiff, {toVector(X)}, 1e-6);
  }
}

TEST_P(FactorJacobians, PositionPriorFactor) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const SE3d X = SE3d::sampleUniform(rng, 10.0);
    const Eigen::Vector3d p = X.translation() + Eigen::Vector3d::Random() * GetParam();
    const Eigen::Matrix3d info = randomInformation(rng).topLeftCorner<3, 3>();
    const Eigen::Matrix3d U = *sqrtInformation<3>(info);
    const PositionPriorFactor analytic(p, U);
    std::unique_ptr<ceres::CostFunction> autodiff(PositionPriorResidual::createAutoDiff(p, U));
    expectJacobiansAgree(analytic, *autodiff, {toVector(X)}, 1e-6);
  }
}

TEST_P(FactorJacobians, ChordalBetweenFactor) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const SE3d X_i = SE3d::sampleUniform(rng, 10.0);
    const SE3d T_i_j = SE3d::sampleUniform(rng, 2.0);
    Eigen::Matrix<double, 6, 1> noise = Eigen::Matrix<double, 6, 1>::Random() * GetParam();
    const SE3d X_j = X_i * T_i_j * SE3d::exp(noise);
    const ChordalBetweenFactor analytic(T_i_j, 37.0, 3.5);
    std::unique_ptr<ceres::CostFunction> autodiff(
        ChordalBetweenResidual::createAutoDiff(T_i_j, 37.0, 3.5));
    expectJacobiansAgree(analytic, *autodiff, {toVector(X_i), toVector(X_j)}, 1e-6);
  }
}

INSTANTIATE_TEST_SUITE_P(ResidualScales, FactorJacobians, ::testing::Values(0.0, 1e-3, 0.01, 0.3, 1.5));

TEST(FactorResiduals, BetweenResidualIsZeroAtTheMeasurementAndMatchesDefinition) {
  std::mt19937 rng(5);
  const SE3d X_i = SE3d::sampleUniform(rng, 4.0);
  const SE3d T_i_j = SE3d::sampleUniform(rng, 1.0);
  const BetweenFactor f(T_i_j, Matrix6d::Identity());
  Vector7d xi = toVector(X_i), xj = toVector(X_i * T_i_j);
  const double* params[] = {xi.data(), xj.data()};
  Vector6d r;
  ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
  EXPECT_LT(r.norm(), 1e-12);
  // Right perturbation of X_j by δ gives r = δ.
  Vector6d d;
  d << 0.01, -0.02, 0.03, 0.1, 0.2, -0.3;
  xj = toVector(X_i * T_i_j * SE3d::exp(d));
  ASSERT_TRUE(f.Evaluate(params, r.data(), nullptr));
  EXPECT_LT((r - d).norm(), 1e-12);
}

TEST(Information, RejectsNonPositiveDefiniteAndNonSymmetric) {
  Matrix6d bad = Matrix6d::Identity();
  bad(2, 2) = -1.0;
  const auto r1 = sqrtInformation<6>(bad);
  ASSERT_FALSE(r1.ok());
  EXPECT_NE(r1.status().message().find("positive definite"), std::string::npos);
  Matrix6d asym = Matrix6d::Identity();
  asym(0, 1) = 0.5;
  EXPECT_FALSE(sqrtInformation<6>(asym).ok());
  Matrix6d nan = Matrix6d::Identity();
  nan(3, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(sqrtInformation<6>(nan).ok());
  std::mt19937 rng(9);
  const Matrix6d info = randomInformation(rng);
  const Matrix6d U = *sqrtInformation<6>(info);
  EXPECT_LT((U.transpose() * U - info).cwiseAbs().maxCoeff(), 1e-12 * info.norm());
}

}  // namespace
}  // namespace lvi::backend
