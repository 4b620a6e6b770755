// The optimised PreintegratedImu step (block-sparse covariance, shared series terms) against two
// reference kernels kept in preintegration_reference.hpp: the textbook dense 15×15 propagation in
// Forster's right form, and the previous (dense 9×9, i-frame) implementation. Random biases,
// measurements (up to 40 rad/s, so both the series and the closed-form branches of the rotation
// terms run), intervals and noise densities; both schemes, both covariance modes. Everything must
// agree to ~1e-12 relative (the only differences are rounding).
#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/imu/preintegration.hpp"
#include "preintegration_reference.hpp"

namespace lvi::imu {
namespace {

using Eigen::Vector3d;
using test::DenseReferencePreintegration;
using test::PreviousPreintegrationKernel;

struct Config {
  ImuIntegrationScheme scheme;
  PreintegrationCovariance mode;
};

const Config kConfigs[] = {
    {ImuIntegrationScheme::kEuler, PreintegrationCovariance::k9x9},
    {ImuIntegrationScheme::kEuler, PreintegrationCovariance::k15x15},
    {ImuIntegrationScheme::kMidpoint, PreintegrationCovariance::k9x9},
    {ImuIntegrationScheme::kMidpoint, PreintegrationCovariance::k15x15},
};

ImuParams randomParams(std::mt19937& rng, ImuIntegrationScheme scheme) {
  std::uniform_real_distribution<double> u(0.2, 5.0);
  ImuParams p = ImuParams::makeZUp(9.81);
  p.gyro_noise_density = 1e-3 * u(rng);
  p.acc_noise_density = 1e-2 * u(rng);
  p.gyro_bias_random_walk = 1e-4 * u(rng);
  p.acc_bias_random_walk = 1e-3 * u(rng);
  p.integration_noise_density = 1e-4 * u(rng);
  p.max_dt = 0.05;
  p.scheme = scheme;
  return p;
}

Vector3d randomVector(std::mt19937& rng, double scale) {
  std::normal_distribution<double> n(0.0, scale);
  return Vector3d(n(rng), n(rng), n(rng));
}

// max |A − B| / sqrt(|A_ii| |A_jj|): a scale-free comparison of two covariances.
double covarianceMismatch(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  double worst = 0.0;
  for (int i = 0; i < A.rows(); ++i) {
    for (int j = 0; j < A.cols(); ++j) {
      const double scale = std::sqrt(std::abs(A(i, i)) * std::abs(A(j, j)));
      worst = std::max(worst, std::abs(A(i, j) - B(i, j)) / scale);
    }
  }
  return worst;
}

double relative(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B) {
  return (A - B).norm() / std::max(A.norm(), 1e-300);
}

template <typename Ref>
void expectSame(const PreintegratedImu& pim, const Ref& ref, double tol, const char* what) {
  SCOPED_TRACE(what);
  EXPECT_LT((pim.deltaR().inverse() * ref.deltaR()).log().norm(), tol);
  EXPECT_LT(relative(pim.deltaV(), ref.deltaV()), tol);
  EXPECT_LT(relative(pim.deltaP(), ref.deltaP()), tol);
  EXPECT_LT(relative(pim.biasJacobian(), ref.biasJacobian()), tol);
  // Each block of the bias Jacobian on its own (J^R_g is much smaller than J^p_a).
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 2; ++c) {
      if (r == 0 && c == 1) continue;  // J^R_a ≡ 0
      EXPECT_LT(relative(pim.biasJacobian().block<3, 3>(3 * r, 3 * c),
                         ref.biasJacobian().template block<3, 3>(3 * r, 3 * c)),
                tol)
          << "bias Jacobian block (" << r << ", " << c << ")";
    }
  }
  EXPECT_LT(covarianceMismatch(pim.covariance(), ref.covariance()), tol);
}

TEST(PreintegrationKernel, MatchesDenseReferenceAndPreviousKernelOnRandomInput) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> udt(0.001, 0.02);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  for (const Config& cfg : kConfigs) {
    for (int trial = 0; trial < 8; ++trial) {
      SCOPED_TRACE(::testing::Message() << "scheme " << static_cast<int>(cfg.scheme) << " mode "
                                        << static_cast<int>(cfg.mode) << " trial " << trial);
      const ImuParams p = randomParams(rng, cfg.scheme);
      ImuBias b;
      b.gyro = randomVector(rng, 0.05);
      b.acc = randomVector(rng, 0.3);
      PreintegratedImu pim(p, b, cfg.mode);
      DenseReferencePreintegration dense(p, b, cfg.mode);
      PreviousPreintegrationKernel prev(p, b, cfg.mode);
      // Slow, fast (tens of rad/s, θ up to ~0.8 rad per interval) and mixed trials.
      const double gyro_scale = trial % 3 == 0 ? 0.5 : (trial % 3 == 1 ? 20.0 : 4.0);
      for (int k = 0; k < 300; ++k) {
        const double dt = udt(rng);
        const Vector3d gyro = randomVector(rng, gyro_scale) * (u01(rng) < 0.1 ? 0.0 : 1.0);
        const Vector3d acc = Vector3d(0, 0, 9.81) + randomVector(rng, 3.0);
        ASSERT_TRUE(pim.integrate(acc, gyro, dt).ok());
        dense.step(acc, gyro, dt);
        prev.step(acc, gyro, dt);
      }
      expectSame(pim, dense, 1e-12, "dense reference");
      expectSame(pim, prev, 1e-12, "previous kernel");
      EXPECT_LT(covarianceMismatch(pim.covariance15(), dense.covariance15()), 1e-12);
      if (cfg.mode == PreintegrationCovariance::k15x15) {
        EXPECT_LT(relative(pim.covariance15().topRightCorner<9, 6>(), prev.crossCovariance()),
                  1e-12);
      }
      // Exactly symmetric output.
      EXPECT_EQ((pim.covariance15() - pim.covariance15().transpose()).cwiseAbs().maxCoeff(), 0.0);
    }
  }
}

// Extreme noise mixes: white noise negligible against the bias random walk and the reverse (the
// 15×15 step folds the white noise and the bias walk into one product, E Bᵀ + B Eᵀ), over a long
// interval (2000 steps) so that rounding has time to accumulate.
TEST(PreintegrationKernel, MatchesDenseReferenceForExtremeNoiseRatiosOverLongIntervals) {
  std::mt19937 rng(99);
  std::uniform_real_distribution<double> udt(0.001, 0.01);
  for (const Config& cfg : kConfigs) {
    for (const double white_scale : {1e-6, 1.0, 1e3}) {
      SCOPED_TRACE(::testing::Message() << "scheme " << static_cast<int>(cfg.scheme) << " mode "
                                        << static_cast<int>(cfg.mode) << " white " << white_scale);
      ImuParams p = randomParams(rng, cfg.scheme);
      p.gyro_noise_density *= white_scale;
      p.acc_noise_density *= white_scale;
      p.integration_noise_density *= white_scale;
      ImuBias b;
      b.gyro = randomVector(rng, 0.05);
      b.acc = randomVector(rng, 0.3);
      PreintegratedImu pim(p, b, cfg.mode);
      DenseReferencePreintegration dense(p, b, cfg.mode);
      for (int k = 0; k < 2000; ++k) {
        const double dt = udt(rng);
        const Vector3d gyro = randomVector(rng, 2.0);
        const Vector3d acc = Vector3d(0, 0, 9.81) + randomVector(rng, 2.0);
        ASSERT_TRUE(pim.integrate(acc, gyro, dt).ok());
        dense.step(acc, gyro, dt);
      }
      expectSame(pim, dense, 1e-12, "dense reference, long interval");
      EXPECT_LT(covarianceMismatch(pim.covariance15(), dense.covariance15()), 1e-12);
      EXPECT_EQ((pim.covariance15() - pim.covariance15().transpose()).cwiseAbs().maxCoeff(), 0.0);
    }
  }
}

// The sample-stream API: midpoint averages consecutive samples, Euler holds the first one.
TEST(PreintegrationKernel, SampleStreamMatchesDenseReference) {
  std::mt19937 rng(7);
  for (const Config& cfg : kConfigs) {
    const ImuParams p = randomParams(rng, cfg.scheme);
    ImuBias b;
    b.gyro = randomVector(rng, 0.02);
    b.acc = randomVector(rng, 0.1);
    PreintegratedImu pim(p, b, cfg.mode);
    DenseReferencePreintegration dense(p, b, cfg.mode);
    std::vector<ImuSample> samples(400);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      samples[k].stamp = 0.005 * static_cast<double>(k);
      samples[k].gyro_imu = Vector3d(std::sin(0.01 * k), 2.0 * std::cos(0.02 * k), 0.7);
      samples[k].acc_imu = Vector3d(0.5, -0.3 * std::sin(0.03 * k), 9.81);
    }
    for (std::size_t k = 0; k < samples.size(); ++k) {
      ASSERT_TRUE(pim.integrate(samples[k]).ok());
      if (k == 0) continue;
      const ImuSample& s0 = samples[k - 1];
      const ImuSample& s1 = samples[k];
      const double dt = s1.stamp - s0.stamp;
      if (cfg.scheme == ImuIntegrationScheme::kMidpoint) {
        dense.step(0.5 * (s0.acc_imu + s1.acc_imu), 0.5 * (s0.gyro_imu + s1.gyro_imu), dt);
      } else {
        dense.step(s0.acc_imu, s0.gyro_imu, dt);
      }
    }
    expectSame(pim, dense, 1e-12, "dense reference, sample stream");
    EXPECT_LT(covarianceMismatch(pim.covariance15(), dense.covariance15()), 1e-12);
  }
}

// The covariance is stored for δq = δp − h δv (h = half the last step's dt): merge() converts
// between the two preintegrations' h, and a merged preintegration must continue exactly like one
// that integrated everything (random dt, so h changes at the seam and after it).
TEST(PreintegrationKernel, MergeThenContinueMatchesDenseReference) {
  std::mt19937 rng(20261214);
  std::uniform_real_distribution<double> udt(0.001, 0.02);
  for (const Config& cfg : kConfigs) {
    SCOPED_TRACE(::testing::Message() << "scheme " << static_cast<int>(cfg.scheme) << " mode "
                                      << static_cast<int>(cfg.mode));
    const ImuParams p = randomParams(rng, cfg.scheme);
    ImuBias b;
    b.gyro = randomVector(rng, 0.05);
    b.acc = randomVector(rng, 0.3);
    PreintegratedImu first(p, b, cfg.mode), second(p, b, cfg.mode);
    DenseReferencePreintegration dense(p, b, cfg.mode);
    for (int k = 0; k < 240; ++k) {
      const double dt = udt(rng);
      const Vector3d gyro = randomVector(rng, 2.0);
      const Vector3d acc = Vector3d(0, 0, 9.81) + randomVector(rng, 3.0);
      // Steps 0..119 into `first`, 120..179 into `second`, merged; `first` then continues.
      ASSERT_TRUE((k < 120 || k >= 180 ? first : second).integrate(acc, gyro, dt).ok());
      dense.step(acc, gyro, dt);
      if (k == 179) {
        ASSERT_TRUE(first.merge(second).ok());
        expectSame(first, dense, 1e-12, "merged");
        EXPECT_LT(covarianceMismatch(first.covariance15(), dense.covariance15()), 1e-12);
      }
    }
    expectSame(first, dense, 1e-12, "merged, then 60 more steps");
    EXPECT_LT(covarianceMismatch(first.covariance15(), dense.covariance15()), 1e-12);
  }
}

}  // namespace
}  // namespace lvi::imu
