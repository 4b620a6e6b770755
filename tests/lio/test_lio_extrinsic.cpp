// Online LiDAR–IMU extrinsic estimation (LioConfig::estimate_extrinsic): the point-to-plane
// Jacobian w.r.t. the extrinsic against numeric differences, the measurement model's normal
// equations, and on the simulator's `handheld` scenario the convergence of a wrong extrinsic
// (2°, 5 cm off) to the truth, with a lower ATE than the same wrong extrinsic held fixed.
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/eval/ate.hpp"
#include "lvi/lio/extrinsic_measurement.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"
#include "lvi_test/numeric_diff.hpp"

namespace {

using XE = lvi::imu::NavStateWithExtrinsics;
namespace tag = lvi::imu::tag;

XE randomState(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  auto v3 = [&] { return Eigen::Vector3d(n(rng), n(rng), n(rng)); };
  XE x;
  x.get<tag::R_world_imu>() = lvi::SO3d::exp(v3());
  x.get<tag::p_world_imu>() = 10.0 * v3();
  x.get<tag::v_world_imu>() = v3();
  x.get<tag::R_imu_lidar>() = lvi::SO3d::exp(0.3 * v3());
  x.get<tag::t_imu_lidar>() = 0.2 * v3();
  return x;
}

TEST(LioExtrinsic, PointToPlaneJacobianMatchesNumericDifferences) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const XE x = randomState(rng);
    const Eigen::Vector3d p_lidar(5.0 * n(rng), 5.0 * n(rng), n(rng));
    const Eigen::Vector3d normal = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Vector3d q(n(rng), n(rng), n(rng));
    auto residual = [&](const XE& s) {
      Eigen::Matrix<double, 1, 1> r;
      r(0) = lvi::pointToPlaneWithExtrinsic(s.get<tag::R_world_imu>(), s.get<tag::p_world_imu>(),
                                            s.get<tag::R_imu_lidar>(), s.get<tag::t_imu_lidar>(),
                                            p_lidar, normal, q, nullptr, nullptr, nullptr, nullptr);
      return r;
    };
    const Eigen::Matrix<double, 1, XE::kDoF> J_num = lvi::test::numericJacobian(residual, x);
    Eigen::Matrix<double, 1, 3> J_R, J_p, J_Ril, J_til;
    const double r = lvi::pointToPlaneWithExtrinsic(
        x.get<tag::R_world_imu>(), x.get<tag::p_world_imu>(), x.get<tag::R_imu_lidar>(),
        x.get<tag::t_imu_lidar>(), p_lidar, normal, q, &J_R, &J_p, &J_Ril, &J_til);
    EXPECT_NEAR(r, residual(x)(0), 1e-12);
    Eigen::Matrix<double, 1, XE::kDoF> J = Eigen::Matrix<double, 1, XE::kDoF>::Zero();
    J.segment<3>(XE::offset<tag::R_world_imu>()) = J_R;
    J.segment<3>(XE::offset<tag::p_world_imu>()) = J_p;
    J.segment<3>(XE::offset<tag::R_imu_lidar>()) = J_Ril;
    J.segment<3>(XE::offset<tag::t_imu_lidar>()) = J_til;
    LVI_EXPECT_MATRIX_NEAR(J, J_num, 1e-6);
    // The rotation row agrees with PointToPlaneResidual's SE(3) extrinsic Jacobian.
    const lvi::PointToPlaneResidual<double> res(p_lidar, normal, q);
    Eigen::Matrix<double, 1, 6> J_se3;
    const lvi::SE3d T_il(x.get<tag::R_imu_lidar>(), x.get<tag::t_imu_lidar>());
    res(lvi::SE3d(x.get<tag::R_world_imu>(), x.get<tag::p_world_imu>()), T_il, nullptr, &J_se3);
    LVI_EXPECT_MATRIX_NEAR(J_Ril, J_se3.head<3>(), 1e-9);
  }
}

// Three planes (floor and two walls) in a voxel map; the model's HᵀR⁻¹H and HᵀR⁻¹r must be the
// sums over its correspondences of numeric-difference Jacobians.
TEST(LioExtrinsic, MeasurementNormalEquationsMatchNumericJacobians) {
  auto map = lvi::VoxelMap::create(lvi::VoxelMapConfig{});
  ASSERT_TRUE(map.ok());
  std::vector<Eigen::Vector3d> world;
  for (double a = -4.0; a <= 4.0; a += 0.1)
    for (double b = -4.0; b <= 4.0; b += 0.1) {
      world.emplace_back(a, b, 0.0);         // floor
      world.emplace_back(a, 4.0, b + 4.0);   // wall y = 4
      world.emplace_back(4.0, a, b + 4.0);   // wall x = 4
    }
  map->insert(world);
  XE x;
  x.get<tag::p_world_imu>() = Eigen::Vector3d(0.1, -0.2, 1.5);
  x.get<tag::R_world_imu>() = lvi::SO3d::exp(Eigen::Vector3d(0.02, -0.01, 0.3));
  x.get<tag::R_imu_lidar>() = lvi::SO3d::exp(Eigen::Vector3d(0.01, 0.02, -0.03));
  x.get<tag::t_imu_lidar>() = Eigen::Vector3d(0.05, 0.0, 0.1);
  // Scan points: the world points seen from a slightly different pose (residuals of a few cm).
  const lvi::SE3d T_world_lidar_true =
      lvi::SE3d(lvi::SO3d::exp(Eigen::Vector3d(0.0, 0.0, 0.31)), Eigen::Vector3d(0.12, -0.18, 1.62));
  std::vector<Eigen::Vector3d> scan;
  for (std::size_t i = 0; i < world.size(); i += 37) scan.push_back(T_world_lidar_true.inverse() * world[i]);
  lvi::ScanToMapConfig cfg;
  lvi::PointToPlaneExtrinsicMeasurement<XE> model(*map, scan, cfg);
  lvi::NormalEquations<XE::kDoF> ne;
  ne.HtRinvH.setZero();
  ne.HtRinvr.setZero();
  ASSERT_TRUE(model.accumulate(x, ne).ok());
  ASSERT_GT(model.correspondences().size(), 100u);
  Eigen::Matrix<double, XE::kDoF, XE::kDoF> A = Eigen::Matrix<double, XE::kDoF, XE::kDoF>::Zero();
  Eigen::Matrix<double, XE::kDoF, 1> b = Eigen::Matrix<double, XE::kDoF, 1>::Zero();
  for (const auto& c : model.correspondences()) {
    auto f = [&](const XE& s) {
      const lvi::SE3d T = lvi::SE3d(s.get<tag::R_world_imu>(), s.get<tag::p_world_imu>()) *
                          lvi::SE3d(s.get<tag::R_imu_lidar>(), s.get<tag::t_imu_lidar>());
      Eigen::Matrix<double, 1, 1> r;
      r(0) = c.n_world.dot(T * scan[c.index] - c.q_world);
      return r;
    };
    const Eigen::Matrix<double, 1, XE::kDoF> J = lvi::test::numericJacobian(f, x);
    A += J.transpose() * J / c.variance;
    b += J.transpose() * f(x)(0) / c.variance;
  }
  const double scale = A.cwiseAbs().maxCoeff();
  LVI_EXPECT_MATRIX_NEAR(ne.HtRinvH / scale, A / scale, 1e-7);
  LVI_EXPECT_MATRIX_NEAR(ne.HtRinvr / scale, b / scale, 1e-7);
  EXPECT_EQ(ne.num_residuals, static_cast<Eigen::Index>(model.correspondences().size()));
}

struct HandheldRun {
  double ate = std::numeric_limits<double>::infinity();
  std::size_t sweeps = 0, refused = 0;
  lvi::SE3d T_imu_lidar_final;
  Eigen::Matrix<double, 6, 1> std_final = Eigen::Matrix<double, 6, 1>::Zero();
  double rot_err_deg_final = 0.0, trans_err_m_final = 0.0;
  double rot_err_deg_max_last_half = 0.0, trans_err_m_max_last_half = 0.0;
};

// handheld (Livox-Avia-like LiDAR, aggressive 6-DoF motion), seed 1.
HandheldRun runHandheld(const lvi::SE3d& T_imu_lidar_start, bool estimate, double duration) {
  lvi::sim::ScenarioOptions opt;
  opt.duration = duration;
  auto scenario = lvi::sim::makeScenario("handheld", opt);
  EXPECT_TRUE(scenario.ok()) << scenario.status();
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  shared->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(shared);
  EXPECT_TRUE(sim.ok()) << sim.status();
  lvi::LioConfig config;
  config.T_imu_lidar = T_imu_lidar_start;
  config.imu.gravity_world = shared->sensors.imu.gravity_world;
  config.estimate_extrinsic = estimate;
  auto odo = lvi::LioOdometry::create(config);
  EXPECT_TRUE(odo.ok()) << odo.status();
  const lvi::SE3d truth = shared->sensors.T_imu_lidar;
  std::vector<lvi::SE3d> est, gt;
  HandheldRun run;
  lvi::sim::SimEvent ev;
  const double t_half = shared->t_start + 0.5 * shared->duration();
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      EXPECT_TRUE(odo->addImu(ev.imu).ok());
      continue;
    }
    if (ev.type != lvi::sim::SimEvent::Type::kLidar) continue;
    auto frame = odo->addLidar(ev.cloud);
    if (!frame) {
      ++run.refused;
      continue;
    }
    ++run.sweeps;
    est.push_back(frame->T_world_imu);
    gt.push_back(shared->T_world_imu(frame->stamp_end - shared->sensors.lidar_time_offset));
    const lvi::SE3d err = truth.inverse() * frame->T_imu_lidar;
    run.rot_err_deg_final = err.so3().log().norm() * 180.0 / M_PI;
    run.trans_err_m_final = (frame->T_imu_lidar.translation() - truth.translation()).norm();
    run.T_imu_lidar_final = frame->T_imu_lidar;
    run.std_final = frame->extrinsic_std;
    if (frame->stamp_end > t_half) {
      run.rot_err_deg_max_last_half = std::max(run.rot_err_deg_max_last_half, run.rot_err_deg_final);
      run.trans_err_m_max_last_half = std::max(run.trans_err_m_max_last_half, run.trans_err_m_final);
    }
    if (!estimate) {
      EXPECT_EQ(frame->extrinsic_std.norm(), 0.0);
      EXPECT_EQ((frame->T_imu_lidar.matrix() - T_imu_lidar_start.matrix()).norm(), 0.0);
    }
  }
  EXPECT_TRUE(sim->status().ok()) << sim->status();
  auto ate = lvi::eval::computeAte(gt, est, lvi::eval::Alignment::kSE3);
  EXPECT_TRUE(ate.ok()) << ate.status();
  if (ate) run.ate = ate->translation_m.rmse;
  return run;
}

TEST(LioExtrinsic, HandheldWrongExtrinsicConvergesAndBeatsTheFixedWrongOne) {
  lvi::sim::ScenarioOptions opt;
  auto scenario = lvi::sim::makeScenario("handheld", opt);
  ASSERT_TRUE(scenario.ok());
  const lvi::SE3d truth = scenario->sensors.T_imu_lidar;
  // 2° about a skew axis and 5 cm off.
  const double kDeg = M_PI / 180.0;
  const lvi::SE3d offset(lvi::SO3d::exp(2.0 * kDeg * Eigen::Vector3d(1.0, -1.0, 1.0).normalized()),
                         Eigen::Vector3d(0.03, -0.03, 0.028));
  const lvi::SE3d wrong = truth * offset;
  const double duration = 30.0;  // [s]
  const HandheldRun fixed_wrong = runHandheld(wrong, false, duration);
  const HandheldRun estimated = runHandheld(wrong, true, duration);
  std::printf("handheld %.0f s: ATE wrong fixed %.4f m, wrong estimated %.4f m\n", duration,
              fixed_wrong.ate, estimated.ate);
  std::printf("extrinsic error: start %.3f deg %.4f m; final %.3f deg %.4f m (σ %.3f deg, %.4f m); "
              "max over the last half %.3f deg %.4f m\n",
              offset.so3().log().norm() / kDeg, offset.translation().norm(),
              estimated.rot_err_deg_final, estimated.trans_err_m_final,
              estimated.std_final.head<3>().norm() / kDeg, estimated.std_final.tail<3>().norm(),
              estimated.rot_err_deg_max_last_half, estimated.trans_err_m_max_last_half);
  RecordProperty("ate_wrong_fixed_m", std::to_string(fixed_wrong.ate));
  RecordProperty("ate_wrong_estimated_m", std::to_string(estimated.ate));
  EXPECT_EQ(estimated.refused, 0u);
  EXPECT_EQ(fixed_wrong.sweeps, estimated.sweeps);
  // Converged: under 0.3° and 2 cm (from 2° and 5.1 cm) over the whole second half (measured:
  // 0.20°, 1.2 cm, docs/lio.md).
  EXPECT_LT(estimated.rot_err_deg_max_last_half, 0.3);
  EXPECT_LT(estimated.trans_err_m_max_last_half, 0.02);
  // The reported σ shrank well below the prior (0.05 rad, 0.1 m). It is not asserted to cover the
  // error: like the pose covariance it is optimistic (σ 0.025°, 2 mm against 0.15°, 1.1 cm),
  // the point-to-plane residuals being treated as independent.
  const lvi::LioConfig defaults;
  EXPECT_LT(estimated.std_final.head<3>().maxCoeff(), 0.2 * defaults.extrinsic_rotation_std);
  EXPECT_LT(estimated.std_final.tail<3>().maxCoeff(), 0.2 * defaults.extrinsic_translation_std);
  EXPECT_GT(estimated.std_final.minCoeff(), 0.0);
  // Estimating beats holding the wrong extrinsic.
  EXPECT_LT(estimated.ate, fixed_wrong.ate);
}

TEST(LioExtrinsic, ConfigurationErrors) {
  lvi::LioConfig c;
  c.estimate_extrinsic = true;
  EXPECT_TRUE(c.validate().ok());
  c.extrinsic_rotation_std = 0.0;
  EXPECT_FALSE(c.validate().ok());
  c = lvi::LioConfig();
  c.estimate_extrinsic = true;
  c.extrinsic_translation_walk = -1.0;
  EXPECT_FALSE(c.validate().ok());
  c = lvi::LioConfig();
  c.estimate_extrinsic = true;
  c.mode = lvi::OdometryMode::kLidarOnly;
  EXPECT_FALSE(c.validate().ok());
  c = lvi::LioConfig();
  c.estimate_extrinsic = true;
  c.visual_update = true;
  EXPECT_FALSE(c.validate().ok());
}

}  // namespace
