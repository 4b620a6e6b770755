// Geometric verification on real scans (KITTI 00 consecutive scans, the HDL-32E gicp_pair with its
// reference transform), on simulator revisits against ground truth, and its rejections: unrelated
// places, empty clouds, bad configs.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "lvi/io/kitti.hpp"
#include "lvi/io/ply.hpp"
#include "lvi/loop/scan_context.hpp"
#include "lvi/loop/sim_keyframes.hpp"
#include "lvi/loop/verification.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi_test/data.hpp"

namespace {

using namespace lvi;
using namespace lvi::loop;

double rotDeg(const SE3d& a, const SE3d& b) { return a.so3().minus(b.so3()).norm() * 180.0 / M_PI; }
double transM(const SE3d& a, const SE3d& b) { return (a.translation() - b.translation()).norm(); }

void print(const char* what, const LoopConstraint& c) {
  std::printf("[ verify   ] %s: %s, |t| %.3f m, edges %zu\n", what, c.reason.c_str(),
              c.T_match_query.translation().norm(), c.num_edge_matches);
}

LoopVerifier verifier() {
  auto v = LoopVerifier::create({});
  EXPECT_TRUE(v.ok()) << v.status();
  return *v;
}

void expectSaneInformation(const LoopConstraint& c) {
  EXPECT_TRUE(c.information.allFinite());
  EXPECT_LT((c.information - c.information.transpose()).norm(), 1e-6 * c.information.norm());
  using Mat6 = Eigen::Matrix<double, 6, 6>;
  const double min_eig = Eigen::SelfAdjointEigenSolver<Mat6>(c.information).eigenvalues()[0];
  EXPECT_GT(min_eig, 0.0);
}

TEST(Verification, AcceptsConsecutiveKitti00ScansConsistently) {
  const auto dir = LVI_REQUIRE_DATA("kitti_00_first6");
  std::vector<PointCloud> s;
  for (int i = 0; i < 3; ++i) {
    char name[32];
    std::snprintf(name, sizeof(name), "%06d.bin", i);
    auto c = io::readKittiBin(dir / name);
    ASSERT_TRUE(c.ok()) << c.status();
    s.push_back(std::move(c).value());
  }
  const LoopVerifier v = verifier();
  LoopCandidate cand;  // no guess: identity (the car moves ~0.7–0.9 m per scan)
  SE3d T[3];
  const int pairs[3][2] = {{0, 1}, {1, 2}, {0, 2}};  // (match, query)
  for (int k = 0; k < 3; ++k) {
    auto r = v.verify(s[pairs[k][1]], s[pairs[k][0]], cand);
    ASSERT_TRUE(r.ok()) << r.status().message();
    print(k == 0 ? "kitti 0<-1" : k == 1 ? "kitti 1<-2" : "kitti 0<-2", *r);
    EXPECT_TRUE(r->accepted) << r->reason;
    EXPECT_TRUE(r->converged);
    expectSaneInformation(*r);
    T[k] = r->T_match_query;
  }
  // Forward motion of 0.5–1 m per scan (x forward), small rotation.
  EXPECT_GT(T[0].translation().x(), 0.5);
  EXPECT_LT(T[0].translation().norm(), 1.0);
  // Loop consistency: T_02 = T_01 · T_12 within 5 cm and 0.2°.
  const SE3d chained = T[0] * T[1];
  EXPECT_LT(transM(chained, T[2]), 0.05);
  EXPECT_LT(rotDeg(chained, T[2]), 0.2);
}

TEST(Verification, AcceptsGicpPairAtItsReferenceTransform) {
  const auto dir = LVI_REQUIRE_DATA("gicp_pair");
  auto src = io::readPly(dir / "source.ply");
  auto tgt = io::readPly(dir / "target.ply");
  ASSERT_TRUE(src.ok() && tgt.ok());
  std::ifstream tf((dir / "T_target_source.txt").string());
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) tf >> M(r, c);
  const SE3d T_ref(M);
  auto r = verifier().verify(*src, *tgt, LoopCandidate{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  print("gicp_pair", *r);
  EXPECT_TRUE(r->accepted) << r->reason;
  EXPECT_LT(transM(r->T_match_query, T_ref), 0.05);
  EXPECT_LT(rotDeg(r->T_match_query, T_ref), 0.3);
  expectSaneInformation(*r);
}

TEST(Verification, RejectsAKittiScanAgainstAnotherPlace) {
  const auto dir = LVI_REQUIRE_DATA("kitti_00_first6");
  auto a = io::readKittiBin(dir / "000000.bin");
  ASSERT_TRUE(a.ok());
  // The "other place": the same scan moved 30 m sideways and turned 90°, verified from an
  // identity guess — as if a detector proposed a wrong match.
  const SE3d X(SO3d::exp(Eigen::Vector3d(0, 0, M_PI / 2)), Eigen::Vector3d(20, 25, 0));
  PointCloud b = *a;
  for (auto& p : b.points) p.p = (X * p.p.cast<double>()).cast<float>();
  auto r = verifier().verify(b, *a, LoopCandidate{});
  ASSERT_TRUE(r.ok()) << r.status().message();
  print("kitti vs moved copy", *r);
  EXPECT_FALSE(r->accepted) << r->reason;
}

const SimKeyframeSource& campus() {
  static std::unique_ptr<SimKeyframeSource> src = [] {
    auto sc = sim::makeScenario("campus", {});
    EXPECT_TRUE(sc.ok()) << sc.status();
    SimKeyframeOptions o;
    o.spacing = 4.0;
    auto s = SimKeyframeSource::create(std::make_shared<sim::Scenario>(*sc), o);
    EXPECT_TRUE(s.ok()) << s.status();
    return std::make_unique<SimKeyframeSource>(std::move(s).value());
  }();
  return *src;
}

TEST(Verification, SimulatorRevisitsAcceptedAtTheTruthAndFarPlacesRejected) {
  const auto& src = campus();
  const auto& kf = src.keyframes();
  const LoopVerifier v = verifier();
  const ScanContextConfig scc;
  int revisits = 0, accepted = 0, far_tested = 0, far_accepted = 0;
  for (std::size_t i = 60; i < kf.size() && revisits < 6; i += 3) {
    // The nearest older keyframe (beyond 25 keyframes back) within 3 m.
    std::size_t best = kf.size();
    double bd = 3.0;
    for (std::size_t j = 0; j + 25 < i; ++j) {
      const double d = (kf[j].T_world_lidar.translation() - kf[i].T_world_lidar.translation()).norm();
      if (d < bd) { bd = d; best = j; }
    }
    if (best == kf.size()) continue;
    ++revisits;
    const PointCloud q = src.cloud(i), m = src.cloud(best);
    LoopCandidate cand;
    cand.query_id = i;
    cand.match_id = best;
    cand.yaw = scanContextDistance(*makeScanContext(q, scc), *makeScanContext(m, scc), 60).yaw;
    auto r = v.verify(q, m, cand);
    ASSERT_TRUE(r.ok()) << r.status().message();
    const SE3d gt = kf[best].T_world_lidar.inverse() * kf[i].T_world_lidar;
    std::printf("[ verify   ] campus %zu<-%zu (%.1f m apart): %s, error %.3f m %.2f deg\n", best, i,
                bd, r->reason.c_str(), transM(r->T_match_query, gt), rotDeg(r->T_match_query, gt));
    if (r->accepted) {
      ++accepted;
      EXPECT_LT(transM(r->T_match_query, gt), 0.15);
      EXPECT_LT(rotDeg(r->T_match_query, gt), 2.5);  // one pair converges 1.9° off (see docs)
      expectSaneInformation(*r);
    }
    // A keyframe far away (> 100 m) with the same guess must be rejected.
    for (std::size_t j = 0; j < i; j += 17) {
      if ((kf[j].T_world_lidar.translation() - kf[i].T_world_lidar.translation()).norm() < 100) continue;
      auto f = v.verify(q, src.cloud(j), cand);
      ASSERT_TRUE(f.ok());
      ++far_tested;
      print("far place", *f);
      if (f->accepted) {
        ++far_accepted;
        print("FALSE ACCEPT", *f);
      }
      break;
    }
  }
  ASSERT_GE(revisits, 4);
  EXPECT_GE(accepted, revisits - 1);
  EXPECT_GE(far_tested, 3);
  EXPECT_EQ(far_accepted, 0);
}

TEST(Verification, BadInputIsAnErrorNotACrash) {
  const LoopVerifier v = verifier();
  PointCloud empty, one;
  LidarPoint p;
  p.p = Eigen::Vector3f(5, 0, 0);
  one.push_back(p);
  EXPECT_FALSE(v.verify(empty, one, {}).ok());
  EXPECT_FALSE(v.verify(one, empty, {}).ok());
  EXPECT_FALSE(v.verify(one, one, {}).ok());  // too few points in range
  LoopCandidate bad;
  bad.T_match_query = SE3d(SO3d(), Eigen::Vector3d(std::nan(""), 0, 0));
  const PointCloud c = campus().cloud(10);
  EXPECT_FALSE(v.verify(c, c, bad).ok());
  VerificationConfig cfg;
  cfg.max_fitness = 0;
  EXPECT_FALSE(LoopVerifier::create(cfg).ok());
  cfg = {};
  cfg.min_inlier_ratio = 2;
  EXPECT_FALSE(cfg.validate().ok());
  cfg = {};
  cfg.coarse_point_stride = 0;
  EXPECT_FALSE(cfg.validate().ok());
  cfg = {};
  cfg.early_reject_ratio = -0.1;
  EXPECT_FALSE(cfg.validate().ok());
  // A scan against itself is accepted at identity.
  auto r = v.verify(c, c, {});
  ASSERT_TRUE(r.ok());
  print("campus scan vs itself", *r);
  EXPECT_TRUE(r->accepted) << r->reason;
  EXPECT_LT(r->T_match_query.translation().norm(), 0.02);
}

}  // namespace
