// LviSlam map save/load and relocalisation: a first run's keyframes and Scan Context database are
// saved; a second run that starts elsewhere on the same lap loads them and must end up expressed
// in the first run's frame.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>

#include <gtest/gtest.h>

#include "lvi/io/map_file.hpp"
#include "lvi/loop/scan_context_detector.hpp"
#include "slam_test_util.hpp"

namespace {

using lvi_slam_test::simData;

std::unique_ptr<lvi::loop::LoopDetector> scanContext() {
  auto d = lvi::loop::ScanContextDetector::create({});
  EXPECT_TRUE(d.ok()) << d.status();
  return std::make_unique<lvi::loop::ScanContextDetector>(std::move(*d));
}

std::filesystem::path tempPath(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("lvi_slam_test_" + std::to_string(::getpid()) + "_" + name);
}

TEST(LviSlamMap, SaveWritesTheKeyframesAndLoadRelocalisesASecondRun) {
  const auto& first = simData(8.0);
  auto config = lvi_slam_test::makeConfig(*first.scenario, lvi::OdometryMode::kLio, false);
  // The saved map has ~16 keyframes: detectors exclude the most recent database entries, so keep
  // the exclusion below that (the facade shifts ids and stamps past the saved ones).
  config.loop.query.exclude_recent_keyframes = 5;
  config.loop.query.exclude_recent_seconds = 5.0;
  config.loop.min_keyframe_gap = 5;
  const auto path = tempPath("map.lvimap");
  std::vector<lvi::KeyframeInfo> saved_kfs;
  lvi::SE3d T_gt_origin;  // the first run's world = the IMU at its first sweep's end
  {
    auto slam = lvi::LviSlam::create(config, scanContext());
    ASSERT_TRUE(slam.ok()) << slam.status();
    lvi_slam_test::feed(slam->get(), first);
    ASSERT_TRUE((*slam)->flush().ok());
    ASSERT_TRUE((*slam)->saveMap(path).ok());
    saved_kfs = (*slam)->keyframes();
    const auto traj = (*slam)->trajectory();
    ASSERT_FALSE(traj.empty());
    T_gt_origin = lvi_slam_test::groundTruth(*first.scenario, traj).front() * traj.front().T_world_body.inverse();
  }
  auto contents = lvi::io::readMapFile(path);
  ASSERT_TRUE(contents.ok()) << contents.status();
  ASSERT_EQ(contents->keyframes.size(), saved_kfs.size());
  EXPECT_EQ(contents->loop_detector_name, "scancontext");
  EXPECT_FALSE(contents->loop_database.empty());
  for (std::size_t i = 0; i < saved_kfs.size(); ++i) {
    EXPECT_EQ(contents->keyframes[i].id, saved_kfs[i].id);
    EXPECT_LT((contents->keyframes[i].T_world_imu.translation() - saved_kfs[i].T_world_imu.translation()).norm(), 1e-12);
    EXPECT_GT(contents->keyframes[i].points_imu.size(), 100u);
  }

  // Second run: starts 3 s later along the same path (its own odom frame is elsewhere), during
  // the acceleration ramp (its odometry comes out short: docs/facade.md "Relocalisation").
  const auto& second = simData(5.0, 3.0);
  std::map<lvi::KeyframeId, double> saved_stamp;
  for (const auto& k : saved_kfs) saved_stamp[k.id] = k.stamp;
  struct SecondRun {
    bool relocalised = false;
    lvi::SlamCounters counters;
    double max_loop_error = 0.0;  // accepted loops to saved keyframes vs the ground-truth relative pose
    double worst_last = 0.0;      // trajectory, last 20 %, in the map frame
    double kf_max = 0.0, kf_rms = 0.0;  // this run's keyframes in the map frame
    std::size_t kfs = 0;
  };
  auto runSecond = [&](bool trust) {
    SecondRun r;
    std::map<lvi::KeyframeId, double> run_stamp;
    lvi::LviSlamCallbacks cbs;
    cbs.on_keyframe = [&](const lvi::KeyframeInfo& k) { run_stamp[k.id] = k.stamp; };
    cbs.on_loop = [&](const lvi::LoopEvent& ev) {
      if (!saved_stamp.count(ev.match_id) || !run_stamp.count(ev.query_id)) return;
      const lvi::SE3d gm = first.scenario->T_world_imu(saved_stamp[ev.match_id] - first.scenario->sensors.imu.time_offset);
      const lvi::SE3d gq = second.scenario->T_world_imu(run_stamp[ev.query_id] - second.scenario->sensors.imu.time_offset);
      const lvi::SE3d e = (gm.inverse() * gq).inverse() * ev.T_match_query_imu;
      if (ev.accepted) r.max_loop_error = std::max(r.max_loop_error, e.translation().norm());
    };
    auto c2 = config;
    c2.loop.trust_saved_map = trust;
    auto slam = lvi::LviSlam::create(c2, scanContext(), cbs);
    EXPECT_TRUE(slam.ok());
    if (!slam.ok()) return r;
    EXPECT_TRUE((*slam)->loadMap(path).ok());
    EXPECT_EQ((*slam)->keyframes().size(), saved_kfs.size());
    lvi_slam_test::feed(slam->get(), second);
    EXPECT_TRUE((*slam)->flush().ok());
    EXPECT_EQ((*slam)->loadMap(path).code(), lvi::StatusCode::kFailedPrecondition);  // only before input
    r.relocalised = (*slam)->currentState().relocalised;
    r.counters = (*slam)->counters();
    // In the saved map's frame: the ground truth re-expressed in the first run's world, without
    // any alignment.
    const auto traj = (*slam)->trajectory();
    const auto gt = lvi_slam_test::groundTruth(*second.scenario, traj);
    for (std::size_t i = traj.size() * 4 / 5; i < traj.size(); ++i) {
      const lvi::SE3d gt_map = T_gt_origin.inverse() * gt[i];
      r.worst_last = std::max(r.worst_last, (gt_map.translation() - traj[i].T_world_body.translation()).norm());
    }
    double sq = 0.0;
    for (const auto& k : (*slam)->keyframes()) {
      if (k.loaded) continue;
      const lvi::SE3d gt_map =
          T_gt_origin.inverse() * second.scenario->T_world_imu(k.stamp - second.scenario->sensors.imu.time_offset);
      const double e = (gt_map.translation() - k.T_world_imu.translation()).norm();
      r.kf_max = std::max(r.kf_max, e);
      sq += e * e;
      ++r.kfs;
    }
    r.kf_rms = r.kfs ? std::sqrt(sq / static_cast<double>(r.kfs)) : 0.0;
    std::printf("second run (trust_saved_map %d): %zu proposed, %zu accepted, relocalised %d; %zu keyframes "
                "vs ground truth in the map frame: max %.3f m, rms %.3f m; trajectory last 20 %%: worst "
                "%.3f m; loops: worst %.3f m\n",
                trust ? 1 : 0, r.counters.loops_proposed, r.counters.loops_accepted, r.relocalised ? 1 : 0,
                r.kfs, r.kf_max, r.kf_rms, r.worst_last, r.max_loop_error);
    return r;
  };
  // Kernel on the loops to the saved map (the behaviour before loop.trust_saved_map): printed only.
  const SecondRun robust = runSecond(false);
  const SecondRun r = runSecond(true);
  ASSERT_TRUE(r.relocalised);
  EXPECT_EQ(r.counters.relocalisations, 1u);
  EXPECT_GT(r.counters.loops_accepted, 10u);
  EXPECT_LT(r.max_loop_error, 0.15);  // measured 0.078 m: the constraints are right (docs/facade.md)
  // The saved map is itself up to ~0.4 m off the ground truth (the first run's drift), which is
  // in these errors. Before trust_saved_map: 3.5-4.1 m (the graph followed the short odometry).
  EXPECT_LT(r.kf_max, 0.7);       // measured 0.484 m (rms 0.328 m); with the kernel: 3.462 m
  // Measured 1.077 m (the sweeps after the last keyframe follow the short odometry); with the
  // kernel: 4.074 m.
  EXPECT_LT(r.worst_last, 1.5);
  EXPECT_LT(r.kf_max, robust.kf_max);
  RecordProperty("relocalised_keyframe_max_error_m", std::to_string(r.kf_max));
  std::filesystem::remove(path);
}

TEST(LviSlamMap, LoadRefusesMissingAndCorruptFiles) {
  lvi::LviSlamConfig config;
  auto slam = lvi::LviSlam::create(config, scanContext());
  ASSERT_TRUE(slam.ok());
  EXPECT_FALSE((*slam)->loadMap(tempPath("does_not_exist.lvimap")).ok());
  const auto path = tempPath("garbage.lvimap");
  {
    std::FILE* f = std::fopen(path.c_str(), "wb");
    ASSERT_NE(f, nullptr);
    std::fputs("not a map file at all", f);
    std::fclose(f);
  }
  EXPECT_FALSE((*slam)->loadMap(path).ok());
  std::filesystem::remove(path);
  EXPECT_TRUE((*slam)->keyframes().empty());
}

}  // namespace
