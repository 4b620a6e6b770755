// PoseGraph with IMU factors (motion states [v, b_g, b_a] per keyframe): on an analytic
// trajectory with exact, biased IMU samples, a GPS-like graph (IMU factors + a position prior per
// keyframe, as the paper's unary GPS factors) recovers every orientation, velocity and the
// accelerometer bias from a perturbed, zero-bias start; bad use gives errors.
#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "lvi/backend/pose_graph.hpp"
#include "lvi/imu/preintegration.hpp"

namespace lvi::backend {
namespace {

// World motion: p(t) = (6 sin(0.4t), 4 (1 − cos(0.3t)), 0.5 sin(0.2t)), R(t) = Exp(w t) with a
// constant body rate w; gravity g = (0, 0, −9.81). Specific force f = Rᵀ (a − g).
const Eigen::Vector3d kW(0.05, -0.08, 0.3);
const Eigen::Vector3d kG(0.0, 0.0, -9.81);
SO3d rotationAt(double t) { return SO3d::exp(kW * t); }
Eigen::Vector3d positionAt(double t) {
  return {6 * std::sin(0.4 * t), 4 * (1 - std::cos(0.3 * t)), 0.5 * std::sin(0.2 * t)};
}
Eigen::Vector3d velocityAt(double t) {
  return {2.4 * std::cos(0.4 * t), 1.2 * std::sin(0.3 * t), 0.1 * std::cos(0.2 * t)};
}
Eigen::Vector3d accelerationAt(double t) {
  return {-0.96 * std::sin(0.4 * t), 0.36 * std::cos(0.3 * t), -0.02 * std::sin(0.2 * t)};
}

struct Truth {
  std::vector<SE3d> poses;
  std::vector<Eigen::Vector3d> velocities;
  std::vector<imu::PreintegratedImu> preintegrations;  // k → k+1
};

Truth makeTruth(int keyframes, double interval, const imu::ImuBias& bias_true, const imu::ImuParams& params) {
  Truth truth;
  const double dt = 0.005;
  const int steps = static_cast<int>(std::lround(interval / dt));
  for (int k = 0; k < keyframes; ++k) {
    const double t0 = k * interval;
    truth.poses.emplace_back(rotationAt(t0), positionAt(t0));
    truth.velocities.push_back(velocityAt(t0));
    if (k + 1 == keyframes) break;
    imu::PreintegratedImu pim(params, imu::ImuBias(), imu::PreintegrationCovariance::k15x15);
    for (int s = 0; s <= steps; ++s) {
      const double t = t0 + s * dt;
      ImuSample sample;
      sample.stamp = t;
      sample.gyro_imu = kW + bias_true.gyro;
      sample.acc_imu = rotationAt(t).inverse() * (accelerationAt(t) - kG) + bias_true.acc;
      EXPECT_TRUE(pim.integrate(sample).ok());
    }
    truth.preintegrations.push_back(pim);
  }
  return truth;
}

imu::ImuParams params() {
  imu::ImuParams p = imu::ImuParams::adis16448();
  p.gravity_world = kG;
  return p;
}

TEST(PoseGraphImu, ImuAndPositionFactorsRecoverAttitudeVelocityAndAccelerometerBias) {
  imu::ImuBias bias_true;
  bias_true.acc << 0.08, -0.05, 0.12;  // [m/s²], estimated back by the graph
  const int n = 16;
  const Truth truth = makeTruth(n, 0.5, bias_true, params());
  PoseGraph graph;
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int k = 0; k < n; ++k) {
    Eigen::Matrix<double, 6, 1> d;
    for (int c = 0; c < 6; ++c) d[c] = (k == 0 ? 0.0 : (c < 3 ? 0.05 : 0.3)) * noise(rng);
    ASSERT_TRUE(graph.addPose(k, truth.poses[k] * SE3d::exp(d)).ok());
    MotionState m;
    m.v_world = truth.velocities[k] + (k == 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(0.3, -0.2, 0.1));
    ASSERT_TRUE(graph.addMotionState(k, m).ok());  // biases start at zero
  }
  // Positions (GPS-like, σ = 1 cm) at every keyframe; nothing else about the first keyframe but
  // a weak zero-mean motion prior (σ = 1 in every unit). Yaw is observable from the
  // accelerations, roll and pitch from gravity.
  for (int k = 0; k < n; ++k) {
    ASSERT_TRUE(graph.addPositionPrior(k, truth.poses[k].translation(), 1e4 * Eigen::Matrix3d::Identity()).ok());
  }
  ASSERT_TRUE(graph.addMotionPrior(0, MotionState(), Eigen::Matrix<double, 9, 9>::Identity()).ok());
  for (int k = 0; k + 1 < n; ++k) ASSERT_TRUE(graph.addImuFactor(k, k + 1, truth.preintegrations[k]).ok());

  {
    // At the truth (with the true biases) every IMU residual is ~0.
    PoseGraph at_truth;
    for (int k = 0; k < n; ++k) {
      ASSERT_TRUE(at_truth.addPose(k, truth.poses[k]).ok());
      MotionState m;
      m.v_world = truth.velocities[k];
      m.bias = bias_true;
      ASSERT_TRUE(at_truth.addMotionState(k, m).ok());
    }
    for (int k = 0; k + 1 < n; ++k) ASSERT_TRUE(at_truth.addImuFactor(k, k + 1, truth.preintegrations[k]).ok());
    auto c = at_truth.cost();
    ASSERT_TRUE(c.ok());
    EXPECT_LT(*c, 1e-2) << "cost at the truth";
  }
  PoseGraphOptions options;
  options.max_iterations = 200;
  auto summary = graph.optimize(options);
  ASSERT_TRUE(summary.ok()) << summary.status();
  EXPECT_TRUE(summary->usable) << summary->termination;
  std::printf("IMU graph: cost %.6g -> %.6g in %d iterations (%s)\n", summary->initial_cost, summary->final_cost,
              summary->iterations, summary->termination.c_str());
  double max_p = 0, max_r = 0, max_v = 0;
  for (int k = 0; k < n; ++k) {
    const SE3d T = *graph.pose(k);
    max_p = std::max(max_p, (T.translation() - truth.poses[k].translation()).norm());
    max_r = std::max(max_r, (truth.poses[k].so3().inverse() * T.so3()).log().norm());
    max_v = std::max(max_v, (graph.motionState(k)->v_world - truth.velocities[k]).norm());
  }
  const MotionState last = *graph.motionState(n - 1);
  std::printf("IMU graph: max errors: position %.2e m, rotation %.2e rad, velocity %.2e m/s; b_a error %.2e m/s^2\n",
              max_p, max_r, max_v, (last.bias.acc - bias_true.acc).norm());
  EXPECT_LT(max_p, 2e-3);  // [m]
  EXPECT_LT(max_r, 4e-3);  // [rad] (yaw is the weakest: observable from accelerations only)
  EXPECT_LT(max_v, 5e-3);  // [m/s]
  EXPECT_LT((last.bias.acc - bias_true.acc).norm(), 0.01) << last.bias.acc.transpose();
  EXPECT_LT(last.bias.gyro.norm(), 1e-3);
}

TEST(PoseGraphImu, BadUseGivesErrorsAndRemovePoseTakesItsImuFactors) {
  const Truth truth = makeTruth(3, 0.5, imu::ImuBias(), params());
  PoseGraph graph;
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(graph.addPose(k, truth.poses[k]).ok());
  EXPECT_EQ(graph.addImuFactor(0, 1, truth.preintegrations[0]).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(graph.addMotionState(7, MotionState()).code(), StatusCode::kNotFound);
  MotionState bad;
  bad.v_world.x() = std::nan("");
  EXPECT_EQ(graph.addMotionState(0, bad).code(), StatusCode::kInvalidArgument);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(graph.addMotionState(k, MotionState()).ok());
  EXPECT_EQ(graph.addMotionState(0, MotionState()).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(graph.addImuFactor(0, 0, truth.preintegrations[0]).status().code(), StatusCode::kInvalidArgument);
  imu::PreintegratedImu empty(params());
  EXPECT_FALSE(graph.addImuFactor(0, 1, empty).ok());
  auto f01 = graph.addImuFactor(0, 1, truth.preintegrations[0]);
  auto f12 = graph.addImuFactor(1, 2, truth.preintegrations[1]);
  ASSERT_TRUE(f01.ok() && f12.ok());
  EXPECT_EQ(*graph.factorType(*f01), FactorType::kImu);
  EXPECT_EQ(graph.addMotionPrior(0, MotionState(), -Eigen::Matrix<double, 9, 9>::Identity()).status().code(),
            StatusCode::kInvalidArgument);
  ASSERT_TRUE(graph.removePose(2).ok());
  EXPECT_FALSE(graph.hasMotionState(2));
  EXPECT_EQ(graph.numFactors(), 1u);
}

}  // namespace
}  // namespace lvi::backend
