// Resource bounds of the facade (issue #10): keyframes.max_clouds_in_memory caps the keyframe
// clouds held in memory; poses and the trajectory are unaffected (no detector: the clouds feed
// only the outputs), and the outputs hold exactly the newest clouds. max_graph_keyframes caps the
// pose graph's active keyframes (counts after every keyframe; loops to frozen keyframes).
#include <cstdio>
#include <filesystem>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/io/map_file.hpp"
#include "lvi/loop/scan_context_detector.hpp"
#include "slam_test_util.hpp"

namespace {

constexpr double kDuration = 8.0;       // [s] of `parking`
constexpr double kLongDuration = 20.0;  // [s] of `parking` (stream-mode bounds)

struct GraphCounts {
  std::size_t poses = 0, factors = 0, frozen = 0;
};

struct SlamRun {
  std::vector<GraphCounts> graph_after_kf;  // counters() graph_* at each on_keyframe
  std::vector<std::size_t> points_after_kf;  // counters().keyframe_cloud_points_in_memory per keyframe
  std::vector<std::size_t> clouds_after_kf;
  std::vector<lvi::io::StampedPose> traj;
  lvi::SlamCounters counters;
  std::vector<lvi::KeyframeInfo> kfs;
  std::size_t map_points = 0;  // globalMap(0)
  std::unique_ptr<lvi::LviSlam> slam;
};

std::unique_ptr<lvi::loop::LoopDetector> scanContext() {
  auto d = lvi::loop::ScanContextDetector::create({});
  EXPECT_TRUE(d.ok()) << d.status();
  return std::make_unique<lvi::loop::ScanContextDetector>(std::move(*d));
}

SlamRun runWithCap(std::size_t max_clouds, std::size_t max_graph = 0, bool loops = false) {
  const auto& data = lvi_slam_test::simData(kDuration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, false);
  config.keyframes.max_clouds_in_memory = max_clouds;
  config.max_graph_keyframes = max_graph;
  if (loops) {  // as test_slam_map's first run: loops to keyframes >= 5 back
    config.loop.query.exclude_recent_keyframes = 5;
    config.loop.query.exclude_recent_seconds = 2.0;
    config.loop.min_keyframe_gap = 5;
  }
  SlamRun r;
  auto slam = lvi::LviSlam::create(config, loops ? scanContext() : nullptr);
  EXPECT_TRUE(slam.ok()) << slam.status();
  lvi::LviSlam* s = slam->get();
  lvi::LviSlamCallbacks cb;
  cb.on_keyframe = [&r, s](const lvi::KeyframeInfo&) {
    const auto c = s->counters();
    r.points_after_kf.push_back(c.keyframe_cloud_points_in_memory);
    r.clouds_after_kf.push_back(c.keyframe_clouds_in_memory);
    r.graph_after_kf.push_back({c.graph_poses, c.graph_factors, c.keyframes_frozen});
  };
  s->setCallbacks(cb);
  lvi_slam_test::feed(s, data);
  EXPECT_TRUE(s->flush().ok());
  r.traj = s->trajectory();
  r.counters = s->counters();
  r.kfs = s->keyframes();
  auto map = s->globalMap(0.0);
  EXPECT_TRUE(map.ok());
  r.map_points = map ? map->size() : 0;
  r.slam = std::move(*slam);
  return r;
}

}  // namespace

TEST(LviSlamMemory, KeyframeCloudsStayUnderTheBoundOnALongerRun) {
  constexpr std::size_t kCap = 3;
  const SlamRun all = runWithCap(0);  // no bound: every keyframe's cloud stays
  const SlamRun capped = runWithCap(kCap);
  const std::size_t n = all.points_after_kf.size();
  ASSERT_GT(n, 2 * kCap) << "the run must be longer than the bound";
  ASSERT_EQ(capped.points_after_kf.size(), n);
  // Per-keyframe cloud sizes from the unbounded run (points in memory grow by each new cloud).
  std::vector<std::size_t> size(n);
  for (std::size_t k = 0; k < n; ++k) size[k] = all.points_after_kf[k] - (k ? all.points_after_kf[k - 1] : 0);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_GT(size[k], 0u);
    // Capped: exactly the newest min(k+1, cap) clouds are in memory after keyframe k.
    std::size_t expect = 0;
    for (std::size_t j = (k + 1 > kCap ? k + 1 - kCap : 0); j <= k; ++j) expect += size[j];
    EXPECT_EQ(capped.points_after_kf[k], expect) << "keyframe " << k;
    EXPECT_LE(capped.clouds_after_kf[k], kCap);
  }
  EXPECT_EQ(all.counters.keyframe_clouds_in_memory, n);
  EXPECT_EQ(all.counters.keyframe_clouds_evicted, 0u);
  EXPECT_EQ(capped.counters.keyframe_clouds_in_memory, kCap);
  EXPECT_EQ(capped.counters.keyframe_clouds_evicted, n - kCap);
  EXPECT_LT(capped.counters.keyframe_cloud_points_in_memory, all.counters.keyframe_cloud_points_in_memory);
  // Outputs: globalMap holds the clouds in memory, keyframes() says which; every pose stays.
  EXPECT_EQ(all.map_points, all.counters.keyframe_cloud_points_in_memory);
  EXPECT_EQ(capped.map_points, capped.counters.keyframe_cloud_points_in_memory);
  ASSERT_EQ(capped.kfs.size(), n);
  for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(capped.kfs[k].cloud_in_memory, k + kCap >= n) << k;
  // The clouds feed no estimate here (no detector): the trajectories are bit-identical.
  EXPECT_TRUE(lvi_slam_test::bitIdentical(all.traj, capped.traj));
  // saveMap: every keyframe's pose, points only for the clouds in memory, and it says so.
  const auto path = std::filesystem::temp_directory_path() / "lvi_test_slam_memory.lvimap";
  ASSERT_TRUE(capped.slam->saveMap(path).ok());
  auto contents = lvi::io::readMapFile(path);
  std::filesystem::remove(path);
  ASSERT_TRUE(contents.ok()) << contents.status();
  ASSERT_EQ(contents->keyframes.size(), n);
  std::size_t with_points = 0, points = 0;
  for (const auto& k : contents->keyframes) {
    with_points += k.points_imu.empty() ? 0 : 1;
    points += k.points_imu.size();
  }
  EXPECT_EQ(with_points, kCap);
  EXPECT_EQ(points, capped.counters.keyframe_cloud_points_in_memory);
  EXPECT_NE(contents->metadata.find("keyframe clouds in memory 3 of"), std::string::npos) << contents->metadata;
}

// max_graph_keyframes: after every keyframe at most `cap` active poses (+ `cap` anchors), an
// odometry chain of cap − 1 factors when no loop is in the graph, every older keyframe frozen;
// without loops the estimate is the same bit for bit (a chain needs no optimisation).
TEST(LviSlamMemory, PoseGraphStaysUnderTheBound) {
  constexpr std::size_t kCap = 4;
  const SlamRun all = runWithCap(0, 0);
  const SlamRun capped = runWithCap(0, kCap);
  const std::size_t n = capped.graph_after_kf.size();
  ASSERT_GT(n, 3 * kCap) << "the run must be longer than the bound";
  ASSERT_EQ(all.graph_after_kf.size(), n);
  // on_keyframe runs before keyframe k reaches the (inline) back end: the counts are after k − 1.
  for (std::size_t k = 1; k < n; ++k) {
    EXPECT_EQ(all.graph_after_kf[k].poses, k) << k;  // unbounded: grows by one a keyframe
    EXPECT_EQ(capped.graph_after_kf[k].poses, std::min(k, kCap)) << k;
    EXPECT_EQ(capped.graph_after_kf[k].factors, std::min(k, kCap) - 1) << k;
    EXPECT_EQ(capped.graph_after_kf[k].frozen, k > kCap ? k - kCap : 0u) << k;
  }
  EXPECT_EQ(capped.counters.graph_poses, kCap);
  EXPECT_EQ(capped.counters.graph_factors, kCap - 1);
  EXPECT_EQ(capped.counters.keyframes_frozen, n - kCap);
  EXPECT_EQ(all.counters.graph_poses, n);
  EXPECT_EQ(all.counters.keyframes_frozen, 0u);
  // Frozen keyframes keep their poses in the outputs.
  ASSERT_EQ(capped.kfs.size(), n);
  for (std::size_t k = 0; k < n; ++k)
    EXPECT_TRUE(capped.kfs[k].T_world_imu.matrix() == all.kfs[k].T_world_imu.matrix()) << k;
  EXPECT_TRUE(lvi_slam_test::bitIdentical(all.traj, capped.traj));
}

// With loops (Scan Context, loops >= 5 keyframes back) and a bound of 6 active keyframes, loops
// reach frozen keyframes: they re-add them as fixed anchors; the graph stays within 2 × cap poses
// and the run still closes loops and tracks.
TEST(LviSlamMemory, LoopsToFrozenKeyframesStayBounded) {
  constexpr std::size_t kCap = 6;
  const SlamRun r = runWithCap(0, kCap, /*loops=*/true);
  const std::size_t n = r.graph_after_kf.size();
  ASSERT_GT(n, 2 * kCap);
  for (std::size_t k = 0; k < n; ++k) EXPECT_LE(r.graph_after_kf[k].poses, 2 * kCap) << k;
  EXPECT_LE(r.counters.graph_poses, 2 * kCap);
  EXPECT_EQ(r.counters.keyframes_frozen, n - kCap);
  std::printf("bounded graph with loops: %zu keyframes, %zu loops accepted, %zu to frozen keyframes, "
              "graph %zu poses %zu factors\n",
              n, r.counters.loops_accepted, r.counters.loops_to_frozen, r.counters.graph_poses,
              r.counters.graph_factors);
  EXPECT_GT(r.counters.loops_to_frozen, 0u);
  EXPECT_EQ(r.counters.backend_failures, 0u);
  const auto& data = lvi_slam_test::simData(kDuration);
  EXPECT_LT(lvi_slam_test::ateRmse(*data.scenario, r.traj), 0.2);  // as the facade's ATE bound
}

// ---------------------------------------------------------------- output history (stream mode)

namespace {

struct StreamRun {
  std::vector<lvi::io::StampedPose> streamed_poses;
  std::vector<lvi::KeyframeInfo> streamed_kfs;
  std::vector<lvi::io::StampedPose> traj;  // trajectory() after shutdown
  std::vector<lvi::KeyframeInfo> kfs;      // keyframes() after shutdown
  lvi::SlamCounters counters;              // after shutdown
  // counters() after every processed sweep (on_frame).
  std::vector<std::size_t> frames_in_memory, records_in_memory;
  std::size_t max_sweeps_between_keyframes = 0;
};

// parking with Scan Context loops (as LoopsToFrozenKeyframesStayBounded), a bounded graph and
// bounded clouds; `stream` with the given windows, else the in-memory history.
struct HistoryOptions {
  bool stream = false, threaded = false;
  std::size_t recent_frames = 0, recent_keyframes = 0;
  bool loops = true, backend = true;
  std::size_t max_graph = 6, max_clouds = 0;  // 0: every cloud kept (loops need their clouds)
  double duration = kDuration;
};

StreamRun runHistory(const HistoryOptions& o) {
  const auto& data = lvi_slam_test::simData(o.duration);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, o.threaded);
  config.keyframes.max_clouds_in_memory = o.max_clouds;
  config.max_graph_keyframes = o.max_graph;
  const bool loops = o.loops, backend = o.backend;
  config.enable_backend = backend;
  config.loop.query.exclude_recent_keyframes = 5;
  config.loop.query.exclude_recent_seconds = 2.0;
  config.loop.min_keyframe_gap = 5;
  config.history.stream = o.stream;
  config.history.recent_frames = o.recent_frames;
  config.history.recent_keyframes = o.recent_keyframes;
  StreamRun r;
  lvi::LviSlamCallbacks cb;
  cb.on_final_pose = [&r](const lvi::io::StampedPose& p) { r.streamed_poses.push_back(p); };
  cb.on_final_keyframe = [&r](const lvi::KeyframeInfo& k) { r.streamed_kfs.push_back(k); };
  auto slam = lvi::LviSlam::create(config, loops ? scanContext() : nullptr);
  EXPECT_TRUE(slam.ok()) << slam.status();
  if (!slam.ok()) return r;
  lvi::LviSlam* s = slam->get();
  std::size_t since_kf = 0;
  cb.on_frame = [&r, &since_kf, s](const lvi::FrameInfo& f) {
    const auto c = s->counters();
    r.frames_in_memory.push_back(c.frames_in_memory);
    r.records_in_memory.push_back(c.keyframe_records_in_memory);
    since_kf = f.keyframe ? 0 : since_kf + 1;
    r.max_sweeps_between_keyframes = std::max(r.max_sweeps_between_keyframes, since_kf + 1);
  };
  s->setCallbacks(cb);
  lvi_slam_test::feed(s, data);
  EXPECT_TRUE(s->flush().ok());
  s->shutdown();
  r.traj = s->trajectory();
  r.kfs = s->keyframes();
  r.counters = s->counters();
  return r;
}

void expectSameKeyframes(const std::vector<lvi::KeyframeInfo>& a, const std::vector<lvi::KeyframeInfo>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].id, b[k].id) << k;
    EXPECT_EQ(a[k].stamp, b[k].stamp) << k;
    EXPECT_TRUE(a[k].T_odom_imu.matrix() == b[k].T_odom_imu.matrix()) << k;
    EXPECT_TRUE(a[k].T_world_imu.matrix() == b[k].T_world_imu.matrix()) << k;
  }
}

}  // namespace

// Nothing lost: the streamed records of a run (loops, frozen keyframes, anchors) are bit for bit
// the in-memory history of the same run with the history kept, inline and threaded.
TEST(LviSlamMemory, StreamedRecordsEqualTheInMemoryHistory) {
  const StreamRun kept = runHistory({});
  ASSERT_GT(kept.counters.loops_accepted, 0u) << "the run must optimise (poses change after creation)";
  ASSERT_GT(kept.counters.keyframes_frozen, 0u);
  EXPECT_EQ(kept.counters.frames_streamed, 0u);  // default: nothing streamed
  EXPECT_EQ(kept.traj.size(), kept.counters.sweeps);
  for (bool threaded : {false, true}) {
    SCOPED_TRACE(threaded ? "threaded" : "inline");
    HistoryOptions o;
    o.stream = true;
    o.threaded = threaded;
    o.recent_frames = 3;
    o.recent_keyframes = 1;
    const StreamRun st = runHistory(o);
    EXPECT_TRUE(lvi_slam_test::bitIdentical(st.streamed_poses, kept.traj));
    expectSameKeyframes(st.streamed_kfs, kept.kfs);
    EXPECT_EQ(st.counters.frames_streamed, kept.traj.size());
    EXPECT_EQ(st.counters.keyframes_streamed, kept.kfs.size());
    EXPECT_EQ(st.counters.loops_accepted, kept.counters.loops_accepted);
    // In memory after shutdown: only the recent sweep window. (Every cloud is kept here, so the
    // keyframe records that own them stay too; their bound is StreamModeHistoryStaysBounded's.)
    EXPECT_EQ(st.traj.size(), 3u);
  }
}

// The history stays bounded on a run of many more sweeps and keyframes than its windows: after
// every sweep, the sweeps in memory are at most the final window plus those of the keyframes not
// final yet (the graph's active ones and the newest), and the keyframe records at most those
// plus the final window, the clouds in memory and the keyframes the sweeps in memory refer to.
TEST(LviSlamMemory, StreamModeHistoryStaysBounded) {
  constexpr std::size_t kFrames = 4, kKfs = 2, kGraph = 3, kClouds = 2;
  for (bool backend : {true, false}) {
    SCOPED_TRACE(backend ? "back end on" : "back end off");
    HistoryOptions o;
    o.stream = true;
    o.recent_frames = kFrames;
    o.recent_keyframes = kKfs;
    o.loops = false;
    o.backend = backend;
    o.max_graph = kGraph;
    o.max_clouds = kClouds;
    o.duration = kLongDuration;
    const StreamRun st = runHistory(o);
    const std::size_t n_frames = st.counters.sweeps, n_kfs = st.counters.keyframes;
    const std::size_t active = backend ? kGraph + 1 : 1;  // max_graph_keyframes + the newest
    const std::size_t frame_bound = kFrames + active * st.max_sweeps_between_keyframes;
    const std::size_t record_bound = active + kKfs + kClouds + kFrames;
    std::printf("stream bounds: %zu sweeps, %zu keyframes, max %zu sweeps between keyframes\n", n_frames,
                n_kfs, st.max_sweeps_between_keyframes);
    // The parking start stands still for a few seconds (34 sweeps without a keyframe), which
    // makes frame_bound loose; the run is still longer than it, so the check below can fail.
    ASSERT_GT(n_frames, frame_bound) << "the run must be longer than the windows";
    ASSERT_GT(n_kfs, 2 * record_bound);
    ASSERT_EQ(st.frames_in_memory.size(), n_frames);
    for (std::size_t i = 0; i < n_frames; ++i) {
      EXPECT_LE(st.frames_in_memory[i], frame_bound) << i;
      EXPECT_LE(st.records_in_memory[i], record_bound) << i;
    }
    // After shutdown every record is final: exactly the sweep window stays.
    EXPECT_EQ(st.traj.size(), kFrames);
    EXPECT_EQ(st.counters.frames_in_memory, kFrames);
    EXPECT_EQ(st.counters.frames_streamed, n_frames);
    EXPECT_EQ(st.counters.keyframes_streamed, n_kfs);
    EXPECT_EQ(st.streamed_poses.size(), n_frames);
    for (std::size_t i = 1; i < st.streamed_poses.size(); ++i)
      EXPECT_GT(st.streamed_poses[i].stamp, st.streamed_poses[i - 1].stamp);  // in order, once each
    EXPECT_LT(lvi_slam_test::ateRmse(*lvi_slam_test::simData(kLongDuration).scenario, st.streamed_poses), 0.3);
  }
}

TEST(LviSlamMemory, StreamModeNeedsABoundedGraph) {
  auto c = lvi_slam_test::makeConfig(*lvi_slam_test::simData(kDuration).scenario, lvi::OdometryMode::kLio, false);
  ASSERT_TRUE(c.validate().ok()) << c.validate();
  c.history.stream = true;
  c.max_graph_keyframes = 0;
  EXPECT_EQ(c.validate().code(), lvi::StatusCode::kInvalidArgument);
  c.enable_backend = false;
  EXPECT_TRUE(c.validate().ok()) << c.validate();
  c.enable_backend = true;
  c.max_graph_keyframes = 10;
  EXPECT_TRUE(c.validate().ok()) << c.validate();
}
