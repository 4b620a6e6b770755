// LviSlam's threading: the worker (back end + loop detection) against the inline mode, readers on
// other threads while the caller feeds, callbacks' threads, and shutdown while the worker is busy.
// Built separately under ThreadSanitizer (label `threads`).
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/loop/distance_detector.hpp"
#include "slam_test_util.hpp"

namespace {

using lvi_slam_test::simData;

constexpr double kDuration = 8.0;  // [s] of `parking`

// Loop settings that make the worker busy on a short run: recent keyframes are allowed as loop
// partners, so the distance detector proposes neighbours and the verifier registers them.
lvi::LviSlamConfig loopConfig(bool threaded) {
  const auto& data = simData(kDuration);
  auto c = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, threaded);
  c.loop.query.exclude_recent_keyframes = 5;
  c.loop.query.exclude_recent_seconds = 2.0;
  c.loop.query.max_candidates = 2;
  c.loop.min_keyframe_gap = 5;
  return c;
}

std::unique_ptr<lvi::loop::LoopDetector> distanceDetector() {
  auto d = lvi::loop::DistanceLoopDetector::create({});
  EXPECT_TRUE(d.ok());
  return std::make_unique<lvi::loop::DistanceLoopDetector>(std::move(*d));
}

// A detector whose query blocks until `gate` opens (at most ~5 min): the worker is provably busy
// with the first keyframe while the caller feeds the rest. Counts the keyframes it was given.
class GatedDetector final : public lvi::loop::LoopDetector {
 public:
  GatedDetector(std::atomic<bool>* gate, std::atomic<int>* added) : gate_(gate), added_(added) {}
  std::string name() const override { return "gated"; }
  lvi::Status addKeyframe(const lvi::loop::LoopKeyframe&) override {
    ++*added_;
    return lvi::Status::Ok();
  }
  lvi::Expected<std::vector<lvi::loop::LoopCandidate>> query(const lvi::loop::LoopKeyframe&,
                                                             const lvi::loop::LoopQueryOptions&) const override {
    for (int i = 0; i < 300000 && !gate_->load(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    return std::vector<lvi::loop::LoopCandidate>{};
  }
  std::size_t size() const override { return static_cast<std::size_t>(added_->load()); }
  void clear() override {}
  lvi::Status save(std::vector<std::uint8_t>* blob) const override {
    blob->clear();
    return lvi::Status::Ok();
  }
  lvi::Status load(const std::vector<std::uint8_t>&) override { return lvi::Status::Ok(); }

 private:
  std::atomic<bool>* gate_;
  std::atomic<int>* added_;
};

struct RunOut {
  std::vector<lvi::io::StampedPose> traj;
  std::vector<lvi::KeyframeInfo> kfs;
  lvi::SlamCounters counters;
};

RunOut run(bool threaded) {
  const auto& data = simData(kDuration);
  auto slam = lvi::LviSlam::create(loopConfig(threaded), distanceDetector());
  EXPECT_TRUE(slam.ok()) << slam.status();
  lvi_slam_test::feed(slam->get(), data);
  EXPECT_TRUE((*slam)->flush().ok());
  return {(*slam)->trajectory(), (*slam)->keyframes(), (*slam)->counters()};
}

TEST(LviSlamThreads, ThreadedMatchesInline) {
  const RunOut inline_run = run(false);
  const RunOut threaded_run = run(true);
  ASSERT_GT(inline_run.traj.size(), 60u);
  EXPECT_GT(inline_run.counters.loops_proposed, 0u);  // the worker had real work
  EXPECT_EQ(inline_run.counters.loops_accepted, threaded_run.counters.loops_accepted);
  EXPECT_EQ(inline_run.counters.backend_runs, threaded_run.counters.backend_runs);
  // Stated tolerance: 1e-9 m / 1e-9 rad. The back end never feeds back into the front end and
  // processes keyframes in order, so after flush() the two are expected to agree exactly.
  const auto [dt, dr] = lvi_slam_test::maxDifference(inline_run.traj, threaded_run.traj);
  std::printf("threaded vs inline: max %.3g m, %.3g rad; bit-identical %d; loops %zu/%zu, backend runs %zu\n",
              dt, dr, lvi_slam_test::bitIdentical(inline_run.traj, threaded_run.traj) ? 1 : 0,
              inline_run.counters.loops_accepted, inline_run.counters.loops_proposed,
              inline_run.counters.backend_runs);
  EXPECT_LE(dt, 1e-9);
  EXPECT_LE(dr, 1e-9);
  ASSERT_EQ(inline_run.kfs.size(), threaded_run.kfs.size());
}

TEST(LviSlamThreads, OutputsAreReadableFromOtherThreadsAndCallbacksRunOnTheDocumentedThreads) {
  const auto& data = simData(kDuration);
  const auto caller = std::this_thread::get_id();
  std::atomic<int> on_caller{0}, off_caller_state{0}, loop_events{0}, loop_on_caller{0};
  lvi::LviSlamCallbacks cb;
  cb.on_frame = [&](const lvi::FrameInfo&) {
    if (std::this_thread::get_id() == caller) ++on_caller;
  };
  cb.on_state = [&](const lvi::SlamState&) {
    if (std::this_thread::get_id() != caller) ++off_caller_state;
  };
  cb.on_loop = [&](const lvi::LoopEvent&) {
    ++loop_events;
    if (std::this_thread::get_id() == caller) ++loop_on_caller;
  };
  auto slam = lvi::LviSlam::create(loopConfig(true), distanceDetector(), cb);
  ASSERT_TRUE(slam.ok());
  lvi::LviSlam* s = slam->get();
  std::atomic<bool> done{false};
  std::atomic<std::size_t> reads{0};
  std::thread reader([&] {
    while (!done.load()) {
      const auto st = s->currentState();
      EXPECT_TRUE(st.T_world_imu.isFinite());
      const auto traj = s->trajectory();
      const auto kfs = s->keyframes();
      const auto c = s->counters();
      EXPECT_LE(kfs.size(), c.keyframes + 1);  // read at different instants
      if (reads % 16 == 0) {
        auto map = s->globalMap(1.0);
        EXPECT_TRUE(map.ok());
      }
      ++reads;
      std::this_thread::yield();
    }
  });
  lvi_slam_test::feed(s, data);
  ASSERT_TRUE(s->flush().ok());
  done = true;
  reader.join();
  EXPECT_GT(reads.load(), 0u);
  EXPECT_EQ(static_cast<std::size_t>(on_caller.load()), s->counters().sweeps);
  EXPECT_EQ(off_caller_state.load(), 0);
  EXPECT_GT(loop_events.load(), 0);
  EXPECT_EQ(loop_on_caller.load(), 0);  // worker thread
}

TEST(LviSlamThreads, ShutdownWhileTheWorkerIsBusyDoesNotHang) {
  const auto& data = simData(kDuration);
  for (int variant = 0; variant < 3; ++variant) {
    std::atomic<bool> gate{false};
    std::atomic<int> added{0};
    auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, true);
    auto slam = lvi::LviSlam::create(config, std::make_unique<GatedDetector>(&gate, &added));
    ASSERT_TRUE(slam.ok());
    lvi_slam_test::feed(slam->get(), data);  // the worker is blocked in the first query
    const auto c = (*slam)->counters();
    ASSERT_GT(c.keyframes, 3u);
    EXPECT_EQ(added.load(), 0);
    // Opens the gate a little after shutdown has started waiting.
    std::thread opener([&gate] {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      gate = true;
    });
    const auto t0 = std::chrono::steady_clock::now();
    if (variant == 0) {
      (*slam)->shutdown(/*discard_pending=*/true);  // finishes the keyframe in progress only
      EXPECT_EQ(added.load(), 1);
      (*slam)->shutdown();  // idempotent
    } else if (variant == 1) {
      (*slam)->shutdown(/*discard_pending=*/false);  // finishes every queued keyframe
      EXPECT_EQ(added.load(), static_cast<int>(c.keyframes));
    } else {
      slam.value().reset();  // destructor while busy
      EXPECT_EQ(added.load(), 1);
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    opener.join();
    std::printf("shutdown variant %d: %.3f s, %d of %zu keyframes reached the detector\n", variant, s,
                added.load(), c.keyframes);
    if (variant < 2) {
      EXPECT_EQ((*slam)->addImu(data.events.back().imu).code(), lvi::StatusCode::kFailedPrecondition);
      EXPECT_EQ((*slam)->flush().code(), lvi::StatusCode::kFailedPrecondition);
      EXPECT_EQ((*slam)->trajectory().size(), c.sweeps);  // outputs stay readable
      EXPECT_TRUE((*slam)->currentState().T_world_imu.isFinite());
      EXPECT_EQ((*slam)->keyframes().size(), c.keyframes);
    }
  }
}

}  // namespace
