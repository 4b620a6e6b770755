// LoopConsistencyChecker: odometry and pairwise (PCM-style) consistency of verified loops.
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/loop/loop_consistency.hpp"

namespace {

using namespace lvi;
using namespace lvi::loop;

SE3d poseXYYaw(double x, double y, double yaw) {
  return SE3d(SO3d::exp(Eigen::Vector3d(0, 0, yaw)), Eigen::Vector3d(x, y, 0.0));
}

// A corridor route: keyframes 0..99 every 2 m east along y = 0 (first pass), 100..399 a detour
// of 600 m far away, 400..499 the corridor again (second pass, same places as 0..99, driven
// west-to-east again). `truth[i]` is the true pose; the odometry of the second pass carries an
// accumulated drift (a rigid offset: 5 m, 2°), as after 600 m of travel.
struct Route {
  std::vector<SE3d> truth, odom;
};

Route makeRoute() {
  Route r;
  for (int i = 0; i < 100; ++i) r.truth.push_back(poseXYYaw(2.0 * i, 0.0, 0.0));
  for (int i = 0; i < 300; ++i) {  // a 600 m detour: a 150 m × 150 m square 500 m north
    const double s = 2.0 * i;
    const int side = static_cast<int>(s / 150.0);
    const double u = s - 150.0 * side;
    const double x[4] = {200.0 + u, 350.0, 350.0 - u, 200.0};
    const double y[4] = {500.0, 500.0 + u, 650.0, 650.0 - u};
    r.truth.push_back(poseXYYaw(x[side], y[side], 0.5 * M_PI * side));
  }
  for (int i = 0; i < 100; ++i) r.truth.push_back(poseXYYaw(2.0 * i, 0.0, 0.0));
  const SE3d drift = poseXYYaw(5.0, -3.0, 2.0 * M_PI / 180.0);
  for (std::size_t i = 0; i < r.truth.size(); ++i)
    r.odom.push_back(i >= 400 ? drift * r.truth[i] : r.truth[i]);
  return r;
}

LoopConsistencyChecker makeChecker(const Route& r, LoopConsistencyConfig c = {}) {
  auto ch = LoopConsistencyChecker::create(c);
  EXPECT_TRUE(ch.ok()) << ch.status();
  for (std::size_t i = 0; i < r.odom.size(); ++i) EXPECT_TRUE(ch->addKeyframe(i, r.odom[i]).ok());
  return std::move(ch).value();
}

// The verifier's answer for a correct loop: the true relative pose, slightly off.
LoopMeasurement trueLoop(const Route& r, KeyframeId q, KeyframeId m, double noise = 0.03) {
  const SE3d T = r.truth[m].inverse() * r.truth[q];
  const SE3d n = SE3d::exp((Eigen::Matrix<double, 6, 1>() << 0.002, -0.001, 0.003, noise, -noise, 0.5 * noise)
                               .finished());
  return {q, m, T * n};
}

// A self-similar corridor's false loop: the verifier aligned the query with a wrong stretch
// `offset` metres away and reports them as the same place (near-identity pose).
LoopMeasurement falseLoop(KeyframeId q, KeyframeId m) { return {q, m, poseXYYaw(0.05, 0.02, 0.001)}; }

TEST(LoopConsistency, CorrectLoopsOfOneRevisitAreConsistentDespiteDrift) {
  const Route r = makeRoute();
  LoopConsistencyChecker ch = makeChecker(r);
  for (KeyframeId k = 410; k < 430; k += 2) ASSERT_TRUE(ch.addLoop(trueLoop(r, k, k - 400)).ok());
  // The drift (5.8 m, 2°) is far beyond the loops' 0.1 m, yet the cycles close: it cancels.
  for (std::size_t i = 0; i < ch.numLoops(); ++i) {
    EXPECT_TRUE(ch.passesOdometry(i)) << i;
    const ConsistencyError o = ch.odometryError(i);
    EXPECT_GT(o.translation, 4.0);
    for (std::size_t j = 0; j < ch.numLoops(); ++j) {
      const ConsistencyError e = ch.pairError(i, j);
      EXPECT_LT(e.translation, 0.2) << i << " " << j;
      EXPECT_TRUE(ch.consistent(i, j));
    }
  }
  const auto accepted = ch.solve();
  EXPECT_EQ(accepted.size(), ch.numLoops());
}

TEST(LoopConsistency, PairErrorIsTheCycleThroughBothLoops) {
  const Route r = makeRoute();
  LoopConsistencyChecker ch = makeChecker(r);
  const LoopMeasurement a = trueLoop(r, 420, 20, 0.0), b = falseLoop(430, 40);
  ASSERT_TRUE(ch.addLoop(a).ok());
  ASSERT_TRUE(ch.addLoop(b).ok());
  // By hand: ma ← qa ← qb ← mb ← ma.
  const SE3d E = a.T_match_query * (r.odom[420].inverse() * r.odom[430]) * b.T_match_query.inverse() *
                 (r.odom[40].inverse() * r.odom[20]);
  const ConsistencyError e = ch.pairError(0, 1);
  EXPECT_NEAR(e.translation, E.translation().norm(), 1e-9);
  EXPECT_NEAR(e.rotation, E.so3().log().norm(), 1e-9);
  // The false loop claims 430 ≡ 40, but 430 is at x = 60 and 40 at x = 80: the cycle is ~20 m
  // open, with 20 + 40 m of odometry legs between the loops (σ_t below a metre).
  EXPECT_NEAR(e.translation, 20.0, 0.5);
  EXPECT_LT(e.sigma_translation, 1.0);
  EXPECT_FALSE(ch.consistent(0, 1));
  // Symmetric.
  const ConsistencyError e2 = ch.pairError(1, 0);
  EXPECT_NEAR(e2.translation, e.translation, 0.5);
}

TEST(LoopConsistency, FalseLoopsAmongCorrectOnesAreRejected) {
  const Route r = makeRoute();
  LoopConsistencyChecker ch = makeChecker(r);
  std::vector<bool> correct;
  for (KeyframeId k = 402; k < 498; k += 3) {
    if (k % 4 == 0) {  // a wrong stretch 10–40 m away (self-similar corridor)
      const KeyframeId m = k - 400 + 5 + (k % 16);
      ASSERT_TRUE(ch.addLoop(falseLoop(k, m < 100 ? m : k - 400 - 10)).ok());
      correct.push_back(false);
    } else {
      ASSERT_TRUE(ch.addLoop(trueLoop(r, k, k - 400)).ok());
      correct.push_back(true);
    }
  }
  const auto accepted = ch.solve();
  std::size_t good = 0, bad = 0;
  for (std::size_t i : accepted) (correct[i] ? good : bad)++;
  std::size_t n_true = 0;
  for (bool c : correct) n_true += c;
  EXPECT_EQ(bad, 0u);
  EXPECT_EQ(good, n_true);
}

TEST(LoopConsistency, OdometryTestRejectsAShortLoopFarFromOdometry) {
  const Route r = makeRoute();
  LoopConsistencyChecker ch = makeChecker(r);
  // 60 → 20: only 80 m of exact odometry between them (σ_t ≈ 0.9 m), loop says "same place"
  // while they are 80 m apart.
  ASSERT_TRUE(ch.addLoop(falseLoop(60, 20)).ok());
  EXPECT_FALSE(ch.passesOdometry(0));
  // A correct one over the same keyframes passes.
  ASSERT_TRUE(ch.addLoop(trueLoop(r, 60, 20)).ok());
  EXPECT_TRUE(ch.passesOdometry(1));
  // Disabled: the test lets everything through.
  LoopConsistencyConfig c;
  c.odometry_test = false;
  c.min_support = 0;
  LoopConsistencyChecker off = makeChecker(r, c);
  ASSERT_TRUE(off.addLoop(falseLoop(60, 20)).ok());
  EXPECT_TRUE(off.passesOdometry(0));
  EXPECT_EQ(off.solve().size(), 1u);
}

TEST(LoopConsistency, IsolatedLoopsNeedSupport) {
  const Route r = makeRoute();
  LoopConsistencyConfig c;
  c.min_support = 2;
  {
    LoopConsistencyChecker ch = makeChecker(r, c);
    ASSERT_TRUE(ch.addLoop(trueLoop(r, 450, 50)).ok());
    EXPECT_TRUE(ch.solve().empty());  // alone: nothing confirms it
    ASSERT_TRUE(ch.addLoop(trueLoop(r, 452, 52)).ok());
    EXPECT_TRUE(ch.solve().empty());  // one supporter
    ASSERT_TRUE(ch.addLoop(trueLoop(r, 456, 56)).ok());
    EXPECT_EQ(ch.solve().size(), 3u);  // each has two
    // A loop 68–80 m further along the revisit is consistent (looser odometry between them) but
    // constrains at most one of them (σ_t ≤ 2 m): it needs its own supporters.
    ASSERT_TRUE(ch.addLoop(trueLoop(r, 490, 90)).ok());
    EXPECT_TRUE(ch.consistent(0, 3));
    EXPECT_EQ(ch.solve().size(), 3u);
  }
  c.min_support = 0;
  LoopConsistencyChecker ch = makeChecker(r, c);
  ASSERT_TRUE(ch.addLoop(trueLoop(r, 450, 50)).ok());
  EXPECT_EQ(ch.solve().size(), 1u);
}

TEST(LoopConsistency, LargestConsistentGroupWins) {
  const Route r = makeRoute();
  LoopConsistencyConfig c;
  c.min_support = 0;
  LoopConsistencyChecker ch = makeChecker(r, c);
  // Three false loops with one common offset (consistent with each other), then five correct.
  for (KeyframeId k : {420, 422, 424}) ASSERT_TRUE(ch.addLoop(falseLoop(k, k - 390)).ok());
  for (KeyframeId k : {421, 423, 425, 427, 429}) ASSERT_TRUE(ch.addLoop(trueLoop(r, k, k - 400)).ok());
  EXPECT_TRUE(ch.consistent(0, 1));
  EXPECT_TRUE(ch.consistent(3, 4));
  EXPECT_FALSE(ch.consistent(0, 3));
  const auto accepted = ch.solve();
  EXPECT_EQ(accepted, (std::vector<std::size_t>{3, 4, 5, 6, 7}));
}

TEST(LoopConsistency, BadInputIsAnError) {
  LoopConsistencyConfig c;
  c.gate = 0.0;
  EXPECT_FALSE(LoopConsistencyChecker::create(c).ok());
  c = {};
  c.odom_rotation_noise = -1.0;
  EXPECT_FALSE(LoopConsistencyChecker::create(c).ok());
  c = {};
  c.loop_translation_sigma = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(LoopConsistencyChecker::create(c).ok());
  auto ch = LoopConsistencyChecker::create({});
  ASSERT_TRUE(ch.ok());
  ASSERT_TRUE(ch->addKeyframe(1, SE3d()).ok());
  EXPECT_EQ(ch->addKeyframe(1, SE3d()).code(), StatusCode::kInvalidArgument);  // twice
  SE3d nan;
  nan.translation().x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ch->addKeyframe(2, nan).code(), StatusCode::kInvalidArgument);
  ASSERT_TRUE(ch->addKeyframe(3, poseXYYaw(2, 0, 0)).ok());
  EXPECT_EQ(ch->addLoop({3, 7, SE3d()}).status().code(), StatusCode::kNotFound);
  EXPECT_EQ(ch->addLoop({3, 3, SE3d()}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ch->addLoop({3, 1, nan}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(ch->numLoops(), 0u);
  EXPECT_TRUE(ch->solve().empty());
}

}  // namespace
