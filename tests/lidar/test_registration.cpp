// Scan-to-map registration with the iterated Kalman filter and the point-to-plane measurement:
// a synthetic scan of planes from a perturbed pose, and the real HDL-32E pair in gicp_pair.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "lvi/filter/iterated_kalman_filter.hpp"
#include "lvi/lidar/preprocess.hpp"
#include "lvi/lidar/scan_to_map.hpp"
#include "lvi_test/data.hpp"

namespace {

using lvi::SE3d;
using lvi::SO3d;
using Vec3 = Eigen::Vector3d;
using Mat6 = Eigen::Matrix<double, 6, 6>;

// SO(3) × R³ pose state, tangent [δθ; δp].
struct PoseState {
  static constexpr int kDoF = 6;
  using Tangent = Eigen::Matrix<double, 6, 1>;
  SO3d R;
  Vec3 p = Vec3::Zero();
  PoseState plus(const Tangent& d) const { return {R.plus(d.head<3>()), p + d.tail<3>()}; }
  Tangent minus(const PoseState& o) const {
    return (Tangent() << R.minus(o.R), p - o.p).finished();
  }
  Mat6 J_minus_this(const PoseState& o) const {
    Mat6 J = Mat6::Identity();
    J.topLeftCorner<3, 3>() = SO3d::rightJacobianInverse(R.minus(o.R));
    return J;
  }
  Mat6 J_plus_delta(const Tangent& d) const {
    Mat6 J = Mat6::Identity();
    J.topLeftCorner<3, 3>() = SO3d::rightJacobian(d.head<3>());
    return J;
  }
  SE3d pose() const { return SE3d(R, p); }
};

const auto kPoseOf = [](const PoseState& x) { return x.pose(); };
using Measurement = lvi::PointToPlaneMeasurement<PoseState, decltype(kPoseOf)>;

double rotationErrorDeg(const SE3d& a, const SE3d& b) {
  return a.so3().minus(b.so3()).norm() * 180.0 / M_PI;
}

// A room (floor, ceiling, four walls), a slanted ramp and a pillar, sampled at random.
std::vector<Vec3> sampleRoom(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> pts;
  pts.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double a = u(rng), b = u(rng);
    switch (i % 8) {
      case 0: pts.emplace_back(-10 + 20 * a, -6 + 12 * b, 0.0); break;       // floor
      case 1: pts.emplace_back(-10 + 20 * a, -6 + 12 * b, 5.0); break;       // ceiling
      case 2: pts.emplace_back(-10.0, -6 + 12 * a, 5 * b); break;            // walls
      case 3: pts.emplace_back(10.0, -6 + 12 * a, 5 * b); break;
      case 4: pts.emplace_back(-10 + 20 * a, -6.0, 5 * b); break;
      case 5: pts.emplace_back(-10 + 20 * a, 6.0, 5 * b); break;
      case 6: pts.emplace_back(2 + 4 * a, -5 + 3 * b, 0.5 * (2 + 4 * a) - 1.0); break;  // ramp
      default: pts.emplace_back(-3.0 + 0.6 * (a < 0.5 ? 0 : 1), 1.0 + 0.6 * b, 5 * u(rng));  // pillar
    }
  }
  return pts;
}

TEST(Registration, SyntheticPlanesFromPerturbedPose) {
  std::mt19937 rng(12);
  lvi::VoxelMapConfig mcfg;
  mcfg.voxel_size = 0.5;
  mcfg.max_points_per_voxel = 20;
  mcfg.min_point_distance = 0.05;
  auto map = lvi::VoxelMap::create(mcfg);
  ASSERT_TRUE(map.ok());
  map->insert(sampleRoom(rng, 200000));

  const SE3d T_world_lidar_true(SO3d::exp(Vec3(0.02, -0.03, 0.6)), Vec3(1.0, -0.5, 1.8));
  std::normal_distribution<double> noise(0.0, 0.01);
  std::vector<Vec3> scan;
  for (const Vec3& p_w : sampleRoom(rng, 8000))
    scan.push_back(T_world_lidar_true.inverse() * p_w +
                   Vec3(noise(rng), noise(rng), noise(rng)));

  // Perturbed initial guess: 0.3 m and ~5°.
  PoseState prior{T_world_lidar_true.so3().plus(Vec3(0.04, -0.05, 0.06)),
                  T_world_lidar_true.translation() + Vec3(0.2, -0.15, 0.15)};
  Mat6 P0 = Mat6::Identity();
  P0.topLeftCorner<3, 3>() *= 0.2 * 0.2;
  lvi::IteratedKalmanFilterConfig fcfg;
  fcfg.max_iterations = 20;
  fcfg.convergence_eps = 1e-6;
  lvi::IteratedKalmanFilter<PoseState> filter(prior, P0, fcfg);
  lvi::ScanToMapConfig scfg;
  scfg.point_sigma = 0.01;
  Measurement model(*map, scan, SE3d(), scfg, kPoseOf, 0, 3);
  auto report = filter.update(model);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_TRUE(report->converged);
  EXPECT_GT(model.stats().matched, 6000u);
  const SE3d est = filter.state().pose();
  EXPECT_LT((est.translation() - T_world_lidar_true.translation()).norm(), 0.005);
  EXPECT_LT(rotationErrorDeg(est, T_world_lidar_true), 0.05);
  // The posterior is much tighter than the prior and well conditioned (room: no degeneracy).
  EXPECT_LT(filter.covariance().trace(), 1e-3 * P0.trace());
}

// The model's normal equations (its own residual and Jacobian, written out per point) equal the
// sums over its correspondences of PointToPlaneResidual::evaluate (whose Jacobians are checked
// against central differences in test_point_to_plane), with a non-trivial extrinsic, at the
// association pose and at a nearby pose where the planes are reused.
TEST(Registration, MeasurementNormalEquationsEqualResidualSums) {
  std::mt19937 rng(21);
  lvi::VoxelMapConfig mcfg;
  auto map = lvi::VoxelMap::create(mcfg);
  ASSERT_TRUE(map.ok());
  map->insert(sampleRoom(rng, 100000));
  const SE3d T_imu_lidar(SO3d::exp(Vec3(0.01, 0.02, -0.4)), Vec3(0.1, -0.05, 0.2));
  const SE3d T_world_imu(SO3d::exp(Vec3(0.02, -0.01, 0.3)), Vec3(0.5, 0.2, 1.5));
  std::vector<Vec3> scan;
  for (const Vec3& p_w : sampleRoom(rng, 3000))
    scan.push_back((T_world_imu * T_imu_lidar).inverse() * p_w);
  lvi::ScanToMapConfig scfg;
  scfg.range_bearing_noise = true;  // per-point variances
  Measurement model(*map, scan, T_imu_lidar, scfg, kPoseOf, 3, 0);  // offsets swapped on purpose
  const PoseState x_assoc{T_world_imu.so3(), T_world_imu.translation()};
  const PoseState x_near{T_world_imu.so3().plus(Vec3(3e-4, -2e-4, 1e-4)),
                         T_world_imu.translation() + Vec3(0.003, -0.002, 0.001)};
  for (const PoseState& x : {x_assoc, x_near}) {
    lvi::NormalEquations<6> ne;
    ASSERT_TRUE(model.accumulate(x, ne).ok());
    lvi::NormalEquations<6> ref;
    for (const lvi::PlaneCorrespondence& c : model.correspondences()) {
      const lvi::PointToPlaneResidual<double> res(scan[c.index], c.n_world, c.q_world);
      Eigen::Matrix<double, 1, 3> J_R, J_p;
      const double r = res.evaluate(x.R, x.p, T_imu_lidar, &J_R, &J_p);
      Eigen::Matrix<double, 1, 6> J;
      J << J_p, J_R;  // position at 0, rotation at 3
      ref.add(J, Eigen::Matrix<double, 1, 1>::Constant(r),
              Eigen::Matrix<double, 1, 1>::Constant(1.0 / c.variance));
    }
    EXPECT_EQ(model.numAssociations(), 1);
    EXPECT_GT(ne.num_residuals, 2000);
    EXPECT_EQ(ne.num_residuals, ref.num_residuals);
    EXPECT_LT((ne.HtRinvH - ref.HtRinvH).norm(), 1e-10 * ref.HtRinvH.norm());
    EXPECT_LT((ne.HtRinvr - ref.HtRinvr).norm(), 1e-9 * ref.HtRinvr.norm() + 1e-9);
    EXPECT_NEAR(ne.chi2, ref.chi2, 1e-9 * ref.chi2 + 1e-12);
  }
}

TEST(Registration, CorridorIsDegenerateAlongItsAxis) {
  // Only two walls and a floor: translation along x is unobserved. With remapping on, the
  // update keeps the prior's x; the report names the direction.
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3> world;
  for (int i = 0; i < 100000; ++i) {
    const double a = -30 + 60 * u(rng), b = u(rng);
    switch (i % 3) {
      case 0: world.emplace_back(a, -2 + 4 * b, 0.0); break;
      case 1: world.emplace_back(a, -2.0, 3 * b); break;
      default: world.emplace_back(a, 2.0, 3 * b); break;
    }
  }
  lvi::VoxelMapConfig mcfg;
  mcfg.voxel_size = 0.5;
  auto map = lvi::VoxelMap::create(mcfg);
  ASSERT_TRUE(map.ok());
  map->insert(world);
  const SE3d T_true(SO3d(), Vec3(0.0, 0.3, 1.0));
  std::vector<Vec3> scan;
  for (int i = 0; i < 3000; ++i) scan.push_back(T_true.inverse() * world[(i * 7919) % world.size()]);
  PoseState prior{SO3d::exp(Vec3(0.0, 0.0, 0.02)), Vec3(0.25, 0.2, 1.05)};
  lvi::IteratedKalmanFilterConfig fcfg;
  fcfg.max_iterations = 15;
  fcfg.degeneracy.enabled = true;
  fcfg.degeneracy.project_update = true;
  // [1/m²]: ~3e3 along the axis (from fits at the wall-floor corners), >= 3e5 elsewhere.
  fcfg.degeneracy.min_eigenvalue = 2e4;
  lvi::IteratedKalmanFilter<PoseState> filter(prior, Mat6::Identity(), fcfg);
  lvi::ScanToMapConfig scfg;
  Measurement model(*map, scan, SE3d(), scfg, kPoseOf, 0, 3);
  auto report = filter.update(model);
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_TRUE(report->degeneracy.degenerate());
  EXPECT_EQ(report->degeneracy.num_degenerate, 1);
  // The weakest direction is translation along x (tangent index 3).
  EXPECT_GT(std::abs(report->degeneracy.eigenvectors(3, 0)), 0.99);
  // Held along the axis (to 0.5 mm: the weak eigenvector mixes in a little yaw)...
  EXPECT_NEAR(filter.state().p.x(), prior.p.x(), 5e-4);
  // ...whereas without remapping the spurious information of plane fits at the wall-floor
  // corners moves it (by about a centimetre here: noise, not signal).
  fcfg.degeneracy.project_update = false;
  lvi::IteratedKalmanFilter<PoseState> free_filter(prior, Mat6::Identity(), fcfg);
  ASSERT_TRUE(free_filter.update(model).ok());
  EXPECT_GT(std::abs(free_filter.state().p.x() - prior.p.x()), 3e-3);
  EXPECT_NEAR(filter.state().p.y(), 0.3, 0.01);
  EXPECT_NEAR(filter.state().p.z(), 1.0, 0.01);
}

TEST(Registration, EmptyOrNanScanGivesStatusAndKeepsTheFilter) {
  std::mt19937 rng(14);
  auto map = lvi::VoxelMap::create(lvi::VoxelMapConfig{});
  ASSERT_TRUE(map.ok());
  map->insert(sampleRoom(rng, 20000));
  const PoseState prior{SO3d(), Vec3(0.5, 0.5, 1.0)};
  lvi::IteratedKalmanFilter<PoseState> filter(prior, Mat6::Identity());
  lvi::ScanToMapConfig scfg;
  ASSERT_TRUE(scfg.validate().ok());
  const std::vector<Vec3> empty;
  Measurement m_empty(*map, empty, SE3d(), scfg, kPoseOf, 0, 3);
  auto r1 = filter.update(m_empty);
  EXPECT_EQ(r1.status().code(), lvi::StatusCode::kInvalidArgument);
  const std::vector<Vec3> nans(100, Vec3(NAN, 0.0, 1.0));
  Measurement m_nan(*map, nans, SE3d(), scfg, kPoseOf, 0, 3);
  auto r2 = filter.update(m_nan);
  EXPECT_FALSE(r2.ok());
  EXPECT_EQ(m_nan.stats().points, 100u);
  EXPECT_EQ(m_nan.stats().no_neighbours, 100u);
  EXPECT_EQ(filter.state().minus(prior).norm(), 0.0);
  EXPECT_EQ(filter.covariance(), Mat6::Identity());
  scfg.num_neighbours = 2;
  EXPECT_FALSE(scfg.validate().ok());
}

// Minimal reader for the binary little-endian PLY files of gicp_pair (float x y z [+ more
// float properties]).
std::vector<Vec3> readPly(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::string line;
  std::size_t n = 0, nprops = 0;
  bool binary = false;
  while (std::getline(f, line)) {
    if (line.rfind("format binary_little_endian", 0) == 0) binary = true;
    if (line.rfind("element vertex", 0) == 0) n = std::stoul(line.substr(15));
    if (line.rfind("property float", 0) == 0) ++nprops;
    if (line.rfind("end_header", 0) == 0) break;
  }
  std::vector<Vec3> pts;
  if (!binary || nprops < 3) return pts;
  std::vector<float> buf(nprops);
  for (std::size_t i = 0; i < n; ++i) {
    if (!f.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(4 * nprops)))
      break;
    pts.emplace_back(buf[0], buf[1], buf[2]);
  }
  return pts;
}

TEST(Registration, RealHdl32ePairWithin2cmAnd0p2deg) {
  const auto dir = LVI_REQUIRE_DATA("gicp_pair");
  const std::vector<Vec3> target = readPly((dir / "target.ply").string());
  const std::vector<Vec3> source = readPly((dir / "source.ply").string());
  ASSERT_GT(target.size(), 10000u);
  ASSERT_GT(source.size(), 10000u);
  std::ifstream tf((dir / "T_target_source.txt").string());
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) tf >> M(r, c);
  ASSERT_TRUE(tf.good() || tf.eof());
  const SE3d T_ref(M);

  lvi::VoxelMapConfig mcfg;
  mcfg.voxel_size = 1.0;
  mcfg.max_points_per_voxel = 30;
  mcfg.min_point_distance = 0.05;
  auto map = lvi::VoxelMap::create(mcfg);
  ASSERT_TRUE(map.ok());
  map->insert(target);

  lvi::PointCloud src_cloud, src_ds;
  for (const auto& p : source) {
    lvi::LidarPoint lp;
    lp.p = p.cast<float>();
    src_cloud.push_back(lp);
  }
  lvi::PreprocessConfig pcfg;
  pcfg.min_range = 1.0;
  pcfg.voxel_size = 0.3;
  ASSERT_TRUE(lvi::preprocess(src_cloud, pcfg, &src_ds).ok());
  std::vector<Vec3> scan;
  for (const auto& p : src_ds) scan.push_back(p.p.cast<double>());

  // From identity (the pair is about 0.5 m and 0.7° apart), nearly uninformative prior.
  PoseState prior;
  lvi::IteratedKalmanFilterConfig fcfg;
  fcfg.max_iterations = 40;
  fcfg.convergence_eps = 1e-7;
  lvi::IteratedKalmanFilter<PoseState> filter(prior, Mat6::Identity() * 100.0, fcfg);
  lvi::ScanToMapConfig scfg;
  scfg.max_neighbour_distance = 1.0;
  scfg.max_residual = 0.3;
  scfg.point_sigma = 0.05;
  // Range-bearing noise: far, grazing returns weigh less (0.19° → 0.08° on this pair).
  scfg.range_bearing_noise = true;
  Measurement model(*map, scan, SE3d(), scfg, kPoseOf, 0, 3);
  auto report = filter.update(model);
  ASSERT_TRUE(report.ok()) << report.status();
  const SE3d est = filter.state().pose();
  const double dt = (est.translation() - T_ref.translation()).norm();
  const double dr = rotationErrorDeg(est, T_ref);
  std::cout << "gicp_pair: " << scan.size() << " points, " << model.stats().matched
            << " matched, " << report->iterations << " iterations ("
            << model.numAssociations() << " neighbour searches, converged " << report->converged
            << "), error " << dt * 100
            << " cm, " << dr << " deg\n";
  EXPECT_LT(dt, 0.02);
  EXPECT_LT(dr, 0.2);
}

}  // namespace
