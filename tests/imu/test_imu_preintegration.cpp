// PreintegratedImu against closed-form motion: accuracy and convergence order, bias correction
// (second-order error), covariance (numeric noise Jacobians and Monte Carlo NEES), bias Jacobians
// against central differences, merge, and bad input.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "imu_scenarios.hpp"
#include "lvi/imu/preintegration.hpp"

namespace lvi::imu {
namespace {

using test::CircleSinusoidal;
using test::ConstantTwist;
using test::Scenario;
using Eigen::Vector3d;

const Vector3d kG(0.0, 0.0, -9.81);

ImuParams noiseParams(ImuIntegrationScheme scheme) {
  ImuParams p = ImuParams::makeZUp(9.81);
  p.gyro_noise_density = 2e-3;
  p.acc_noise_density = 2e-2;
  p.gyro_bias_random_walk = 1e-3;
  p.acc_bias_random_walk = 1e-2;
  p.scheme = scheme;
  p.max_dt = 0.5;
  return p;
}

struct DeltaError {
  double rot = 0, vel = 0, pos = 0;  // rotation [rad]; velocity/position relative
};

DeltaError compare(const PreintegratedImu& pim, const ImuDeltas& truth) {
  DeltaError e;
  e.rot = (truth.delta_R.inverse() * pim.deltaR()).log().norm();
  e.vel = (pim.deltaV() - truth.delta_v).norm() / truth.delta_v.norm();
  e.pos = (pim.deltaP() - truth.delta_p).norm() / truth.delta_p.norm();
  return e;
}

DeltaError integrateScenario(const Scenario& s, ImuIntegrationScheme scheme, double T, int n) {
  ImuParams params = noiseParams(scheme);
  PreintegratedImu pim(params);
  for (const ImuSample& smp : test::sampleScenario(s, 0.0, T, n, kG)) {
    EXPECT_TRUE(pim.integrate(smp).ok());
  }
  EXPECT_NEAR(pim.deltaT(), T, 1e-12);
  return compare(pim, test::trueDeltas(s, 0.0, T, kG));
}

TEST(Preintegration, NoiseFreeMatchesGroundTruthBelow1e6) {
  const ConstantTwist twist(Vector3d(0.3, -0.5, 0.8), Vector3d(1.5, 0.2, -0.4));
  const CircleSinusoidal circle;
  for (const Scenario* s : {static_cast<const Scenario*>(&twist), static_cast<const Scenario*>(&circle)}) {
    // 2 s at 10 kHz, midpoint.
    const DeltaError e = integrateScenario(*s, ImuIntegrationScheme::kMidpoint, 2.0, 20000);
    std::printf("[ GT       ] %s, 2 s at 10 kHz, midpoint: rotation %.2e rad, velocity %.2e, position %.2e (relative)\n",
                s == &twist ? "constant twist" : "circle + sinusoidal attitude", e.rot, e.vel, e.pos);
    EXPECT_LT(e.rot, 1e-6);
    EXPECT_LT(e.vel, 1e-6);
    EXPECT_LT(e.pos, 1e-6);
  }
}

TEST(Preintegration, ConvergenceOrderEulerFirstMidpointSecond) {
  const CircleSinusoidal circle;
  const DeltaError e1 = integrateScenario(circle, ImuIntegrationScheme::kEuler, 2.0, 400);
  const DeltaError e2 = integrateScenario(circle, ImuIntegrationScheme::kEuler, 2.0, 800);
  EXPECT_NEAR(e1.pos / e2.pos, 2.0, 0.3);
  EXPECT_NEAR(e1.vel / e2.vel, 2.0, 0.3);
  const DeltaError m1 = integrateScenario(circle, ImuIntegrationScheme::kMidpoint, 2.0, 400);
  const DeltaError m2 = integrateScenario(circle, ImuIntegrationScheme::kMidpoint, 2.0, 800);
  std::printf("[ ORDER    ] position error 200 Hz -> 400 Hz: Euler %.3e -> %.3e (x%.2f), midpoint %.3e -> %.3e (x%.2f)\n",
              e1.pos, e2.pos, e1.pos / e2.pos, m1.pos, m2.pos, m1.pos / m2.pos);
  EXPECT_NEAR(m1.pos / m2.pos, 4.0, 0.6);
  EXPECT_NEAR(m1.vel / m2.vel, 4.0, 0.6);
  EXPECT_NEAR(m1.rot / m2.rot, 4.0, 0.6);
  // At 200 Hz the midpoint scheme is far better than Euler.
  EXPECT_LT(m1.pos, 0.05 * e1.pos);
}

TEST(Preintegration, PredictMatchesGroundTruthState) {
  const CircleSinusoidal s;
  PreintegratedImu pim(noiseParams(ImuIntegrationScheme::kMidpoint));
  const double t0 = 0.7, t1 = 2.7;
  for (const ImuSample& smp : test::sampleScenario(s, t0, t1, 20000, kG)) ASSERT_TRUE(pim.integrate(smp).ok());
  const ImuKinematicState xj = pim.predict(s.state(t0), ImuBias());
  EXPECT_LT((xj.R_world_imu.inverse() * s.R(t1)).log().norm(), 1e-6);
  EXPECT_LT((xj.v_world_imu - s.v(t1)).norm(), 1e-5);
  EXPECT_LT((xj.p_world_imu - s.p(t1)).norm(), 1e-5);
}

// Bias-corrected deltas vs re-integration with the new bias: the error is second order in δb.
TEST(Preintegration, BiasCorrectionErrorIsSecondOrder) {
  const CircleSinusoidal s;
  for (auto scheme : {ImuIntegrationScheme::kEuler, ImuIntegrationScheme::kMidpoint}) {
    const ImuParams params = noiseParams(scheme);
    const auto samples = test::sampleScenario(s, 0.0, 1.5, 300, kG);
    ImuBias b_lin;
    b_lin.gyro = Vector3d(0.01, -0.02, 0.015);
    b_lin.acc = Vector3d(-0.1, 0.05, 0.2);
    PreintegratedImu pim(params, b_lin);
    for (const auto& smp : samples) ASSERT_TRUE(pim.integrate(smp).ok());
    const Vector3d dir_g = Vector3d(0.6, -0.3, 0.74).normalized();
    const Vector3d dir_a = Vector3d(-0.2, 0.9, 0.4).normalized();
    double prev[3] = {0, 0, 0};
    for (int level = 0; level < 3; ++level) {
      const double scale = std::pow(0.5, level);
      ImuBias b = b_lin;
      b.gyro += 0.05 * scale * dir_g;  // 0.05 rad/s
      b.acc += 0.5 * scale * dir_a;    // 0.5 m/s^2
      PreintegratedImu full(params, b);
      for (const auto& smp : samples) ASSERT_TRUE(full.integrate(smp).ok());
      const ImuDeltas c = pim.correctedDeltas(b);
      const double err[3] = {(full.deltaR().inverse() * c.delta_R).log().norm(),
                             (full.deltaV() - c.delta_v).norm(), (full.deltaP() - c.delta_p).norm()};
      // First-order correction removes almost all of the change.
      const double change_v = (full.deltaV() - pim.deltaV()).norm();
      EXPECT_LT(err[1], 0.05 * change_v);
      if (level > 0) {
        std::printf("[ BIAS     ] %s, dB halved (level %d): error ratio R %.2f, v %.2f, p %.2f\n",
                    scheme == ImuIntegrationScheme::kEuler ? "euler" : "midpoint", level, prev[0] / err[0],
                    prev[1] / err[1], prev[2] / err[2]);
        for (int k = 0; k < 3; ++k) {
          const double ratio = prev[k] / err[k];
          EXPECT_GT(ratio, 3.5) << "component " << k << " level " << level;
          EXPECT_LT(ratio, 4.5) << "component " << k << " level " << level;
        }
      }
      for (int k = 0; k < 3; ++k) prev[k] = err[k];
    }
  }
}

// Bias Jacobians vs central differences of full re-integration.
TEST(Preintegration, BiasJacobiansMatchCentralDifferences) {
  const CircleSinusoidal s;
  for (auto scheme : {ImuIntegrationScheme::kEuler, ImuIntegrationScheme::kMidpoint}) {
    const ImuParams params = noiseParams(scheme);
    const auto samples = test::sampleScenario(s, 0.2, 1.4, 240, kG);
    ImuBias b0;
    b0.gyro = Vector3d(0.02, 0.01, -0.03);
    b0.acc = Vector3d(0.1, -0.2, 0.05);
    PreintegratedImu pim(params, b0);
    for (const auto& smp : samples) ASSERT_TRUE(pim.integrate(smp).ok());
    const PreintegratedImu::Matrix96 J = pim.biasJacobian();
    PreintegratedImu::Matrix96 Jn;
    const double h = 1e-6;
    for (int c = 0; c < 6; ++c) {
      ImuBias bp = b0, bm = b0;
      if (c < 3) { bp.gyro[c] += h; bm.gyro[c] -= h; } else { bp.acc[c - 3] += h; bm.acc[c - 3] -= h; }
      PreintegratedImu p1(params, bp), p2(params, bm);
      for (const auto& smp : samples) { ASSERT_TRUE(p1.integrate(smp).ok()); ASSERT_TRUE(p2.integrate(smp).ok()); }
      Jn.block<3, 1>(0, c) = (pim.deltaR().inverse() * p1.deltaR()).log() / (2 * h) -
                             (pim.deltaR().inverse() * p2.deltaR()).log() / (2 * h);
      Jn.block<3, 1>(3, c) = (p1.deltaV() - p2.deltaV()) / (2 * h);
      Jn.block<3, 1>(6, c) = (p1.deltaP() - p2.deltaP()) / (2 * h);
    }
    EXPECT_LT((J - Jn).cwiseAbs().maxCoeff(), 1e-6 * (1.0 + J.cwiseAbs().maxCoeff()))
        << "analytic\n" << J << "\nnumeric\n" << Jn;
  }
}

// The propagated covariance equals Σ_k J_k Q_k J_kᵀ with J_k the numeric Jacobian of the final
// deltas w.r.t. the k-th noise inputs (gyro, acc noise, and bias random-walk increments).
TEST(Preintegration, CovarianceMatchesNumericNoiseJacobians) {
  const CircleSinusoidal s;
  const int n = 40;
  const double dt = 0.01;
  std::vector<Vector3d> acc(n), gyro(n);
  for (int k = 0; k < n; ++k) {
    acc[k] = s.specificForce(k * dt, kG);
    gyro[k] = s.omega(k * dt);
  }
  for (auto scheme : {ImuIntegrationScheme::kEuler, ImuIntegrationScheme::kMidpoint}) {
    const ImuParams params = noiseParams(scheme);
    // Final 15-vector [δφ, δv, δp, b_g, b_a] for per-step perturbations.
    // noise: n×12 = [n_g, n_a, w_bg, w_ba] per step; bias at step k = Σ_{m<k} w_m.
    auto run = [&](const Eigen::Matrix<double, Eigen::Dynamic, 12>& noise) {
      PreintegratedImu pim(params);
      Vector3d bg = Vector3d::Zero(), ba = Vector3d::Zero();
      for (int k = 0; k < n; ++k) {
        const Vector3d ng = noise.row(k).segment<3>(0).transpose();
        const Vector3d na = noise.row(k).segment<3>(3).transpose();
        EXPECT_TRUE(pim.integrate(acc[k] + ba + na, gyro[k] + bg + ng, dt).ok());
        bg += noise.row(k).segment<3>(6).transpose();
        ba += noise.row(k).segment<3>(9).transpose();
      }
      struct Out { SO3d R; Vector3d v, p, bg, ba; } o{pim.deltaR(), pim.deltaV(), pim.deltaP(), bg, ba};
      return o;
    };
    const Eigen::Matrix<double, Eigen::Dynamic, 12> zero = Eigen::Matrix<double, Eigen::Dynamic, 12>::Zero(n, 12);
    const auto nominal = run(zero);
    const Eigen::Matrix<double, 12, 1> q = params.discreteNoiseDiagonal(dt);
    Eigen::Matrix<double, 15, 15> Sigma = Eigen::Matrix<double, 15, 15>::Zero();
    const double h = 1e-7;
    for (int k = 0; k < n; ++k) {
      for (int c = 0; c < 12; ++c) {
        auto np = zero, nm = zero;
        np(k, c) = h;
        nm(k, c) = -h;
        const auto a = run(np), b = run(nm);
        Eigen::Matrix<double, 15, 1> col;
        col.segment<3>(0) = ((nominal.R.inverse() * a.R).log() - (nominal.R.inverse() * b.R).log()) / (2 * h);
        col.segment<3>(3) = (a.v - b.v) / (2 * h);
        col.segment<3>(6) = (a.p - b.p) / (2 * h);
        col.segment<3>(9) = (a.bg - b.bg) / (2 * h);
        col.segment<3>(12) = (a.ba - b.ba) / (2 * h);
        Sigma += q(c) * col * col.transpose();
      }
    }
    PreintegratedImu pim(params, ImuBias(), PreintegrationCovariance::k15x15);
    for (int k = 0; k < n; ++k) ASSERT_TRUE(pim.integrate(acc[k], gyro[k], dt).ok());
    // The last step's bias increments do not influence the deltas; the analytic bias block
    // (random walk over Δt) includes them, as does Sigma.
    const auto S = pim.covariance15();
    const double scale = Sigma.cwiseAbs().maxCoeff();
    EXPECT_LT((S - Sigma).cwiseAbs().maxCoeff(), 1e-5 * scale) << "analytic\n" << S << "\nnumeric\n" << Sigma;
    // The 9x9 mode gives the same preintegration block without the bias walk.
    Eigen::Matrix<double, 15, 15> Sigma9 = Eigen::Matrix<double, 15, 15>::Zero();
    for (int k = 0; k < n; ++k) {
      for (int c = 0; c < 6; ++c) {
        auto np = zero, nm = zero;
        np(k, c) = h;
        nm(k, c) = -h;
        const auto a = run(np), b = run(nm);
        Eigen::Matrix<double, 15, 1> col = Eigen::Matrix<double, 15, 1>::Zero();
        col.segment<3>(0) = ((nominal.R.inverse() * a.R).log() - (nominal.R.inverse() * b.R).log()) / (2 * h);
        col.segment<3>(3) = (a.v - b.v) / (2 * h);
        col.segment<3>(6) = (a.p - b.p) / (2 * h);
        Sigma9 += q(c) * col * col.transpose();
      }
    }
    PreintegratedImu pim9(params, ImuBias(), PreintegrationCovariance::k9x9);
    for (int k = 0; k < n; ++k) ASSERT_TRUE(pim9.integrate(acc[k], gyro[k], dt).ok());
    EXPECT_LT((pim9.covariance() - Sigma9.topLeftCorner<9, 9>()).cwiseAbs().maxCoeff(),
              1e-5 * Sigma9.cwiseAbs().maxCoeff());
  }
}

// Wilson–Hilferty approximation of the chi-square quantile.
double chi2Quantile(double dof, double z) {
  const double a = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - a + z * std::sqrt(a), 3.0);
}

// Monte Carlo: noisy measurements (white noise and a random-walk bias) vs the noise-free
// preintegration; the average NEES of the 15-vector must lie inside the 95 % chi-square bounds.
TEST(Preintegration, MonteCarloNeesInside95PercentBounds) {
  const CircleSinusoidal s;
  const int n = 200, runs = 400;
  const double dt = 0.005;
  for (auto scheme : {ImuIntegrationScheme::kEuler, ImuIntegrationScheme::kMidpoint}) {
    for (auto mode : {PreintegrationCovariance::k9x9, PreintegrationCovariance::k15x15}) {
      ImuParams params = noiseParams(scheme);
      if (mode == PreintegrationCovariance::k9x9) {
        params.gyro_bias_random_walk = 0.0;
        params.acc_bias_random_walk = 0.0;
      }
      PreintegratedImu ref(params, ImuBias(), mode);
      std::vector<Vector3d> acc(n), gyro(n);
      for (int k = 0; k < n; ++k) {
        acc[k] = s.specificForce(k * dt, kG);
        gyro[k] = s.omega(k * dt);
        ASSERT_TRUE(ref.integrate(acc[k], gyro[k], dt).ok());
      }
      const int dim = mode == PreintegrationCovariance::k15x15 ? 15 : 9;
      const Eigen::MatrixXd Sigma = ref.covariance15().topLeftCorner(dim, dim);
      const Eigen::MatrixXd info = Sigma.inverse();
      const Eigen::Matrix<double, 12, 1> q = params.discreteNoiseDiagonal(dt);
      std::mt19937 rng(1234);
      std::normal_distribution<double> N01(0.0, 1.0);
      auto randn3 = [&](double var) {
        Vector3d x = Vector3d::Zero();
        for (int c = 0; c < 3; ++c) x[c] = N01(rng) * std::sqrt(var);
        return x;
      };
      double nees_sum = 0.0;
      for (int r = 0; r < runs; ++r) {
        PreintegratedImu pim(params, ImuBias(), mode);
        Vector3d bg = Vector3d::Zero(), ba = Vector3d::Zero();
        for (int k = 0; k < n; ++k) {
          ASSERT_TRUE(pim.integrate(acc[k] + ba + randn3(q(3)), gyro[k] + bg + randn3(q(0)), dt).ok());
          bg += randn3(q(6));
          ba += randn3(q(9));
        }
        Eigen::VectorXd e(dim);
        e.segment<3>(0) = (ref.deltaR().inverse() * pim.deltaR()).log();
        e.segment<3>(3) = pim.deltaV() - ref.deltaV();
        e.segment<3>(6) = pim.deltaP() - ref.deltaP();
        if (dim == 15) {
          e.segment<3>(9) = bg;
          e.segment<3>(12) = ba;
        }
        nees_sum += e.dot(info * e);
      }
      const double dof = static_cast<double>(dim) * runs;
      const double lo = chi2Quantile(dof, -1.959964) / runs;
      const double hi = chi2Quantile(dof, 1.959964) / runs;
      const double nees = nees_sum / runs;
      std::printf("[ MC NEES  ] scheme %s, %dx%d: average NEES %.3f (95%% bounds [%.3f, %.3f], %d runs)\n",
                  scheme == ImuIntegrationScheme::kEuler ? "euler" : "midpoint", dim, dim, nees, lo, hi, runs);
      EXPECT_GT(nees, lo);
      EXPECT_LT(nees, hi);
    }
  }
}

// Average NEES of e = [δφ, δv, δp, Δb_g, Δb_a] over `runs` noisy integrations (white noise and a
// random-walk bias) of n steps of dt against covariance15() of the noise-free preintegration.
double averageNees15(const ImuParams& params, PreintegrationCovariance mode, int n, double dt, int runs) {
  const CircleSinusoidal s;
  PreintegratedImu ref(params, ImuBias(), mode);
  std::vector<Vector3d> acc(n), gyro(n);
  for (int k = 0; k < n; ++k) {
    acc[k] = s.specificForce(k * dt, kG);
    gyro[k] = s.omega(k * dt);
    if (!ref.integrate(acc[k], gyro[k], dt).ok()) return -1.0;
  }
  const Eigen::Matrix<double, 15, 15> info = ref.covariance15().inverse();
  const Eigen::Matrix<double, 12, 1> q = params.discreteNoiseDiagonal(dt);
  std::mt19937 rng(4321);
  std::normal_distribution<double> N01(0.0, 1.0);
  auto randn3 = [&](double var) -> Vector3d {
    return Vector3d(N01(rng), N01(rng), N01(rng)) * std::sqrt(var);
  };
  double nees_sum = 0.0;
  for (int r = 0; r < runs; ++r) {
    PreintegratedImu pim(params, ImuBias(), mode);
    Vector3d bg = Vector3d::Zero(), ba = Vector3d::Zero();
    for (int k = 0; k < n; ++k) {
      if (!pim.integrate(acc[k] + ba + randn3(q(3)), gyro[k] + bg + randn3(q(0)), dt).ok()) return -1.0;
      bg += randn3(q(6));
      ba += randn3(q(9));
    }
    Eigen::Matrix<double, 15, 1> e;
    e.segment<3>(0) = (ref.deltaR().inverse() * pim.deltaR()).log();
    e.segment<3>(3) = pim.deltaV() - ref.deltaV();
    e.segment<3>(6) = pim.deltaP() - ref.deltaP();
    e.segment<3>(9) = bg;
    e.segment<3>(12) = ba;
    nees_sum += e.dot(info * e);
  }
  return nees_sum / runs;
}

// The 9x9 mode (GTSAM's ImuFactor split: no correlation between the deltas and the bias change,
// the bias walk as a separate block) with the bias walk ON and the EuRoC IMU (ADIS16448, 200 Hz):
// consistent over short keyframe intervals (0.2 s), where the drift within the interval is small
// against the white noise. Over 1 s the neglected drift makes it overconfident (printed, see
// docs/imu.md "Numbers"); the 15x15 mode models it.
TEST(Preintegration, NineByNineModeWithBiasWalkIsConsistentOverShortIntervals) {
  ImuParams params = ImuParams::adis16448();
  params.scheme = ImuIntegrationScheme::kMidpoint;
  params.max_dt = 0.5;
  const double dt = 0.005;
  const int runs = 400;
  const double dof = 15.0 * runs;
  const double lo = chi2Quantile(dof, -1.959964) / runs, hi = chi2Quantile(dof, 1.959964) / runs;
  const double nees_short = averageNees15(params, PreintegrationCovariance::k9x9, 40, dt, runs);
  const double nees_long9 = averageNees15(params, PreintegrationCovariance::k9x9, 200, dt, runs);
  const double nees_long15 = averageNees15(params, PreintegrationCovariance::k15x15, 200, dt, runs);
  std::printf("[ MC NEES  ] ADIS16448 with bias walk, 15-vector: 9x9 mode 0.2 s %.3f, 1 s %.3f; "
              "15x15 mode 1 s %.3f (95%% bounds [%.3f, %.3f], %d runs)\n",
              nees_short, nees_long9, nees_long15, lo, hi, runs);
  EXPECT_GT(nees_short, lo);
  EXPECT_LT(nees_short, hi);
  // The neglected drift can only add error that the 9x9 covariance does not explain.
  EXPECT_GT(nees_long9, nees_long15);
}

TEST(Preintegration, MergeEqualsSequentialIntegration) {
  const CircleSinusoidal s;
  for (auto mode : {PreintegrationCovariance::k9x9, PreintegrationCovariance::k15x15}) {
    const ImuParams params = noiseParams(ImuIntegrationScheme::kMidpoint);
    ImuBias b;
    b.gyro = Vector3d(0.01, 0.02, -0.01);
    b.acc = Vector3d(0.1, 0.0, -0.1);
    const auto samples = test::sampleScenario(s, 0.0, 2.0, 400, kG);
    PreintegratedImu all(params, b, mode), first(params, b, mode), second(params, b, mode);
    for (std::size_t k = 0; k < samples.size(); ++k) {
      ASSERT_TRUE(all.integrate(samples[k]).ok());
      if (k <= 150) { ASSERT_TRUE(first.integrate(samples[k]).ok()); }
      if (k >= 150) { ASSERT_TRUE(second.integrate(samples[k]).ok()); }
    }
    ASSERT_TRUE(first.merge(second).ok());
    EXPECT_NEAR(first.deltaT(), all.deltaT(), 1e-12);
    EXPECT_LT((first.deltaR().inverse() * all.deltaR()).log().norm(), 1e-12);
    EXPECT_LT((first.deltaV() - all.deltaV()).norm(), 1e-11);
    EXPECT_LT((first.deltaP() - all.deltaP()).norm(), 1e-11);
    EXPECT_LT((first.biasJacobian() - all.biasJacobian()).cwiseAbs().maxCoeff(), 1e-10);
    const auto S1 = first.covariance15(), S2 = all.covariance15();
    EXPECT_LT((S1 - S2).cwiseAbs().maxCoeff(), 1e-10 * S2.cwiseAbs().maxCoeff());
    // Merging continues the stream: the next sample integrates as in `all`.
    const ImuSample extra = s.sample(2.005, kG);
    ASSERT_TRUE(first.integrate(extra).ok());
    ASSERT_TRUE(all.integrate(extra).ok());
    EXPECT_LT((first.deltaP() - all.deltaP()).norm(), 1e-11);
    // Different bias linearisation points are refused and leave `first` unchanged.
    ImuBias other = b;
    other.acc.x() += 0.1;
    PreintegratedImu third(params, other, mode);
    const Vector3d p_before = first.deltaP();
    EXPECT_EQ(first.merge(third).code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(first.deltaP(), p_before);
  }
}

TEST(Preintegration, BadInputGivesStatusesAndCountersNeverNaN) {
  ImuParams params = noiseParams(ImuIntegrationScheme::kMidpoint);
  params.max_dt = 0.02;
  params.gyro_saturation = 10.0;
  params.acc_saturation = 100.0;
  PreintegratedImu pim(params);
  const CircleSinusoidal s;
  ASSERT_TRUE(pim.integrate(s.sample(0.0, kG)).ok());
  ASSERT_TRUE(pim.integrate(s.sample(0.005, kG)).ok());
  ASSERT_TRUE(pim.integrate(s.sample(0.010, kG)).ok());
  const auto R0 = pim.deltaR();
  const Vector3d v0 = pim.deltaV(), p0 = pim.deltaP();
  const auto S0 = pim.covariance15();
  const double T0 = pim.deltaT();
  auto unchanged = [&]() {
    EXPECT_TRUE(pim.deltaR().isApprox(R0, 0.0));
    EXPECT_EQ(pim.deltaV(), v0);
    EXPECT_EQ(pim.deltaP(), p0);
    EXPECT_EQ(pim.covariance15(), S0);
    EXPECT_EQ(pim.deltaT(), T0);
    EXPECT_TRUE(pim.deltaV().allFinite() && pim.covariance15().allFinite());
  };
  // Duplicate stamp.
  EXPECT_EQ(pim.integrate(s.sample(0.010, kG)).code(), StatusCode::kInvalidArgument);
  unchanged();
  // Time going backwards.
  EXPECT_EQ(pim.integrate(s.sample(0.007, kG)).code(), StatusCode::kInvalidArgument);
  unchanged();
  // NaN in gyro, acc, stamp.
  ImuSample bad = s.sample(0.015, kG);
  bad.gyro_imu.y() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(pim.integrate(bad).code(), StatusCode::kInvalidArgument);
  bad = s.sample(0.015, kG);
  bad.acc_imu.z() = std::numeric_limits<double>::infinity();
  EXPECT_EQ(pim.integrate(bad).code(), StatusCode::kInvalidArgument);
  bad = s.sample(0.015, kG);
  bad.stamp = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(pim.integrate(bad).code(), StatusCode::kInvalidArgument);
  unchanged();
  // Saturated.
  bad = s.sample(0.015, kG);
  bad.gyro_imu.x() = 12.0;
  EXPECT_EQ(pim.integrate(bad).code(), StatusCode::kOutOfRange);
  bad.gyro_imu.x() = 0.0;
  bad.acc_imu.x() = -150.0;
  EXPECT_EQ(pim.integrate(bad).code(), StatusCode::kOutOfRange);
  unchanged();
  // Explicit-dt interface.
  EXPECT_EQ(pim.integrate(Vector3d::Zero(), Vector3d::Zero(), 0.0).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(pim.integrate(Vector3d::Zero(), Vector3d::Zero(), -0.01).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(pim.integrate(Vector3d::Zero(), Vector3d::Zero(), std::nan("")).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(pim.integrate(Vector3d::Zero(), Vector3d::Zero(), 0.5).code(), StatusCode::kOutOfRange);
  unchanged();
  // A good sample after all this still integrates (15 ms since the last good one).
  ASSERT_TRUE(pim.integrate(s.sample(0.025, kG)).ok());
  // A gap: refused, and every later sample too until reset().
  EXPECT_EQ(pim.integrate(s.sample(0.100, kG)).code(), StatusCode::kOutOfRange);
  EXPECT_EQ(pim.integrate(s.sample(0.105, kG)).code(), StatusCode::kOutOfRange);
  EXPECT_NEAR(pim.deltaT(), 0.025, 1e-12);
  const ImuInputCounters& c = pim.counters();
  EXPECT_EQ(c.duplicate_stamps, 1u);
  EXPECT_EQ(c.non_positive_dt, 3u);  // backwards + dt = 0 + dt < 0 (explicit)
  EXPECT_EQ(c.non_finite, 4u);
  EXPECT_EQ(c.saturated, 2u);
  EXPECT_EQ(c.gaps, 3u);
  EXPECT_EQ(c.intervals_integrated, 3u);
  EXPECT_TRUE(pim.deltaP().allFinite());
  pim.reset();
  EXPECT_TRUE(pim.integrate(s.sample(0.105, kG)).ok());
  EXPECT_TRUE(pim.integrate(s.sample(0.110, kG)).ok());
  EXPECT_NEAR(pim.deltaT(), 0.005, 1e-12);
}

TEST(ImuParams, ValidateAndNamedConstructors) {
  EXPECT_TRUE(ImuParams::makeZUp().validate().ok());
  EXPECT_EQ(ImuParams::makeZUp(9.8).gravity_world, Vector3d(0, 0, -9.8));
  EXPECT_EQ(ImuParams::makeZDown(9.8).gravity_world, Vector3d(0, 0, 9.8));
  const ImuParams adis = ImuParams::adis16448();
  EXPECT_TRUE(adis.validate().ok());
  EXPECT_DOUBLE_EQ(adis.gyro_noise_density, 1.6968e-4);
  EXPECT_DOUBLE_EQ(adis.acc_bias_random_walk, 3.0e-3);
  ImuParams bad = adis;
  bad.gyro_noise_density = -1.0;
  bad.max_dt = 0.0;
  bad.gravity_world = Vector3d::Zero();
  const Status st = bad.validate();
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("gyro_noise_density"), std::string::npos);
  EXPECT_NE(st.message().find("max_dt"), std::string::npos);
  EXPECT_NE(st.message().find("gravity_world"), std::string::npos);
  const auto q = adis.discreteNoiseDiagonal(0.005);
  EXPECT_NEAR(q(0), 1.6968e-4 * 1.6968e-4 / 0.005, 1e-20);
  EXPECT_NEAR(q(11), 3e-3 * 3e-3 * 0.005, 1e-20);
}

}  // namespace
}  // namespace lvi::imu
