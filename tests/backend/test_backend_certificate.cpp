// SE-Sync's dual certificate (certifyOptimality): certified optima on noise-free and low-noise
// graphs, not certified on perturbed solutions and on a local minimum, λ_min against a dense
// eigen-decomposition of Q − Λ built independently, and errors for bad input.
#include <random>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "lvi/backend/chordal_initialization.hpp"
#include "lvi/backend/graph_io.hpp"
#include "lvi/backend/graph_metrics.hpp"
#include "lvi/backend/optimality_certificate.hpp"
#include "lvi/backend/pose_graph.hpp"
#include "lvi_test/data.hpp"
#include "synthetic_graph.hpp"

namespace lvi::backend {
namespace {

using test::makeSyntheticGraph;

std::vector<ChordalEdge> chordalEdges(const test::SyntheticGraph& g) {
  double kappa, tau;
  seSyncWeights(g.information, &kappa, &tau);
  std::vector<ChordalEdge> out;
  for (const auto* list : {&g.odometry, &g.loops}) {
    for (const auto& e : *list) {
      ChordalEdge c;
      c.i = static_cast<int>(e.i);
      c.j = static_cast<int>(e.j);
      c.R_i_j = e.T_i_j.rotationMatrix();
      c.t_i_j = e.T_i_j.translation();
      c.kappa = kappa;
      c.tau = tau;
      out.push_back(c);
    }
  }
  return out;
}

// The minimiser of the SE-Sync objective: chordal initialisation, then LM on Objective::kChordal.
std::vector<SE3d> chordalOptimum(const test::SyntheticGraph& g) {
  PoseGraph pg = test::toPoseGraph(g);
  double kappa, tau;
  seSyncWeights(g.information, &kappa, &tau);
  for (FactorId f = 0; f < static_cast<FactorId>(pg.numFactors()); ++f) (void)pg.setChordalWeights(f, kappa, tau);
  EXPECT_TRUE(pg.initialize(Initialization::kChordal).ok());
  PoseGraphOptions o;
  o.objective = Objective::kChordal;
  EXPECT_TRUE(pg.optimize(o).ok());
  std::vector<SE3d> X;
  for (const auto& [id, T] : pg.poses()) X.push_back(T);
  return X;
}

TEST(OptimalityCertificate, NoiseFreeGraphIsCertifiedWithZeroObjective) {
  auto g = makeSyntheticGraph(30, 2, 0.0, 0.0, 3.0, 1);
  auto c = certifyOptimality(g.truth, chordalEdges(g), 3);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_LT(c->objective, 1e-12);
  EXPECT_TRUE(c->certified);
  // |Σ tr Λ| is rounding only: κ = 5e7 here (σ clamped to 1e-4 rad), so relative to κ·edges.
  double kappa, tau;
  seSyncWeights(g.information, &kappa, &tau);
  EXPECT_NEAR(c->dual_bound, 0.0, 1e-12 * kappa * g.odometry.size());
  EXPECT_LE(c->lambda_min_lower, 0.0);
  EXPECT_GT(c->lambda_min_lower, -1e-5);
}

TEST(OptimalityCertificate, LowNoiseOptimumIsCertifiedAndTheBoundHolds) {
  auto g = makeSyntheticGraph(40, 3, 0.01, 0.05, 2.0, 7);
  const auto edges = chordalEdges(g);
  const auto X = chordalOptimum(g);
  auto c = certifyOptimality(X, edges, 3);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_GT(c->objective, 1.0);  // noisy: a non-trivial optimum
  EXPECT_TRUE(c->certified) << "lambda_min in [" << c->lambda_min_lower << ", " << c->lambda_min_upper << "]";
  // Weak duality: the dual bound is below the objective, and tight at a certified optimum.
  EXPECT_LE(c->lower_bound, c->objective);
  EXPECT_NEAR(c->dual_bound, c->objective, 1e-6 * c->objective);
  // The bound holds for other feasible points: the truth and the dead-reckoning chain.
  std::vector<SE3d> chain{g.truth.front()};
  for (const auto& e : g.odometry) chain.push_back(chain.back() * e.T_i_j);
  for (const auto* Y : {&g.truth, &chain}) {
    auto cy = certifyOptimality(*Y, edges, 3, CertificateOptions{1e-5, true, 0});
    ASSERT_TRUE(cy.ok());
    EXPECT_GE(cy->objective, c->lower_bound);
  }
}

TEST(OptimalityCertificate, PerturbedSolutionIsNotCertified) {
  auto g = makeSyntheticGraph(40, 3, 0.01, 0.05, 2.0, 7);
  const auto edges = chordalEdges(g);
  auto X = chordalOptimum(g);
  // Rotate the second half of the trajectory by 0.5 rad about z (a "folded" solution).
  const SO3d Rz = SO3d::exp(Eigen::Vector3d(0, 0, 0.5));
  for (size_t k = X.size() / 2; k < X.size(); ++k) X[k] = SE3d(Rz * X[k].so3(), X[k].translation());
  auto c = certifyOptimality(X, edges, 3);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_FALSE(c->certified);
  EXPECT_LT(c->lambda_min_upper, -1e-3);
  EXPECT_LE(c->lambda_min_lower, c->lambda_min_upper);
}

// Independent check of λ_min: the data matrix by polarisation of F over arbitrary (non-rotation)
// matrices, Λ from its gradient, Q − Λ by a dense Schur complement, eigenvalues by Eigen.
double denseLambdaMin(const std::vector<SE3d>& X, const std::vector<ChordalEdge>& edges) {
  const int n = static_cast<int>(X.size()), d = 3, N = n + d * n;
  // One row of X: [t_0..t_{n-1}, (row of R_0), ..., (row of R_{n-1})].
  auto F = [&](const Eigen::VectorXd& x) {
    double f = 0;
    for (const auto& e : edges) {
      const Eigen::RowVector3d yi = x.segment<3>(n + 3 * e.i).transpose(), yj = x.segment<3>(n + 3 * e.j).transpose();
      f += e.kappa * (yj - yi * e.R_i_j).squaredNorm() +
           e.tau * std::pow(x[e.j] - x[e.i] - yi.dot(e.t_i_j.transpose()), 2);
    }
    return f;
  };
  Eigen::MatrixXd M(N, N);
  Eigen::VectorXd eu = Eigen::VectorXd::Zero(N), ev = eu;
  for (int u = 0; u < N; ++u) {
    eu.setZero();
    eu[u] = 1;
    for (int v = 0; v < N; ++v) {
      ev.setZero();
      ev[v] = 1;
      M(u, v) = 0.5 * (F(eu + ev) - F(eu) - F(ev));
    }
  }
  Eigen::MatrixXd Xm(d, N);  // X = [t | R]
  for (int k = 0; k < n; ++k) {
    Xm.col(k) = X[k].translation();
    Xm.block<3, 3>(0, n + 3 * k) = X[k].rotationMatrix();
  }
  const Eigen::MatrixXd G = Xm * M;
  Eigen::MatrixXd S = M;
  for (int k = 0; k < n; ++k) {
    const Eigen::Matrix3d RtG = X[k].rotationMatrix().transpose() * G.block<3, 3>(0, n + 3 * k);
    S.block<3, 3>(n + 3 * k, n + 3 * k) -= 0.5 * (RtG + RtG.transpose());
  }
  // Eliminate the translations (anchored at pose 0): Q − Λ = S_RR − S_Rt S_tt⁻¹ S_tR.
  const Eigen::MatrixXd Stt = S.block(1, 1, n - 1, n - 1), StR = S.block(1, n, n - 1, d * n);
  const Eigen::MatrixXd Schur = S.block(n, n, d * n, d * n) - StR.transpose() * Stt.ldlt().solve(StR);
  return Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(Schur).eigenvalues().minCoeff();
}

TEST(OptimalityCertificate, LambdaMinBracketMatchesDenseEigenvalues) {
  auto g = makeSyntheticGraph(8, 2, 0.05, 0.1, 4.0, 11);
  const auto edges = chordalEdges(g);
  ASSERT_GT(edges.size(), g.odometry.size());
  auto X = chordalOptimum(g);
  std::mt19937 rng(3);
  for (auto& T : X) T = test::noisy(T, 0.3, 0.0, rng);  // far from critical: λ_min clearly < 0
  CertificateOptions o;
  o.optimal_translations = false;  // the dense reference uses X's own translations
  o.bisection_steps = 40;
  auto c = certifyOptimality(X, edges, 3, o);
  ASSERT_TRUE(c.ok()) << c.status();
  const double ref = denseLambdaMin(X, edges);
  ASSERT_LT(ref, -1e-3);
  EXPECT_FALSE(c->certified);
  EXPECT_LE(c->lambda_min_lower, ref * (1 - 1e-9));
  EXPECT_GE(c->lambda_min_upper, ref * (1 + 1e-9));
  EXPECT_LT(c->lambda_min_upper / c->lambda_min_lower, 1.0 + 1e-9);
  EXPECT_GT(c->lambda_min_upper / c->lambda_min_lower, 0.9);  // bracket within 10 %
}

TEST(OptimalityCertificate, PlanarGraphIsCertifiedInTwoDimensions) {
  // A planar square loop with noisy (in-plane) measurements: the optimum is certified with d = 2.
  std::vector<SE3d> truth;
  for (int k = 0; k < 12; ++k) {
    const double a = 2 * M_PI * k / 12;
    truth.emplace_back(SO3d::exp(Eigen::Vector3d(0, 0, a + M_PI / 2)), Eigen::Vector3d(5 * std::cos(a), 5 * std::sin(a), 0));
  }
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::vector<ChordalEdge> edges;
  for (int k = 0; k < 12; ++k) {
    for (int step : {1, 3}) {
      const int j = (k + step) % 12;
      const SE3d Z = truth[k].inverse() * truth[j] *
                     SE3d(SO3d::exp(Eigen::Vector3d(0, 0, 0.02 * nd(rng))), Eigen::Vector3d(0.05 * nd(rng), 0.05 * nd(rng), 0));
      ChordalEdge e;
      e.i = k;
      e.j = j;
      e.R_i_j = Z.rotationMatrix();
      e.t_i_j = Z.translation();
      e.kappa = 100;
      e.tau = 10;
      edges.push_back(e);
    }
  }
  auto c_truth = certifyOptimality(truth, edges, 2);
  ASSERT_TRUE(c_truth.ok()) << c_truth.status();
  EXPECT_EQ(c_truth->matrix_size, 11 + 2 * 12);
  EXPECT_GT(c_truth->gradient_norm, 1e-3);  // the truth is not a critical point of F
  // Folding half the loop by 1 rad is far from any certified point.
  auto folded = truth;
  for (int k = 6; k < 12; ++k) folded[k] = SE3d(SO3d::exp(Eigen::Vector3d(0, 0, 1.0)) * folded[k].so3(), folded[k].translation());
  auto c_fold = certifyOptimality(folded, edges, 2);
  ASSERT_TRUE(c_fold.ok());
  EXPECT_FALSE(c_fold->certified);
  // The 2D optimum: chordal initialisation, then planar LM on the SE-Sync objective.
  PoseGraph pg;
  for (int k = 0; k < 12; ++k) ASSERT_TRUE(pg.addPose(k, truth[k]).ok());
  for (const auto& e : edges) {
    auto f = pg.addLoop(e.i, e.j, SE3d(SO3d(e.R_i_j), e.t_i_j), Matrix6d::Identity() * 100.0);
    ASSERT_TRUE(f.ok());
    ASSERT_TRUE(pg.setChordalWeights(*f, e.kappa, e.tau).ok());
  }
  ASSERT_TRUE(pg.initialize(Initialization::kChordal).ok());
  PoseGraphOptions o;
  o.planar = true;
  o.objective = Objective::kChordal;
  ASSERT_TRUE(pg.optimize(o).ok());
  std::vector<SE3d> X;
  for (const auto& [id, T] : pg.poses()) X.push_back(T);
  auto c = certifyOptimality(X, edges, 2);
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(c->certified) << c->lambda_min_lower;
  EXPECT_LT(c->objective, c_truth->objective);
  EXPECT_LE(c->lower_bound, c_truth->objective);
}

TEST(OptimalityCertificate, LocalMinimumOfMitFromTheFileGuessIsNotCertified) {
  const auto path = LVI_REQUIRE_DATA("pose_graphs/MIT.g2o");
  auto file = readPoseGraph(path.string());
  ASSERT_TRUE(file.ok()) << file.status();
  PoseGraphOptions o;
  o.planar = true;
  o.objective = Objective::kChordal;
  // From the file's guess LM stops in a local minimum (docs/backend.md: F ≈ 1370 vs f* ≈ 61).
  auto local = buildPoseGraph(*file);
  ASSERT_TRUE(local.ok());
  ASSERT_TRUE(local->optimize(o).ok());
  auto c_local = certifyOptimality(*file, local->poses());
  ASSERT_TRUE(c_local.ok()) << c_local.status();
  // From the chordal initialisation: the global optimum, certified.
  auto global = buildPoseGraph(*file);
  ASSERT_TRUE(global.ok());
  ASSERT_TRUE(global->initialize(Initialization::kChordal).ok());
  ASSERT_TRUE(global->optimize(o).ok());
  auto c_global = certifyOptimality(*file, global->poses());
  ASSERT_TRUE(c_global.ok()) << c_global.status();
  EXPECT_EQ(c_global->dimension, 2);
  EXPECT_TRUE(c_global->certified) << c_global->lambda_min_lower;
  EXPECT_GT(c_local->objective, 1.5 * c_global->objective);
  EXPECT_FALSE(c_local->certified);
  EXPECT_LT(c_local->lambda_min_upper, -1e-2);
  EXPECT_LE(c_global->lower_bound, c_local->objective);
}

TEST(OptimalityCertificate, Errors) {
  auto g = makeSyntheticGraph(10, 1, 0.0, 0.0, 1.0, 1);
  auto edges = chordalEdges(g);
  EXPECT_FALSE(certifyOptimality(g.truth, edges, 4).ok());
  EXPECT_FALSE(certifyOptimality(g.truth, {}, 3).ok());
  EXPECT_FALSE(certifyOptimality({g.truth.front()}, edges, 3).ok());
  auto bad = edges;
  bad[0].j = 99;
  EXPECT_FALSE(certifyOptimality(g.truth, bad, 3).ok());
  bad = edges;
  bad[0].kappa = -1;
  EXPECT_FALSE(certifyOptimality(g.truth, bad, 3).ok());
  // Disconnected: drop the odometry edge 4 → 5 of a chain without loops.
  bad = edges;
  bad.erase(bad.begin() + 4);
  EXPECT_FALSE(certifyOptimality(g.truth, bad, 3).ok());
  CertificateOptions o;
  o.eigenvalue_tolerance = -1;
  EXPECT_FALSE(certifyOptimality(g.truth, edges, 3, o).ok());
}

}  // namespace
}  // namespace lvi::backend
