// Loop detectors: Scan Context descriptor invariance (rotation about z → column shift = yaw),
// retrieval of revisits in a simulator scenario, the distance detector against ground truth,
// k-d tree retrieval against brute force, save/load round trips, corrupt blobs and bad input.
#include <cmath>
#include <cstdio>
#include <memory>

#include <gtest/gtest.h>

#include "lvi/loop/detector_factory.hpp"
#include "lvi/loop/distance_detector.hpp"
#include "lvi/loop/scan_context.hpp"
#include "lvi/loop/scan_context_detector.hpp"
#include "lvi/loop/sim_keyframes.hpp"
#include "lvi/sim/scenario.hpp"

namespace {

using namespace lvi;
using namespace lvi::loop;
constexpr double kPi = 3.14159265358979323846;

double wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }

// Keyframes of the campus scenario (shared by the tests of this file; built once).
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

PointCloud rotateZ(const PointCloud& in, double yaw) {
  PointCloud out = in;
  const Eigen::Matrix3f R = SO3d::exp(Eigen::Vector3d(0, 0, yaw)).matrix().cast<float>();
  for (auto& p : out.points) p.p = R * p.p;
  return out;
}

TEST(ScanContext, RotationAboutZGivesTheYawWithinOneSector) {
  const PointCloud match = campus().cloud(10);
  ASSERT_GT(match.size(), 1000u);
  ScanContextConfig cfg;
  auto m = makeScanContext(match, cfg);
  ASSERT_TRUE(m.ok()) << m.status();
  const double sector = 2 * kPi / cfg.num_sectors;
  for (double psi : {0.0, 0.3, 1.0, -2.0, 3.0, -0.05}) {
    // p_match = Rz(psi) p_query  →  p_query = Rz(−psi) p_match.
    const PointCloud query = rotateZ(match, -psi);
    auto q = makeScanContext(query, cfg);
    ASSERT_TRUE(q.ok());
    const ScanContextMatch r = scanContextDistance(*q, *m, cfg.search_window);
    EXPECT_LE(std::abs(wrap(r.yaw - psi)), sector) << "psi " << psi << " yaw " << r.yaw;
    // Sub-sector misalignment moves points across bin borders: not 0, but well below another
    // place's distance (checked below).
    EXPECT_LT(r.distance, 0.35) << "psi " << psi;
    // Ring keys are rotation invariant up to sector boundary effects.
    EXPECT_LT((q->ring_key - m->ring_key).lpNorm<Eigen::Infinity>(), 0.1);
  }
  // A different place is further than the same place rotated.
  auto other = makeScanContext(campus().cloud(120), cfg);
  ASSERT_TRUE(other.ok());
  const double d_same = scanContextDistance(*makeScanContext(rotateZ(match, 1.0), cfg), *m, 60).distance;
  const double d_other = scanContextDistance(*other, *m, 60).distance;
  std::printf("[ campus   ] column-shift distance: same place turned 1 rad %.3f, another place %.3f\n",
              d_same, d_other);
  EXPECT_GT(d_other, d_same + 0.1);
  // Restricted (sector-key pre-aligned) search finds the same shift on a pure rotation.
  const auto q = makeScanContext(rotateZ(match, -1.0), cfg);
  EXPECT_LE(std::abs(wrap(scanContextDistance(*q, *m, 3).yaw - 1.0)), sector);
}

TEST(ScanContext, BadInput) {
  ScanContextConfig cfg;
  EXPECT_FALSE(makeScanContext(PointCloud{}, cfg).ok());
  PointCloud far;
  LidarPoint p;
  p.p = Eigen::Vector3f(500, 0, 0);
  far.push_back(p);
  EXPECT_FALSE(makeScanContext(far, cfg).ok());
  cfg.num_sectors = 0;
  EXPECT_FALSE(cfg.validate().ok());
  // Different shapes: distance 1 (no match), not a crash.
  ScanContextConfig a, b;
  b.num_rings = 10;
  const PointCloud c = campus().cloud(0);
  EXPECT_EQ(scanContextDistance(*makeScanContext(c, a), *makeScanContext(c, b), 60).distance, 1.0);
}

// Queries every keyframe against the older ones; returns (queries with a true revisit,
// top-1 within 4 m of them).
std::pair<int, int> revisitRecall(LoopDetector& det, const SimKeyframeSource& src, bool with_cloud) {
  LoopQueryOptions qo;
  qo.max_candidates = 1;
  qo.exclude_recent_keyframes = 25;  // 100 m
  qo.exclude_recent_seconds = 0.0;
  int positives = 0, found = 0;
  det.clear();
  for (std::size_t i = 0; i < src.size(); ++i) {
    const PointCloud c = with_cloud ? src.cloud(i) : PointCloud{};
    const LoopKeyframe kf = src.loopKeyframe(i, with_cloud ? &c : nullptr);
    bool revisit = false;
    for (std::size_t j = 0; j + qo.exclude_recent_keyframes < i; ++j)
      if ((src.keyframes()[j].T_world_lidar.translation() - src.keyframes()[i].T_world_lidar.translation()).norm() < 3.0)
        revisit = true;
    if (revisit) {
      auto r = det.query(kf, qo);
      EXPECT_TRUE(r.ok()) << r.status();
      ++positives;
      if (r.ok() && !r->empty()) {
        const auto& m = src.keyframes()[r->front().match_id];
        if ((m.T_world_lidar.translation() - src.keyframes()[i].T_world_lidar.translation()).norm() < 4.0) ++found;
        EXPECT_LE(r->front().match_id + qo.exclude_recent_keyframes, i);  // exclusion respected
      }
    }
    EXPECT_TRUE(det.addKeyframe(kf).ok());
  }
  return {positives, found};
}

TEST(ScanContextDetector, FindsRevisitsInCampus) {
  auto det = ScanContextDetector::create({});
  ASSERT_TRUE(det.ok());
  const auto [pos, found] = revisitRecall(*det, campus(), true);
  std::printf("[ campus   ] scancontext: %d of %d revisiting queries have a top-1 within 4 m\n", found, pos);
  ASSERT_GT(pos, 10);
  EXPECT_GE(found, 0.8 * pos);
}

TEST(DistanceDetector, ExactOdometryFindsEveryRevisitWithTheRelativePose) {
  auto sc = sim::makeScenario("campus", {});
  ASSERT_TRUE(sc.ok());
  SimKeyframeOptions o;
  o.spacing = 4.0;
  o.odom_translation_noise = 0.0;
  o.odom_yaw_noise = 0.0;
  auto src = SimKeyframeSource::create(std::make_shared<sim::Scenario>(*sc), o);
  ASSERT_TRUE(src.ok());
  auto det = DistanceLoopDetector::create({});
  ASSERT_TRUE(det.ok());
  const auto [pos, found] = revisitRecall(*det, *src, false);
  ASSERT_GT(pos, 10);
  EXPECT_EQ(found, pos);
  // The guess is the ground-truth relative pose when odometry is exact.
  LoopQueryOptions qo;
  qo.exclude_recent_keyframes = 25;
  qo.exclude_recent_seconds = 0;
  for (std::size_t i = 100; i < src->size(); i += 7) {
    auto r = det->query(src->loopKeyframe(i, nullptr), qo);
    ASSERT_TRUE(r.ok());
    for (const auto& c : *r) {
      const SE3d gt = src->keyframes()[c.match_id].T_world_lidar.inverse() * src->keyframes()[i].T_world_lidar;
      ASSERT_TRUE(c.T_match_query.has_value());
      EXPECT_TRUE(c.T_match_query->isApprox(gt, 1e-6));
      EXPECT_GE(c.score, 0.0);
      EXPECT_LE(c.score, 1.0);
    }
  }
  // Save / load round trip gives the same answers; corrupt blobs are refused.
  std::vector<std::uint8_t> blob;
  ASSERT_TRUE(det->save(&blob).ok());
  auto det2 = DistanceLoopDetector::create({});
  ASSERT_TRUE(det2->load(blob).ok());
  EXPECT_EQ(det2->size(), det->size());
  auto a = det->query(src->loopKeyframe(src->size() - 1, nullptr), qo);
  auto b = det2->query(src->loopKeyframe(src->size() - 1, nullptr), qo);
  ASSERT_EQ(a->size(), b->size());
  for (std::size_t k = 0; k < a->size(); ++k) EXPECT_EQ((*a)[k].match_id, (*b)[k].match_id);
  std::vector<std::uint8_t> bad(blob.begin(), blob.begin() + blob.size() / 2);
  EXPECT_FALSE(det2->load(bad).ok());
  EXPECT_EQ(det2->size(), det->size());  // unchanged after a failed load
  bad = blob;
  bad[0] = 'X';
  EXPECT_FALSE(det2->load(bad).ok());
  // Bad input.
  LoopKeyframe nan_kf;
  nan_kf.id = 1u << 30;
  nan_kf.T_world_lidar.translation().x() = std::nan("");
  EXPECT_FALSE(det->addKeyframe(nan_kf).ok());
  LoopKeyframe old_kf;
  old_kf.id = 0;  // not increasing
  EXPECT_FALSE(det->addKeyframe(old_kf).ok());
}

TEST(ScanContextDetector, TreeRetrievalEqualsBruteForce) {
  // Same candidates whether the tree is rebuilt every keyframe or never (linear search).
  ScanContextDetectorConfig ct, cl;
  ct.tree_rebuild_period = 1;
  cl.tree_rebuild_period = 1 << 30;
  auto t = ScanContextDetector::create(ct);
  auto l = ScanContextDetector::create(cl);
  const auto& src = campus();
  std::vector<ScanContext> d;
  for (std::size_t i = 0; i < src.size(); i += 2) d.push_back(*makeScanContext(src.cloud(i), ct.descriptor));
  LoopQueryOptions qo;
  qo.max_candidates = 5;
  qo.exclude_recent_keyframes = 10;
  qo.exclude_recent_seconds = 0;
  int compared = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (i > 20) {
      auto a = t->queryDescriptor(i, i, d[i], qo);
      auto b = l->queryDescriptor(i, i, d[i], qo);
      ASSERT_TRUE(a.ok() && b.ok());
      ASSERT_EQ(a->size(), b->size());
      for (std::size_t k = 0; k < a->size(); ++k) {
        EXPECT_EQ((*a)[k].match_id, (*b)[k].match_id);
        EXPECT_LE((*a)[k].match_id + qo.exclude_recent_keyframes, i);
      }
      ++compared;
    }
    ASSERT_TRUE(t->addDescriptor(i, i, d[i]).ok());
    ASSERT_TRUE(l->addDescriptor(i, i, d[i]).ok());
  }
  EXPECT_GT(compared, 50);

  // Save / load: identical answers, version and corruption checks.
  std::vector<std::uint8_t> blob;
  ASSERT_TRUE(t->save(&blob).ok());
  auto r = ScanContextDetector::create({});
  ASSERT_TRUE(r->load(blob).ok());
  ASSERT_EQ(r->size(), t->size());
  for (std::size_t i = 0; i < d.size(); i += 9) {
    auto a = t->queryDescriptor(1000 + i, 1000.0 + i, d[i], qo);
    auto b = r->queryDescriptor(1000 + i, 1000.0 + i, d[i], qo);
    ASSERT_EQ(a->size(), b->size());
    for (std::size_t k = 0; k < a->size(); ++k) {
      EXPECT_EQ((*a)[k].match_id, (*b)[k].match_id);
      EXPECT_EQ((*a)[k].score, (*b)[k].score);
      EXPECT_EQ((*a)[k].yaw, (*b)[k].yaw);
    }
  }
  std::vector<std::uint8_t> bad = blob;
  bad[4] = 99;  // version
  EXPECT_EQ(r->load(bad).code(), StatusCode::kUnsupported);
  bad = blob;
  bad.resize(blob.size() - 3);
  EXPECT_FALSE(r->load(bad).ok());
  bad = blob;
  bad.push_back(0);
  EXPECT_FALSE(r->load(bad).ok());
  EXPECT_FALSE(r->load({}).ok());
  bad = blob;
  for (std::size_t k = 40; k < 80; ++k) bad[k] = 0xff;  // NaN bins / garbage
  EXPECT_FALSE(r->load(bad).ok());
  EXPECT_EQ(r->size(), t->size());  // failed loads leave it unchanged
}

TEST(ScanContextDetector, BadInputIsAnError) {
  auto det = ScanContextDetector::create({});
  PointCloud empty;
  LoopKeyframe kf;
  kf.cloud = &empty;
  EXPECT_FALSE(det->addKeyframe(kf).ok());
  kf.cloud = nullptr;
  EXPECT_FALSE(det->addKeyframe(kf).ok());
  EXPECT_FALSE(det->query(kf, {}).ok());
  EXPECT_EQ(det->size(), 0u);
  ScanContextDetectorConfig bad;
  bad.num_ring_key_candidates = 0;
  EXPECT_FALSE(ScanContextDetector::create(bad).ok());
  LoopQueryOptions qo;
  qo.max_candidates = 0;
  const PointCloud c = campus().cloud(0);
  kf.cloud = &c;
  EXPECT_FALSE(det->query(kf, qo).ok());
  // An empty database answers with no candidate.
  auto r = det->query(kf, {});
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->empty());
}

TEST(DetectorFactory, NamesAndLcNetPlaceholder) {
  auto d = makeLoopDetector("distance");
  ASSERT_TRUE(d.ok());
  EXPECT_EQ((*d)->name(), "distance");
  auto s = makeLoopDetector("scancontext");
  ASSERT_TRUE(s.ok());
  EXPECT_EQ((*s)->name(), "scancontext");
  auto u = makeLoopDetector("nope");
  EXPECT_EQ(u.status().code(), StatusCode::kNotFound);
  DetectorOptions o;
  o.distance.search_radius = -1;
  EXPECT_FALSE(makeLoopDetector("distance", o).ok());
  auto l = makeLoopDetector("lcnet");
  if (!l.ok()) {
    EXPECT_EQ(l.status().code(), StatusCode::kNotFound);
  }
}

}  // namespace
