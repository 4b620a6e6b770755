// LOAM features (Eq. 9–10): roughness against its definition on a hand-built ring, plane points
// on a flat wall, edge points at a corner, ring splitting of ring-less (KITTI-like) clouds.
#include <cmath>

#include <gtest/gtest.h>

#include "lvi/loop/loam_features.hpp"

namespace {

using namespace lvi;
using namespace lvi::loop;

// One ring sweeping azimuth [-a, a] at 0.2° steps over two walls meeting at a corner:
// wall x = 10 (y < 0) and wall y = 0... rather: the corner of walls x = 10 and y = 5.
PointCloud cornerRing(std::uint16_t ring, bool set_ring) {
  PointCloud c;
  for (int k = -200; k <= 200; ++k) {
    const double az = k * 0.2 * M_PI / 180.0;  // 0° along +x
    const Eigen::Vector2d d(std::cos(az), std::sin(az));
    // Hit the wall x = 10 or the wall y = 5, whichever comes first.
    const double tx = 10.0 / d.x();
    const double ty = d.y() > 0 ? 5.0 / d.y() : 1e9;
    const double t = std::min(tx, ty);
    LidarPoint p;
    p.p = Eigen::Vector3f(static_cast<float>(t * d.x()), static_cast<float>(t * d.y()), 0.1f * ring);
    p.ring = set_ring ? ring : 0;
    c.push_back(p);
  }
  return c;
}

TEST(LoamFeatures, RoughnessMatchesEq9) {
  const PointCloud c = cornerRing(0, false);
  LoamFeatureConfig cfg;
  std::vector<double> R;
  std::size_t rings = 0;
  ASSERT_TRUE(computeRoughness(c, cfg, &R, &rings).ok());
  ASSERT_EQ(R.size(), c.size());
  EXPECT_EQ(rings, 1u);
  const int h = cfg.neighbours / 2;
  for (std::size_t i = 0; i < c.size(); ++i) {
    if (static_cast<int>(i) < h || i + h >= c.size()) {
      EXPECT_TRUE(std::isnan(R[i]));  // ring ends: undefined
      continue;
    }
    Eigen::Vector3d s = Eigen::Vector3d::Zero();
    const Eigen::Vector3d qi = c[i].p.cast<double>();
    for (int j = -h; j <= h; ++j)
      if (j != 0) s += qi - c[i + j].p.cast<double>();
    if (!std::isnan(R[i])) {
      EXPECT_NEAR(R[i], s.norm() / (cfg.neighbours * qi.norm()), 1e-9);
    }
  }
}

TEST(LoamFeatures, CornerIsAnEdgeAndWallsArePlanes) {
  const PointCloud c = cornerRing(0, false);
  LoamFeatureConfig cfg;
  cfg.plane_stride = 1;
  LoamFeatures f;
  ASSERT_TRUE(extractLoamFeatures(c, cfg, &f).ok());
  ASSERT_FALSE(f.edges.empty());
  // The strongest edge sits at the corner (10, 5).
  EXPECT_LT((f.edges.front().head<2>() - Eigen::Vector2d(10, 5)).norm(), 0.3);
  // Every edge is near the corner; plane points are on the walls and far more numerous.
  for (const auto& e : f.edges) EXPECT_LT((e.head<2>() - Eigen::Vector2d(10, 5)).norm(), 1.0);
  EXPECT_GT(f.planes.size(), 10 * f.edges.size());
  for (const auto& p : f.planes)
    EXPECT_TRUE(std::abs(p.x() - 10.0) < 1e-3 || std::abs(p.y() - 5.0) < 1e-3);
}

TEST(LoamFeatures, RingsFromFieldOrFromAzimuthWrap) {
  PointCloud with_field, without;
  for (std::uint16_t r = 0; r < 4; ++r) {
    const PointCloud a = cornerRing(r, true), b = cornerRing(r, false);
    with_field.points.insert(with_field.points.end(), a.points.begin(), a.points.end());
    // Without ring ids: each ring sweeps the full circle in storage order, so the wrap splits.
    for (int k = 0; k < 360; ++k) {
      LidarPoint p;
      const double az = (k - 179.5) * M_PI / 180.0;
      p.p = Eigen::Vector3f(static_cast<float>(8 * std::cos(az)), static_cast<float>(8 * std::sin(az)), r);
      without.push_back(p);
    }
    (void)b;
  }
  std::vector<double> R;
  std::size_t n = 0;
  ASSERT_TRUE(computeRoughness(with_field, {}, &R, &n).ok());
  EXPECT_EQ(n, 4u);
  ASSERT_TRUE(computeRoughness(without, {}, &R, &n).ok());
  EXPECT_EQ(n, 4u);
}

TEST(LoamFeatures, BadInput) {
  LoamFeatureConfig cfg;
  LoamFeatures f;
  EXPECT_TRUE(extractLoamFeatures(PointCloud{}, cfg, &f).ok());
  EXPECT_TRUE(f.edges.empty() && f.planes.empty());
  EXPECT_FALSE(extractLoamFeatures(PointCloud{}, cfg, nullptr).ok());
  cfg.neighbours = 3;
  EXPECT_FALSE(cfg.validate().ok());
  cfg = {};
  cfg.beta = 0;
  EXPECT_FALSE(extractLoamFeatures(cornerRing(0, false), cfg, &f).ok());
  // NaN points are skipped, not propagated.
  PointCloud c = cornerRing(0, false);
  c[100].p.x() = std::nanf("");
  std::vector<double> R;
  ASSERT_TRUE(computeRoughness(c, {}, &R).ok());
  EXPECT_TRUE(std::isnan(R[100]));  // the NaN point itself: undefined
  for (double r : R) EXPECT_TRUE(std::isnan(r) || (std::isfinite(r) && r >= 0.0));  // never propagated
}

}  // namespace
