// VoxelMap: k-NN equals brute force, bucket invariants, far-voxel removal keeps memory bounded.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "lvi/lidar/voxel_map.hpp"

namespace {

using Vec3 = Eigen::Vector3d;

std::vector<Vec3> randomCloud(std::mt19937& rng, int n, double half_extent) {
  std::uniform_real_distribution<double> u(-half_extent, half_extent);
  std::vector<Vec3> pts(n);
  for (auto& p : pts) p = Vec3(u(rng), u(rng), u(rng));
  return pts;
}

TEST(VoxelMap, KnnEqualsBruteForce) {
  std::mt19937 rng(5);
  lvi::VoxelMapConfig cfg;
  cfg.voxel_size = 1.0;
  cfg.max_points_per_voxel = 30;
  cfg.min_point_distance = 0.02;
  auto map = lvi::VoxelMap::create(cfg);
  ASSERT_TRUE(map.ok());
  map->insert(randomCloud(rng, 40000, 10.0));
  const std::vector<Vec3> stored = map->points();
  ASSERT_EQ(stored.size(), map->numPoints());
  const int k = 5;
  const double radius = cfg.voxel_size;  // covered exactly by the 3×3×3 search
  std::uniform_real_distribution<double> u(-10.5, 10.5);
  int compared = 0;
  for (int q = 0; q < 500; ++q) {
    const Vec3 query(u(rng), u(rng), u(rng));
    std::vector<double> brute;
    for (const auto& p : stored) {
      const double d2 = (p - query).squaredNorm();
      if (d2 <= radius * radius) brute.push_back(d2);
    }
    std::sort(brute.begin(), brute.end());
    if (brute.size() > static_cast<std::size_t>(k)) brute.resize(k);
    Vec3 pts[k];
    double sq[k];
    const int found = map->knn(query, k, radius, pts, sq);
    ASSERT_EQ(found, static_cast<int>(brute.size()));
    for (int i = 0; i < found; ++i) {
      EXPECT_EQ(sq[i], brute[i]);
      EXPECT_EQ((pts[i] - query).squaredNorm(), sq[i]);
    }
    compared += found;
  }
  EXPECT_GT(compared, 1000);
}

// max_search_l1 = 1 (iVox's NEARBY7) and 2 (NEARBY19): the k-NN equals brute force over the
// points of the searched voxels (the query's and those at L1 offset ≤ the limit), and the full
// block's result is never further (it searches a superset).
TEST(VoxelMap, RestrictedSearchEqualsBruteForceOverItsVoxels) {
  for (int l1 : {1, 2}) {
    std::mt19937 rng(9);
    lvi::VoxelMapConfig cfg;
    cfg.voxel_size = 0.5;
    cfg.max_points_per_voxel = 20;
    cfg.min_point_distance = 0.02;
    lvi::VoxelMapConfig cfg_l1 = cfg;
    cfg_l1.max_search_l1 = l1;
    auto map = lvi::VoxelMap::create(cfg_l1);
    auto full = lvi::VoxelMap::create(cfg);
    ASSERT_TRUE(map.ok() && full.ok());
    const std::vector<Vec3> cloud = randomCloud(rng, 20000, 4.0);
    map->insert(cloud);
    full->insert(cloud);
    const std::vector<Vec3> stored = map->points();
    const int k = 5;
    const double radius = 1.0;
    std::uniform_real_distribution<double> u(-4.2, 4.2);
    int compared = 0, shorter = 0;
    for (int q = 0; q < 400; ++q) {
      const Vec3 query(u(rng), u(rng), u(rng));
      const lvi::VoxelKey c = map->keyOf(query);
      std::vector<double> brute;
      for (const auto& p : stored) {
        const lvi::VoxelKey v = map->keyOf(p);
        const int dx = std::abs(v.x - c.x), dy = std::abs(v.y - c.y), dz = std::abs(v.z - c.z);
        if (std::max({dx, dy, dz}) > 1 || dx + dy + dz > l1) continue;
        const double d2 = (p - query).squaredNorm();
        if (d2 <= radius * radius) brute.push_back(d2);
      }
      std::sort(brute.begin(), brute.end());
      if (brute.size() > static_cast<std::size_t>(k)) brute.resize(k);
      Vec3 pts[k], pts_full[k];
      double sq[k], sq_full[k];
      const int found = map->knn(query, k, radius, pts, sq);
      ASSERT_EQ(found, static_cast<int>(brute.size())) << "l1 " << l1;
      for (int i = 0; i < found; ++i) EXPECT_EQ(sq[i], brute[i]);
      const int found_full = full->knn(query, k, radius, pts_full, sq_full);
      ASSERT_GE(found_full, found);
      for (int i = 0; i < found; ++i) EXPECT_LE(sq_full[i], sq[i]);
      if (found == k && sq_full[k - 1] < sq[k - 1]) ++shorter;
      compared += found;
    }
    EXPECT_GT(compared, 1000);
    EXPECT_GT(shorter, 0) << "the restricted search should miss some neighbours (l1 " << l1 << ")";
  }
  lvi::VoxelMapConfig bad;
  bad.max_search_l1 = -1;
  EXPECT_FALSE(bad.validate().ok());
}

// removeFar() deletes entries from the open-addressing table in place (backward shift): after
// many removals and re-insertions, exactly the near points remain, every one is found by the
// k-NN, and the k-NN still equals brute force.
TEST(VoxelMap, RemovalKeepsTheMapConsistentAndKnnExact) {
  std::mt19937 rng(8);
  lvi::VoxelMapConfig cfg;
  cfg.voxel_size = 0.5;
  cfg.max_points_per_voxel = 8;
  cfg.min_point_distance = 0.02;
  cfg.max_distance = 4.0;
  auto map = lvi::VoxelMap::create(cfg);
  ASSERT_TRUE(map.ok());
  Vec3 origin = Vec3::Zero();
  for (int round = 0; round < 40; ++round) {
    origin += Vec3(0.7, 0.3 * std::sin(round), 0.0);
    std::vector<Vec3> cloud = randomCloud(rng, 3000, 5.0);
    for (auto& p : cloud) p += origin;
    map->insert(cloud);
    const std::size_t voxels_before = map->numVoxels();
    const std::size_t removed = map->removeFar(origin);
    EXPECT_EQ(map->numVoxels(), voxels_before - removed);
  }
  const std::vector<Vec3> stored = map->points();
  ASSERT_EQ(stored.size(), map->numPoints());
  const double half_diag = std::sqrt(3.0) * 0.5 * cfg.voxel_size;
  for (const auto& p : stored) {
    ASSERT_LE((p - origin).norm(), cfg.max_distance + half_diag + 1e-9);
    // Every stored point is its own nearest neighbour (its voxel is reachable in the table).
    Vec3 nn;
    double sq;
    ASSERT_EQ(map->knn(p, 1, 0.1, &nn, &sq), 1);
    EXPECT_LT(sq, 1e-12);
  }
  const int k = 5;
  const double radius = cfg.voxel_size;
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  for (int q = 0; q < 300; ++q) {
    const Vec3 query = origin + Vec3(u(rng), u(rng), u(rng));
    std::vector<double> brute;
    for (const auto& p : stored) {
      const double d2 = (p - query).squaredNorm();
      if (d2 <= radius * radius) brute.push_back(d2);
    }
    std::sort(brute.begin(), brute.end());
    if (brute.size() > static_cast<std::size_t>(k)) brute.resize(k);
    Vec3 pts[k];
    double sq[k];
    const int found = map->knn(query, k, radius, pts, sq);
    ASSERT_EQ(found, static_cast<int>(brute.size()));
    for (int i = 0; i < found; ++i) EXPECT_EQ(sq[i], brute[i]);
  }
  // Prefetch hints change nothing and accept any input.
  map->prefetch(Vec3(NAN, 0, 0));
  map->prefetchPoints(Vec3(1e300, 0, 0));
  map->prefetchPoints(origin);
  EXPECT_EQ(map->points().size(), stored.size());
}

TEST(VoxelMap, BucketCapacityAndMinimumDistanceHold) {
  std::mt19937 rng(6);
  lvi::VoxelMapConfig cfg;
  cfg.voxel_size = 0.5;
  cfg.max_points_per_voxel = 10;
  cfg.min_point_distance = 0.1;
  auto map = lvi::VoxelMap::create(cfg);
  ASSERT_TRUE(map.ok());
  const auto cloud = randomCloud(rng, 20000, 2.0);
  const std::size_t kept = map->insert(cloud);
  EXPECT_EQ(kept, map->numPoints());
  EXPECT_LT(kept, cloud.size());
  EXPECT_LE(map->maxPointsInAnyVoxel(), 10u);
  // Within a voxel, kept points are at least min_point_distance apart.
  const auto pts = map->points();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    for (std::size_t j = i + 1; j < pts.size(); ++j) {
      if (map->keyOf(pts[i]) == map->keyOf(pts[j])) {
        ASSERT_GE((pts[i] - pts[j]).norm(), 0.1);
      }
    }
  }
  // Re-inserting the same points adds nothing; NaN points are skipped.
  EXPECT_EQ(map->insert(pts), 0u);
  std::vector<Vec3> bad{Vec3(NAN, 0, 0), Vec3(0, INFINITY, 0)};
  EXPECT_EQ(map->insert(bad), 0u);
  Vec3 out[3];
  double sq[3];
  EXPECT_EQ(map->knn(Vec3(NAN, 0, 0), 3, 1.0, out, sq), 0);
}

TEST(VoxelMap, MemoryStaysBoundedOver10000Scans) {
  // A 10 km drive: 10 000 scans 1 m apart, each 300 points within 60 m of the sensor (ground and
  // two walls), with far voxels removed after every scan.
  lvi::VoxelMapConfig cfg;
  cfg.voxel_size = 1.0;
  cfg.max_points_per_voxel = 10;
  cfg.min_point_distance = 0.1;
  cfg.max_distance = 80.0;
  auto map = lvi::VoxelMap::create(cfg);
  ASSERT_TRUE(map.ok());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-60.0, 60.0), h(0.0, 5.0);
  // Voxels whose centre lies within max_distance of the sensor: at most the ball's volume
  // (with a margin of one voxel diagonal) divided by the voxel volume.
  const double R = cfg.max_distance + std::sqrt(3.0) * cfg.voxel_size;
  const double bound = 4.0 / 3.0 * M_PI * R * R * R / std::pow(cfg.voxel_size, 3);
  std::size_t max_voxels = 0, max_points = 0, voxels_at_half = 0;
  std::vector<Vec3> scan(300);
  for (int s = 0; s < 10000; ++s) {
    const Vec3 origin(static_cast<double>(s), 0.0, 0.0);
    for (std::size_t i = 0; i < scan.size(); ++i) {
      const double x = origin.x() + u(rng);
      if (i % 3 == 0) scan[i] = Vec3(x, u(rng), -1.5);               // ground
      else if (i % 3 == 1) scan[i] = Vec3(x, 8.0, h(rng));            // left wall
      else scan[i] = Vec3(x, -8.0, h(rng));                           // right wall
    }
    map->insert(scan);
    map->removeFar(origin);
    max_voxels = std::max(max_voxels, map->numVoxels());
    max_points = std::max(max_points, map->numPoints());
    ASSERT_LE(map->numPoints(), map->numVoxels() * 10u);
    if (s == 5000) voxels_at_half = map->numVoxels();
  }
  EXPECT_LE(static_cast<double>(max_voxels), bound);
  // Steady state: after the first 200 m the map no longer grows (±10 %).
  EXPECT_LT(static_cast<double>(max_voxels), 1.1 * static_cast<double>(voxels_at_half));
  EXPECT_LE(max_points, max_voxels * 10u);
  // And the last scan's surroundings are still mapped (removal only drops what is far).
  std::size_t near_end = 0;
  for (const auto& p : map->points()) near_end += (p - Vec3(9999.0, 0, 0)).norm() < 60.0;
  EXPECT_GT(near_end, 5000u);
  std::cout << "10000 scans: at most " << max_voxels << " voxels (ball bound " << bound
            << "), " << max_points << " points; " << voxels_at_half << " voxels at scan 5000\n";
}

TEST(VoxelMap, ConfigValidation) {
  lvi::VoxelMapConfig c;
  c.voxel_size = 0.0;
  EXPECT_FALSE(lvi::VoxelMap::create(c).ok());
  c = {};
  c.min_point_distance = c.voxel_size;
  EXPECT_FALSE(c.validate().ok());
  c = {};
  c.neighbour_layers = -1;
  EXPECT_FALSE(c.validate().ok());
  c = {};
  c.max_points_per_voxel = 256;  // the entry's count field holds 1..255
  EXPECT_FALSE(c.validate().ok());
  EXPECT_TRUE(lvi::VoxelMapConfig{}.validate().ok());
}

}  // namespace
