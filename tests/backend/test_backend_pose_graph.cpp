// PoseGraph: convergence to known truth, gauge, add/remove, warm-started incremental use,
// priors (pose, GPS), marginal covariances against closed forms, chordal initialisation.
#include <random>

#include <gtest/gtest.h>

#include "lvi/backend/chordal_initialization.hpp"
#include "lvi/backend/graph_io.hpp"
#include "lvi/backend/graph_metrics.hpp"
#include "lvi/backend/pose_graph.hpp"
#include "lvi_test/data.hpp"
#include "synthetic_graph.hpp"

namespace lvi::backend {
namespace {

using test::makeSyntheticGraph;
using test::maxPoseError;
using test::toPoseGraph;
using test::truthMap;

TEST(PoseGraph, NoiseFreeGraphConvergesToTruthFromDeadReckoningWithWrongStart) {
  // Exact measurements; the initial guess is the truth with large perturbations per pose.
  auto g = makeSyntheticGraph(40, 2, 0.0, 0.0, 3.0, 1);
  PoseGraph pg = toPoseGraph(g);
  std::mt19937 rng(2);
  for (PoseId k = 1; k < static_cast<PoseId>(g.truth.size()); ++k) {
    ASSERT_TRUE(pg.setPose(k, test::noisy(g.truth[k], 0.2, 0.5, rng)).ok());
  }
  auto s = pg.optimize();
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_TRUE(s->usable);
  EXPECT_LT(s->final_cost, 1e-12 * s->initial_cost + 1e-10);
  const auto [et, er] = maxPoseError(pg.poses(), truthMap(g));
  EXPECT_LT(et, 1e-6);
  EXPECT_LT(er, 1e-7);
}

TEST(PoseGraph, NoisyGraphWithChordalInitialisationIsCloseToTruth) {
  auto g = makeSyntheticGraph(60, 3, 0.005, 0.02, 2.0, 3);
  ASSERT_GT(g.loops.size(), 50u);
  PoseGraph pg = toPoseGraph(g);
  ASSERT_TRUE(pg.initialize(Initialization::kChordal).ok());
  auto s = pg.optimize();
  ASSERT_TRUE(s.ok()) << s.status();
  const auto [et, er] = maxPoseError(pg.poses(), truthMap(g));
  EXPECT_LT(et, 0.25);   // odometry alone drifts by metres over 180 poses
  EXPECT_LT(er, 0.02);
  // The optimum's χ² is statistically consistent: E[2·cost] = 6·(edges) − 6·(poses − 1).
  const double dof = 6.0 * (g.odometry.size() + g.loops.size()) - 6.0 * (g.truth.size() - 1);
  EXPECT_NEAR(2.0 * s->final_cost / dof, 1.0, 0.2);
}

TEST(PoseGraph, ChordalInitialisationAloneIsNearTheOptimum) {
  auto g = makeSyntheticGraph(60, 3, 0.005, 0.02, 2.0, 4);
  PoseGraph pg = toPoseGraph(g);
  const double cost_dead_reckoning = *pg.cost();
  ASSERT_TRUE(pg.initialize(Initialization::kChordal).ok());
  const double cost_chordal = *pg.cost();
  auto s = pg.optimize();
  ASSERT_TRUE(s.ok());
  EXPECT_LT(cost_chordal, 0.01 * cost_dead_reckoning);
  EXPECT_LT(cost_chordal, 2.0 * s->final_cost);
  // The gauge pose keeps its value.
  EXPECT_TRUE(pg.pose(0)->isApprox(g.truth[0], 1e-12));
}

TEST(PoseGraph, ChordalInitialisationRecoversNoiseFreeRotationsAndTranslationsExactly) {
  auto g = makeSyntheticGraph(30, 2, 0.0, 0.0, 3.0, 5);
  std::vector<ChordalEdge> edges;
  for (const auto* list : {&g.odometry, &g.loops}) {
    for (const auto& e : *list) {
      ChordalEdge c;
      c.i = static_cast<int>(e.i);
      c.j = static_cast<int>(e.j);
      c.R_i_j = e.T_i_j.rotationMatrix();
      c.t_i_j = e.T_i_j.translation();
      edges.push_back(c);
    }
  }
  auto X = chordalInitialization(static_cast<int>(g.truth.size()), edges, 0);
  ASSERT_TRUE(X.ok()) << X.status();
  for (size_t k = 0; k < g.truth.size(); ++k) {
    const SE3d expected = g.truth[0].inverse() * g.truth[k];
    EXPECT_TRUE((*X)[k].isApprox(expected, 1e-9)) << k;
  }
  // A disconnected graph is reported, not solved.
  edges.resize(5);
  EXPECT_FALSE(chordalInitialization(static_cast<int>(g.truth.size()), edges, 0).ok());
}

TEST(PoseGraph, GaugeIsFixedAutomaticallyWhenNothingElseFixesIt) {
  auto g = makeSyntheticGraph(20, 1, 0.01, 0.05, 0.0, 6);
  PoseGraph pg = toPoseGraph(g);
  ASSERT_TRUE(pg.setFixed(0, false).ok());
  const SE3d before = *pg.pose(0);
  ASSERT_TRUE(pg.optimize().ok());
  EXPECT_TRUE(pg.pose(0)->isApprox(before, 1e-15));
  // With a user-fixed pose elsewhere, that one stays put and pose 0 may move.
  ASSERT_TRUE(pg.setFixed(10, true).ok());
  const SE3d p10 = *pg.pose(10);
  ASSERT_TRUE(pg.setPose(0, before * SE3d::exp(Eigen::Matrix<double, 6, 1>::Constant(0.1))).ok());
  ASSERT_TRUE(pg.optimize().ok());
  EXPECT_TRUE(pg.pose(10)->isApprox(p10, 1e-15));
}

TEST(PoseGraph, AddRemoveAndErrors) {
  PoseGraph pg;
  ASSERT_TRUE(pg.addPose(1, SE3d::identity()).ok());
  EXPECT_FALSE(pg.addPose(1, SE3d::identity()).ok());  // duplicate
  ASSERT_TRUE(pg.addPose(2, SE3d::identity()).ok());
  EXPECT_EQ(pg.addOdometry(1, 3, SE3d(), Matrix6d::Identity()).status().code(), StatusCode::kNotFound);
  Matrix6d not_pd = Matrix6d::Identity();
  not_pd(4, 4) = 0.0;
  EXPECT_EQ(pg.addOdometry(1, 2, SE3d(), not_pd).status().code(), StatusCode::kInvalidArgument);
  auto f = pg.addOdometry(1, 2, SE3d(), Matrix6d::Identity());
  ASSERT_TRUE(f.ok());
  auto gps = pg.addPositionPrior(2, Eigen::Vector3d(1, 2, 3), Eigen::Matrix3d::Identity());
  ASSERT_TRUE(gps.ok());
  EXPECT_EQ(pg.numFactors(), 2u);
  ASSERT_TRUE(pg.removePose(2).ok());  // removes both factors on pose 2
  EXPECT_EQ(pg.numFactors(), 0u);
  EXPECT_FALSE(pg.removeFactor(*f).ok());
  EXPECT_FALSE(pg.optimize().ok());  // no factors
  PoseGraphOptions bad;
  bad.max_iterations = 0;
  EXPECT_FALSE(bad.validate().ok());
}

TEST(PoseGraph, PosePriorAndGpsPriorsPlaceTheGraphInTheWorld) {
  // Odometry of a 10-pose chain plus GPS on every pose: the result follows the GPS frame.
  auto g = makeSyntheticGraph(10, 1, 0.0, 0.0, 0.0, 7);
  PoseGraph pg;
  for (size_t k = 0; k < g.truth.size(); ++k) ASSERT_TRUE(pg.addPose(static_cast<PoseId>(k), SE3d()).ok());
  for (const auto& e : g.odometry) ASSERT_TRUE(pg.addOdometry(e.i, e.j, e.T_i_j, g.information).ok());
  for (size_t k = 0; k < g.truth.size(); ++k) {
    ASSERT_TRUE(pg.addPositionPrior(static_cast<PoseId>(k), g.truth[k].translation(), Eigen::Matrix3d::Identity() * 100).ok());
  }
  ASSERT_TRUE(pg.initialize(Initialization::kOdometry).ok());
  auto s = pg.optimize();
  ASSERT_TRUE(s.ok()) << s.status();
  const auto [et, er] = maxPoseError(pg.poses(), truthMap(g));
  EXPECT_LT(et, 1e-6);
  EXPECT_LT(er, 1e-6);
  // A pose prior alone sets a single pose exactly.
  PoseGraph one;
  ASSERT_TRUE(one.addPose(0, SE3d()).ok());
  ASSERT_TRUE(one.addPosePrior(0, g.truth[3], Matrix6d::Identity()).ok());
  ASSERT_TRUE(one.optimize().ok());
  EXPECT_TRUE(one.pose(0)->isApprox(g.truth[3], 1e-9));
}

TEST(PoseGraph, MarginalCovarianceMatchesClosedForms) {
  std::mt19937 rng(8);
  Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Random();
  const Matrix6d info = A * A.transpose() + Matrix6d::Identity();
  // One pose with a pose prior: Σ = Ω⁻¹.
  PoseGraph a;
  const SE3d T = SE3d::sampleUniform(rng, 3.0);
  ASSERT_TRUE(a.addPose(0, T).ok());
  ASSERT_TRUE(a.addPosePrior(0, T, info).ok());
  auto C = a.marginalCovariance(0);
  ASSERT_TRUE(C.ok()) << C.status();
  EXPECT_LT((*C - info.inverse()).cwiseAbs().maxCoeff(), 1e-9);
  // Fixed pose 0 and one odometry factor to pose 1 (at the optimum): Σ_1 = Ω⁻¹; two chained
  // factors with the same Ω: Σ_2 = Ad(T_2_1) Ω⁻¹ Ad(T_2_1)ᵀ + Ω⁻¹.
  PoseGraph b;
  const SE3d T01 = SE3d::sampleUniform(rng, 1.0), T12 = SE3d::sampleUniform(rng, 1.0);
  ASSERT_TRUE(b.addPose(0, SE3d(), true).ok());
  ASSERT_TRUE(b.addPose(1, T01).ok());
  ASSERT_TRUE(b.addPose(2, T01 * T12).ok());
  ASSERT_TRUE(b.addOdometry(0, 1, T01, info).ok());
  ASSERT_TRUE(b.addOdometry(1, 2, T12, info).ok());
  auto Cs = b.marginalCovariances({0, 1, 2});
  ASSERT_TRUE(Cs.ok()) << Cs.status();
  EXPECT_LT(Cs->at(0).norm(), 1e-15);
  EXPECT_LT((Cs->at(1) - info.inverse()).cwiseAbs().maxCoeff(), 1e-9);
  const Matrix6d Ad = T12.inverse().adjoint();
  const Matrix6d expected2 = Ad * info.inverse() * Ad.transpose() + info.inverse();
  EXPECT_LT((Cs->at(2) - expected2).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(PoseGraph, WarmStartedReoptimisationAfterAddingALoop) {
  auto g = makeSyntheticGraph(50, 2, 0.005, 0.02, 2.0, 9);
  ASSERT_GT(g.loops.size(), 10u);
  // Everything but the last loop, optimised; then the last loop arrives.
  PoseGraph pg = toPoseGraph(g, false);
  for (size_t k = 0; k + 1 < g.loops.size(); ++k) ASSERT_TRUE(pg.addLoop(g.loops[k].i, g.loops[k].j, g.loops[k].T_i_j, g.information).ok());
  ASSERT_TRUE(pg.initialize(Initialization::kChordal).ok());
  ASSERT_TRUE(pg.optimize().ok());
  const auto& last = g.loops.back();
  ASSERT_TRUE(pg.addLoop(last.i, last.j, last.T_i_j, g.information).ok());
  auto warm = pg.optimize();
  ASSERT_TRUE(warm.ok());
  // The same problem solved from dead reckoning reaches the same optimum, with more iterations.
  PoseGraph cold = toPoseGraph(g);
  auto from_scratch = cold.optimize();
  ASSERT_TRUE(from_scratch.ok());
  EXPECT_NEAR(warm->final_cost, from_scratch->final_cost, 1e-6 * from_scratch->final_cost);
  EXPECT_LT(warm->iterations, from_scratch->iterations);
}

TEST(PoseGraph, ChordalInitialisationReachesTheBestOptimumOnSmallGrid) {
  const auto path = LVI_REQUIRE_DATA("pose_graphs/smallGrid3D.g2o");
  auto file = readPoseGraph(path.string());
  ASSERT_TRUE(file.ok()) << file.status();
  auto from_file = buildPoseGraph(*file);
  auto chordal = buildPoseGraph(*file);
  ASSERT_TRUE(from_file.ok() && chordal.ok());
  ASSERT_TRUE(chordal->initialize(Initialization::kChordal).ok());
  auto a = from_file->optimize();
  auto b = chordal->optimize();
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(b->usable);
  EXPECT_LE(b->final_cost, a->final_cost * (1 + 1e-6));
  // The chordal objective (SE-Sync's) minimised from there; the SE-Sync objective can only drop.
  PoseGraphOptions o;
  o.objective = Objective::kChordal;
  const auto before = evaluateGraphCosts(*file, chordal->poses());
  ASSERT_TRUE(chordal->optimize(o).ok());
  const auto after = evaluateGraphCosts(*file, chordal->poses());
  EXPECT_LE(after->sesync_objective, before->sesync_objective);
}

// PoseGraphOptions::fill_reducing_ordering (CHOLMOD's AMD/METIS order passed to Ceres) changes
// only the elimination order: the same LM iterates up to rounding, so the same optimum.
TEST(PoseGraph, FillReducingOrderingGivesTheSameOptimum) {
  const auto path = LVI_REQUIRE_DATA("pose_graphs/sphere2500.g2o");
  auto file = readPoseGraph(path.string());
  ASSERT_TRUE(file.ok()) << file.status();
  auto with = buildPoseGraph(*file);
  auto without = buildPoseGraph(*file);
  ASSERT_TRUE(with.ok() && without.ok());
  ASSERT_TRUE(with->initialize(Initialization::kChordal).ok());
  ASSERT_TRUE(without->initialize(Initialization::kChordal).ok());
  PoseGraphOptions o;
  o.initial_trust_region_radius = 1e8;
  o.full_report = true;
  o.fill_reducing_ordering = true;
  auto a = with->optimize(o);
  o.fill_reducing_ordering = false;
  auto b = without->optimize(o);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(a->usable && b->usable);
  // The user ordering (one group per pose) shows in Ceres' report; Ceres' own does not.
  EXPECT_NE(a->full_report.find("1,1,1,"), std::string::npos);
  EXPECT_EQ(b->full_report.find("1,1,1,"), std::string::npos);
  EXPECT_EQ(a->iterations, b->iterations);
  EXPECT_NEAR(a->final_cost, b->final_cost, 1e-9 * b->final_cost);
  double max_diff = 0.0;
  const auto pa = with->poses(), pb = without->poses();
  for (const auto& [id, T] : pa) max_diff = std::max(max_diff, (T.translation() - pb.at(id).translation()).norm());
  EXPECT_LT(max_diff, 1e-6);  // [m]
}

// A 2D graph solved with the planar parametrisation (3 unknowns per pose) reaches the same
// optimum as the 6-DoF solve of its SE(3) lifting, and keeps z, roll and pitch exactly zero.
TEST(PoseGraph, PlanarSolveOfA2dGraphEqualsTheLiftedSixDofSolve) {
  const auto path = LVI_REQUIRE_DATA("pose_graphs/intel.g2o");
  auto file = readPoseGraph(path.string());
  ASSERT_TRUE(file.ok()) << file.status();
  ASSERT_TRUE(file->planar);
  auto six = buildPoseGraph(*file);
  auto three = buildPoseGraph(*file);
  ASSERT_TRUE(six.ok() && three.ok());
  ASSERT_TRUE(six->initialize(Initialization::kChordal).ok());
  ASSERT_TRUE(three->initialize(Initialization::kChordal).ok());
  PoseGraphOptions planar;
  planar.planar = true;
  auto a = six->optimize();
  auto b = three->optimize(planar);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_TRUE(b->usable);
  EXPECT_NEAR(b->final_cost, a->final_cost, 1e-6 * a->final_cost);
  double max_dev = 0.0, max_diff = 0.0;
  const auto pa = six->poses();
  for (const auto& [id, T] : three->poses()) {
    const Eigen::Matrix3d R = T.rotationMatrix();
    max_dev = std::max({max_dev, std::abs(T.translation().z()), std::abs(R(2, 0)), std::abs(R(2, 1))});
    max_diff = std::max(max_diff, (T.translation() - pa.at(id).translation()).norm());
  }
  EXPECT_LT(max_dev, 1e-12);
  EXPECT_LT(max_diff, 1e-4);  // [m] the same optimum
}

}  // namespace
}  // namespace lvi::backend
