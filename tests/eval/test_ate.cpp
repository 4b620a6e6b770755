#include "lvi/eval/ate.hpp"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "eval_test_util.hpp"
#include "lvi/eval/association.hpp"
#include "lvi/eval/error_statistics.hpp"

namespace lvi::eval {
namespace {

using test::sCurve;
using test::transformed;

TEST(ErrorStatistics, MatchesHandComputedValues) {
  const auto s = computeStatistics({3.0, 1.0, 4.0, 2.0});
  EXPECT_EQ(s.count, 4u);
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.median, 2.5);  // even count: mean of the two middle values
  EXPECT_DOUBLE_EQ(s.sse, 30.0);
  EXPECT_DOUBLE_EQ(s.rmse, std::sqrt(7.5));
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));  // population std
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(computeStatistics({5.0, 1.0, 2.0}).median, 2.0);
  EXPECT_EQ(computeStatistics({}).count, 0u);
}

TEST(Ate, TrajectoryAgainstItselfIsZero) {
  const auto gt = sCurve(300);
  for (Alignment a : {Alignment::kNone, Alignment::kOrigin, Alignment::kSE3, Alignment::kSim3}) {
    const auto r = computeAte(gt, gt, a);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_LT(r->translation_m.max, 1e-9) << toString(a);
    EXPECT_LT(r->rotation_deg.max, 1e-6) << toString(a);
    EXPECT_EQ(r->translation_m.count, gt.size());
  }
}

TEST(Ate, RigidlyMovedCopyIsZeroAfterAlignmentOnly) {
  const auto gt = sCurve(400);
  const SE3d T(SO3d::exp(Eigen::Vector3d(0.3, -0.2, 1.2)), Eigen::Vector3d(50, -20, 7));
  const auto est = transformed(gt, T);
  for (Alignment a : {Alignment::kOrigin, Alignment::kSE3, Alignment::kSim3}) {
    const auto r = computeAte(gt, est, a);
    ASSERT_TRUE(r.ok());
    EXPECT_LT(r->translation_m.rmse, 1e-8) << toString(a);
    EXPECT_LT(r->rotation_deg.max, 1e-5) << toString(a);
  }
  const auto raw = computeAte(gt, est, Alignment::kNone);
  ASSERT_TRUE(raw.ok());
  EXPECT_GT(raw->translation_m.rmse, 10.0);
}

// A straight drive: positions on one line leave the SE(3) alignment's roll about it free; the
// orientations (here rolling and yawing along the way) must fix it, so a rigidly moved copy has
// zero rotation error too, and a copy with a known orientation error reports that error.
TEST(Ate, StraightDriveRollIsTakenFromTheOrientations) {
  std::vector<SE3d> gt;
  for (int i = 0; i < 200; ++i) {
    const double s = 0.1 * i;
    gt.emplace_back(SO3d::exp(Eigen::Vector3d(0.2 * std::sin(s), 0.05 * s, 0.3 * std::cos(0.5 * s))),
                    Eigen::Vector3d(2.0 + 1.5 * s, -1.0, 0.5));
  }
  const SE3d T(SO3d::exp(Eigen::Vector3d(1.1, -0.7, 2.3)), Eigen::Vector3d(-4, 9, 3));
  const auto est = transformed(gt, T);
  for (Alignment a : {Alignment::kSE3, Alignment::kSim3}) {
    const auto r = computeAte(gt, est, a);
    ASSERT_TRUE(r.ok()) << r.status();
    EXPECT_LT(r->translation_m.rmse, 1e-8) << toString(a);
    EXPECT_LT(r->rotation_deg.max, 1e-5) << toString(a);
  }
  // Every estimated orientation off by 2 degrees about the body's own z: the error is about 2 degrees
  // (Q may trade a little of it between poses).
  std::vector<SE3d> off = est;
  for (SE3d& P : off) P = SE3d(P.so3() * SO3d::exp(Eigen::Vector3d(0, 0, 2.0 * 3.14159265358979323846 / 180.0)), P.translation());
  const auto r = computeAte(gt, off, Alignment::kSE3);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->rotation_deg.rmse, 2.0, 0.5);
}

TEST(Ate, KnownTranslationOffsetWithoutAlignment) {
  const auto gt = sCurve(100);
  const Eigen::Vector3d offset(0.3, -0.4, 1.2);  // |offset| = 1.3 m
  std::vector<SE3d> est;
  for (const auto& P : gt) est.emplace_back(P.so3(), P.translation() + offset);
  const auto r = computeAte(gt, est, Alignment::kNone);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->translation_m.rmse, 1.3, 1e-12);
  EXPECT_NEAR(r->translation_m.min, 1.3, 1e-12);
  EXPECT_NEAR(r->translation_m.std, 0.0, 1e-9);
  // SE(3) alignment removes a pure translation entirely.
  EXPECT_LT(computeAte(gt, est, Alignment::kSE3)->translation_m.max, 1e-9);
}

TEST(Ate, Sim3RecoversAKnownScale) {
  const auto gt = sCurve(500);
  const SE3d T(SO3d::exp(Eigen::Vector3d(0.1, 0.2, -2.0)), Eigen::Vector3d(-3, 4, 5));
  const auto est = transformed(gt, T, /*scale=*/0.37);  // a monocular estimate at 0.37 scale
  const auto r = computeAte(gt, est, Alignment::kSim3);
  ASSERT_TRUE(r.ok());
  EXPECT_NEAR(r->alignment.scale, 1.0 / 0.37, 1e-9);
  EXPECT_LT(r->translation_m.max, 1e-8);
  // SE(3) cannot absorb the scale.
  EXPECT_GT(computeAte(gt, est, Alignment::kSE3)->translation_m.rmse, 1.0);
}

TEST(Ate, MatchesANaiveReferenceOnANoisyEstimate) {
  // Independent check of the statistics: errors recomputed here from the returned alignment.
  const auto gt = sCurve(200);
  std::vector<SE3d> est;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const double k = static_cast<double>(i);
    est.emplace_back(gt[i].so3(), gt[i].translation() + Eigen::Vector3d(0.1 * std::sin(k), 0.05 * std::cos(3 * k), 0.02));
  }
  const auto r = computeAte(gt, est, Alignment::kSE3);
  ASSERT_TRUE(r.ok());
  double sse = 0, sum = 0;
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const double e = (gt[i].translation() - (r->alignment.R_gt_est * est[i].translation() + r->alignment.t_gt_est)).norm();
    sse += e * e;
    sum += e;
  }
  EXPECT_NEAR(r->translation_m.rmse, std::sqrt(sse / 200.0), 1e-12);
  EXPECT_NEAR(r->translation_m.mean, sum / 200.0, 1e-12);
  // The least-squares alignment is no worse than none.
  EXPECT_LE(r->translation_m.rmse, computeAte(gt, est, Alignment::kNone)->translation_m.rmse);
}

TEST(Ate, BadInputIsAClearError) {
  const auto gt = sCurve(10);
  EXPECT_EQ(computeAte({}, {}, Alignment::kNone).status().code(), StatusCode::kInvalidArgument);
  const std::vector<SE3d> shorter(gt.begin(), gt.begin() + 9);
  const auto mism = computeAte(gt, shorter, Alignment::kSE3);
  EXPECT_EQ(mism.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(mism.status().message().find("10 ground-truth poses but 9"), std::string::npos) << mism.status();
  auto bad = gt;
  bad[4].translation().x() = std::numeric_limits<double>::infinity();
  const auto nf = computeAte(gt, bad, Alignment::kNone);
  EXPECT_EQ(nf.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(nf.status().message().find("pose 4"), std::string::npos) << nf.status();
  const std::vector<SE3d> still(10, SE3d::identity());
  EXPECT_FALSE(computeAte(gt, still, Alignment::kSim3).ok());
}

std::vector<io::StampedPose> stamped(const std::vector<SE3d>& poses, double t0, double dt) {
  std::vector<io::StampedPose> out;
  for (std::size_t i = 0; i < poses.size(); ++i) out.push_back({t0 + dt * static_cast<double>(i), poses[i]});
  return out;
}

TEST(Association, NearestStampWithinMaxDt) {
  const auto gt_poses = sCurve(200);
  const auto gt = stamped(gt_poses, 100.0, 0.005);                      // 200 Hz, 100.000 .. 100.995 s
  const auto est = stamped(std::vector<SE3d>(gt_poses.begin(), gt_poses.begin() + 20), 100.0021, 0.05);  // 20 Hz
  TimeAssociationOptions o;
  o.max_dt = 0.003;
  const auto a = associateByTime(gt, est, o);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_EQ(a->gt.size(), 20u);
  for (std::size_t k = 0; k < 20; ++k) {
    EXPECT_EQ(a->est_index[k], k);
    EXPECT_EQ(a->gt_index[k], 10 * k);  // 100.0021 + 0.05k is nearest to gt stamp 100 + 0.05k
  }
  // A tighter max_dt drops everything.
  o.max_dt = 0.001;
  const auto none = associateByTime(gt, est, o);
  EXPECT_EQ(none.status().code(), StatusCode::kInvalidArgument);
  // A time offset brings them back.
  o.est_time_offset = -0.0021;
  EXPECT_EQ(associateByTime(gt, est, o)->gt.size(), 20u);
}

TEST(Association, NoTimeOverlapNamesBothRanges) {
  const auto poses = sCurve(10);
  const auto r = associateByTime(stamped(poses, 0.0, 0.1), stamped(poses, 1e9, 0.1));
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(r.status().message().find("s vs ns"), std::string::npos) << r.status();
}

TEST(Association, BadInput) {
  const auto poses = sCurve(10);
  EXPECT_FALSE(associateByTime({}, stamped(poses, 0, 0.1)).ok());
  auto back = stamped(poses, 0, 0.1);
  back[5].stamp = back[3].stamp;
  EXPECT_FALSE(associateByTime(stamped(poses, 0, 0.1), back).ok());
  EXPECT_EQ(associateByIndex(poses, std::vector<SE3d>(poses.begin(), poses.begin() + 5)).status().code(),
            StatusCode::kInvalidArgument);
  const std::vector<std::size_t> idx = {0, 3, 99};
  EXPECT_EQ(associateByIndex(poses, {poses[0], poses[1], poses[2]}, &idx).status().code(), StatusCode::kOutOfRange);
  const std::vector<std::size_t> dup = {1, 1, 2};
  EXPECT_FALSE(associateByIndex(poses, {poses[0], poses[1], poses[2]}, &dup).ok());
  const std::vector<std::size_t> ok = {2, 5, 7};
  const auto a = associateByIndex(poses, {poses[2], poses[5], poses[7]}, &ok);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->gt[1].isApprox(poses[5]));
}

}  // namespace
}  // namespace lvi::eval
