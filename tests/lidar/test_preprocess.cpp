// Preprocessing: counted drops for NaN/empty/out-of-range input, deterministic downsampling,
// per-point times from azimuth and index, time normalisation, KITTI vertical-angle correction.
#include <cmath>
#include <random>

#include <gtest/gtest.h>
#include <tsl/robin_set.h>

#include "lvi/lidar/preprocess.hpp"
#include "lvi/lidar/voxel_map.hpp"

namespace {

lvi::LidarPoint pt(float x, float y, float z, float t = 0.0f, std::uint16_t ring = 0) {
  lvi::LidarPoint p;
  p.p = Eigen::Vector3f(x, y, z);
  p.time = t;
  p.ring = ring;
  return p;
}

std::size_t sumOfDrops(const lvi::PreprocessStats& s) {
  return s.non_finite + s.too_close + s.too_far + s.time_out_of_range + s.downsampled + s.output;
}

TEST(Preprocess, EmptyAndAllNanAreCountedNotErrors) {
  lvi::PreprocessConfig cfg;
  lvi::PointCloud in, out;
  lvi::PreprocessStats st;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out, &st).ok());
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(st.input, 0u);
  EXPECT_EQ(st.output, 0u);
  for (int i = 0; i < 100; ++i) in.push_back(pt(NAN, 1.0f, 2.0f));
  in.push_back(pt(1.0f, INFINITY, 0.0f));
  in.push_back(pt(5.0f, 0.0f, 0.0f, NAN));
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out, &st).ok());
  EXPECT_EQ(st.input, 102u);
  EXPECT_EQ(st.non_finite, 102u);
  EXPECT_EQ(st.output, 0u);
  EXPECT_TRUE(out.empty());
  EXPECT_FALSE(lvi::preprocess(in, cfg, &in, &st).ok());  // aliasing refused
}

TEST(Preprocess, RangeFiltersAndCountsAddUp) {
  lvi::PreprocessConfig cfg;
  cfg.min_range = 2.0;
  cfg.max_range = 50.0;
  cfg.voxel_size = 0.0;
  lvi::PointCloud in, out;
  in.push_back(pt(1.0f, 0.0f, 0.0f));    // blind zone
  in.push_back(pt(0.0f, 60.0f, 0.0f));   // too far
  in.push_back(pt(10.0f, 0.0f, 0.0f));   // kept
  in.push_back(pt(0.0f, 0.0f, NAN));     // non-finite
  in.push_back(pt(3.0f, 3.0f, 0.0f, 1.0f));  // time beyond max_time_offset
  lvi::PreprocessStats st;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out, &st).ok());
  EXPECT_EQ(st.too_close, 1u);
  EXPECT_EQ(st.too_far, 1u);
  EXPECT_EQ(st.non_finite, 1u);
  EXPECT_EQ(st.time_out_of_range, 1u);
  EXPECT_EQ(st.output, 1u);
  EXPECT_EQ(sumOfDrops(st), st.input);
  ASSERT_EQ(out.size(), 1u);
  EXPECT_FLOAT_EQ(out[0].p.x(), 10.0f);
  cfg.max_range = 1.0;  // below min_range
  EXPECT_FALSE(lvi::preprocess(in, cfg, &out, &st).ok());
}

TEST(Preprocess, VoxelDownsamplingIsDeterministicOnePointPerVoxel) {
  std::mt19937 rng(10);
  std::uniform_real_distribution<float> u(-20.0f, 20.0f);
  lvi::PointCloud in;
  for (int i = 0; i < 20000; ++i) in.push_back(pt(u(rng), u(rng), u(rng), 0.0f));
  lvi::PreprocessConfig cfg;
  cfg.min_range = 0.0;
  cfg.voxel_size = 1.0;
  lvi::PointCloud a, b;
  lvi::PreprocessStats st;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &a, &st).ok());
  ASSERT_TRUE(lvi::preprocess(in, cfg, &b, &st).ok());
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i].p, b[i].p);
  EXPECT_EQ(sumOfDrops(st), st.input);
  const auto key = [](const Eigen::Vector3f& p) {
    return lvi::VoxelKey{static_cast<int>(std::floor(p.x())), static_cast<int>(std::floor(p.y())),
                         static_cast<int>(std::floor(p.z()))};
  };
  tsl::robin_set<lvi::VoxelKey, lvi::VoxelKeyHash> in_keys, out_keys;
  for (const auto& p : in) if (p.p.norm() <= cfg.max_range) in_keys.insert(key(p.p));
  for (const auto& p : a) EXPECT_TRUE(out_keys.insert(key(p.p)).second) << "two points in a voxel";
  EXPECT_EQ(in_keys.size(), out_keys.size());
  // Kept points are input points, in input order (first of their voxel).
  std::size_t j = 0;
  for (const auto& p : in) if (j < a.size() && p.p == a[j].p) ++j;
  EXPECT_EQ(j, a.size());
}

TEST(Preprocess, SparseSweepFallsBackToTheFinerGridAndWorkspaceGivesSameResult) {
  // A 2 m × 2 m wall at x = 5 m, points on a 0.1 m lattice: a 0.5 m grid keeps 16 (or 25)
  // points, a 0.25 m grid 64 (or 81); with min_output_points = 50 the fallback grid is used.
  lvi::PointCloud in;
  for (int i = 0; i < 20; ++i)
    for (int j = 0; j < 20; ++j)
      in.push_back(pt(5.05f, 0.05f + 0.1f * static_cast<float>(i), 0.05f + 0.1f * static_cast<float>(j)));
  lvi::PreprocessConfig cfg;
  cfg.voxel_size = 0.5;
  lvi::PointCloud coarse, fine, with_ws;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &coarse).ok());
  cfg.min_output_points = 50;
  cfg.fallback_voxel_size = 0.25;
  lvi::PreprocessStats st;
  lvi::PreprocessWorkspace ws;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &fine, &st, &ws).ok());
  EXPECT_LT(coarse.size(), 50u);
  EXPECT_GE(fine.size(), 50u);
  EXPECT_EQ(st.output, fine.size());
  EXPECT_EQ(sumOfDrops(st), in.size());
  // Not sparse: the primary grid is kept.
  cfg.min_output_points = 10;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &with_ws, nullptr, &ws).ok());
  EXPECT_EQ(with_ws.size(), coarse.size());
  // A reused workspace gives the same points as a fresh call.
  lvi::PointCloud fresh;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &fresh).ok());
  ASSERT_EQ(fresh.size(), with_ws.size());
  for (std::size_t i = 0; i < fresh.size(); ++i) EXPECT_EQ(fresh[i].p, with_ws[i].p);
  cfg.fallback_voxel_size = -0.1;
  EXPECT_FALSE(lvi::preprocess(in, cfg, &fresh).ok());
}

TEST(Preprocess, TimesFromAzimuthForSpinningLidar) {
  // 16 rings, counter-clockwise at 10 Hz, each ring starting at its own azimuth (stagger).
  const double period = 0.1;
  lvi::PointCloud in;
  std::vector<float> truth;
  for (int col = 0; col < 1800; ++col) {
    const double t = period * col / 1800.0;
    for (int ring = 0; ring < 16; ++ring) {
      const double yaw = 2.5 + 0.001 * ring + 2 * M_PI * t / period;
      const double el = (-15.0 + 2.0 * ring) * M_PI / 180.0;
      const double r = 10.0 + ring;
      in.push_back(pt(static_cast<float>(r * std::cos(el) * std::cos(yaw)),
                      static_cast<float>(r * std::cos(el) * std::sin(yaw)),
                      static_cast<float>(r * std::sin(el)), 0.0f, static_cast<std::uint16_t>(ring)));
      truth.push_back(static_cast<float>(t));
    }
  }
  lvi::PreprocessConfig cfg;
  cfg.voxel_size = 0.0;
  cfg.time_mode = lvi::PointTimeMode::kFromAzimuth;
  cfg.scan_period = period;
  lvi::PointCloud out;
  lvi::PreprocessStats st;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out, &st).ok());
  ASSERT_EQ(out.size(), in.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < out.size(); ++i)
    worst = std::max(worst, std::abs(static_cast<double>(out[i].time - truth[i])));
  EXPECT_LT(worst, 1e-5);
  // kAuto: these points carry no times (all zero), so it synthesises the same ones...
  cfg.time_mode = lvi::PointTimeMode::kAuto;
  lvi::PointCloud out_auto;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out_auto, &st).ok());
  for (std::size_t i = 0; i < out.size(); i += 97) EXPECT_EQ(out_auto[i].time, out[i].time);
  // ...and keeps real times when there are some.
  lvi::PointCloud timed = in;
  for (std::size_t i = 0; i < timed.size(); ++i) timed[i].time = 0.5f * truth[i];
  ASSERT_TRUE(lvi::preprocess(timed, cfg, &out_auto, &st).ok());
  for (std::size_t i = 0; i < out.size(); i += 97) EXPECT_FLOAT_EQ(out_auto[i].time, 0.5f * truth[i]);
  cfg.time_mode = lvi::PointTimeMode::kFromAzimuth;
  // Clockwise spin read as counter-clockwise gives wrong times: the option matters.
  cfg.spin_direction = lvi::SpinDirection::kClockwise;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out, &st).ok());
  EXPECT_GT(std::abs(out[100].time - truth[100]), 0.01);
}

TEST(Preprocess, TimesFromIndexAndNormalisation) {
  lvi::PointCloud in;
  in.stamp = 100.0;
  for (int i = 0; i < 11; ++i) in.push_back(pt(5.0f + i, 1.0f, 0.0f, -0.05f + 0.01f * i));
  lvi::PreprocessConfig cfg;
  cfg.voxel_size = 0.0;
  lvi::PointCloud out;
  lvi::PreprocessStats st;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out, &st).ok());
  EXPECT_NEAR(out.stamp, 99.95, 1e-6);
  EXPECT_NEAR(st.time_shift, -0.05, 1e-6);
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_NEAR(out[i].time, 0.01 * i, 1e-6);
  cfg.time_mode = lvi::PointTimeMode::kFromIndex;
  cfg.scan_period = 0.1;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out, &st).ok());
  for (std::size_t i = 0; i < out.size(); ++i) EXPECT_NEAR(out[i].time, 0.01 * i, 1e-6);
  EXPECT_NEAR(out.stamp, 100.0, 1e-12);
}

TEST(Preprocess, KittiVerticalCorrectionRaisesElevation) {
  lvi::PointCloud in;
  in.push_back(pt(20.0f, 5.0f, -1.0f));
  in.push_back(pt(-3.0f, 30.0f, 2.0f));
  lvi::PreprocessConfig cfg;
  cfg.voxel_size = 0.0;
  cfg.kitti_vertical_correction = true;
  lvi::PointCloud out;
  ASSERT_TRUE(lvi::preprocess(in, cfg, &out).ok());
  ASSERT_EQ(out.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    const Eigen::Vector3d a = in[i].p.cast<double>(), b = out[i].p.cast<double>();
    const auto elev = [](const Eigen::Vector3d& p) { return std::atan2(p.z(), p.head<2>().norm()); };
    EXPECT_NEAR((elev(b) - elev(a)) * 180.0 / M_PI, 0.205, 1e-4);
    EXPECT_NEAR(b.norm(), a.norm(), 1e-4);
    EXPECT_NEAR(std::atan2(b.y(), b.x()), std::atan2(a.y(), a.x()), 1e-6);
  }
}

}  // namespace

TEST(Preprocess, DownsamplingWithReusedWorkspaceEqualsFirstOfEachVoxel) {
  // Rings revisiting voxels after others (the per-ring shortcut), clouds of changing size through
  // one workspace (table growth, generations): the output must be exactly the first input point
  // of each voxel, in input order, as a brute-force reference over every earlier point gives.
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-3.0f, 3.0f);
  std::uniform_int_distribution<int> ring(0, 300);  // some rings beyond the shortcut's table
  lvi::PreprocessWorkspace ws;
  const double voxel = 0.5;
  for (int round = 0; round < 12; ++round) {
    lvi::PointCloud in;
    const int n = round % 3 == 0 ? 5000 : 200 + 300 * round;
    for (int i = 0; i < n; ++i) {
      lvi::LidarPoint p;
      p.p = Eigen::Vector3f(u(rng), u(rng), u(rng) * 0.3f);
      p.ring = static_cast<std::uint16_t>(i % 5 == 0 ? ring(rng) : i % 7);
      in.push_back(p);
    }
    lvi::PointCloud out, out_fresh;
    lvi::voxelDownsample(in, voxel, &out, &ws);
    lvi::voxelDownsample(in, voxel, &out_fresh);  // no workspace
    std::vector<lvi::VoxelKey> keys;
    std::vector<std::size_t> expected;
    const auto key = [&](const Eigen::Vector3f& q) {
      return lvi::VoxelKey{lvi::floorToInt32(q.x() / voxel), lvi::floorToInt32(q.y() / voxel),
                           lvi::floorToInt32(q.z() / voxel)};
    };
    for (std::size_t i = 0; i < in.size(); ++i) {
      const lvi::VoxelKey k = key(in[i].p);
      bool seen = false;
      for (const auto& kk : keys) seen = seen || kk == k;
      if (!seen) {
        keys.push_back(k);
        expected.push_back(i);
      }
    }
    ASSERT_EQ(out.size(), expected.size()) << "round " << round;
    ASSERT_EQ(out_fresh.size(), expected.size());
    for (std::size_t j = 0; j < expected.size(); ++j) {
      EXPECT_EQ(out[j].p, in[expected[j]].p);
      EXPECT_EQ(out[j].ring, in[expected[j]].ring);
      EXPECT_EQ(out_fresh[j].p, in[expected[j]].p);
    }
  }
}

TEST(Preprocess, WorkspaceGivesBackTheMemoryOfAHugeSweepAfterALongRunOfSmallOnes) {
  // One 200 000-point sweep, then small ones: the voxel table and the copy keep their size for
  // kShrinkAfterSweeps - 1 small sweeps (no reallocation in a steady stream), then shrink to what
  // the small sweeps need. The output equals a fresh workspace's on every sweep.
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-30.0f, 30.0f);
  const auto sweep = [&](int n) {
    lvi::PointCloud c;
    for (int i = 0; i < n; ++i) {
      lvi::LidarPoint p;
      p.p = Eigen::Vector3f(u(rng), u(rng), 0.1f * u(rng));
      p.time = 0.1f * static_cast<float>(i) / static_cast<float>(n);
      p.ring = static_cast<std::uint16_t>(i % 16);
      c.push_back(p);
    }
    return c;
  };
  lvi::PreprocessConfig cfg;
  cfg.time_mode = lvi::PointTimeMode::kKeep;
  lvi::PreprocessWorkspace ws;
  lvi::PointCloud out, out_fresh;
  ASSERT_TRUE(lvi::preprocess(sweep(200000), cfg, &out, nullptr, &ws).ok());
  const std::size_t big_table = ws.seen.size(), big_copy = ws.work.points.capacity();
  ASSERT_GE(big_table, 400000u);
  ASSERT_GE(big_copy, 200000u);
  const std::uint32_t k = lvi::PreprocessWorkspace::kShrinkAfterSweeps;
  for (std::uint32_t i = 1; i <= k; ++i) {
    const lvi::PointCloud in = sweep(3000);
    ASSERT_TRUE(lvi::preprocess(in, cfg, &out, nullptr, &ws).ok());
    ASSERT_TRUE(lvi::preprocess(in, cfg, &out_fresh).ok());
    ASSERT_EQ(out.size(), out_fresh.size()) << "sweep " << i;
    for (std::size_t j = 0; j < out.size(); ++j) ASSERT_EQ(out[j].p, out_fresh[j].p);
    if (i < k) {
      EXPECT_EQ(ws.seen.size(), big_table) << "sweep " << i;
      EXPECT_EQ(ws.work.points.capacity(), big_copy) << "sweep " << i;
    }
  }
  EXPECT_LE(ws.seen.size(), 8192u);  // 2 × 3000 rounded up to a power of two
  EXPECT_LT(ws.work.points.capacity(), 20000u);
}
