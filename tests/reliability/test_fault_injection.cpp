// Fault injection (issue #10) on the simulator's `parking` scenario, against LioOdometry: a
// recorded sensor stream is corrupted in a window (LiDAR blackout, IMU dropout, duplicated and
// out-of-order stamps, a clock jump, an accelerometer bias jump, NaN/Inf points, empty scans, 10x
// scans) and replayed. For each case: no crash, every pose finite, the fault is visible in the
// counters (the health report), the odometry updates again after the fault, and the error after
// recovery stays bounded. The numbers printed here are the table of docs/reliability.md.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/eval/ate.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

using lvi::sim::SimEvent;

constexpr double kDuration = 16.0;   // [s] of the scenario
constexpr double kFaultStart = 6.0;  // [s] after the first event

struct Recording {
  std::shared_ptr<lvi::sim::Scenario> scenario;
  std::vector<SimEvent> events;
  double t0 = 0.0;  // stamp of the first event
};

const Recording& recording() {
  static const Recording rec = [] {
    Recording r;
    lvi::sim::ScenarioOptions opt;
    opt.duration = kDuration;
    auto scenario = lvi::sim::makeScenario("parking", opt);
    EXPECT_TRUE(scenario.ok()) << scenario.status();
    r.scenario = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
    r.scenario->sensors.enable_camera = false;
    auto sim = lvi::sim::Simulator::create(r.scenario);
    EXPECT_TRUE(sim.ok()) << sim.status();
    SimEvent ev;
    while (sim->next(&ev)) {
      if (ev.type == SimEvent::Type::kImu || ev.type == SimEvent::Type::kLidar) r.events.push_back(ev);
    }
    r.t0 = r.events.empty() ? 0.0 : r.events.front().time;
    return r;
  }();
  return rec;
}

struct Fault {
  std::string name;
  double window = 0.0;  // [s] length of the faulty window from kFaultStart
  // Rewrites the stream; `t_rel` of an event is its stamp minus the first stamp.
  std::function<std::vector<SimEvent>(const std::vector<SimEvent>&, double t0)> apply;
  double max_error_after_m = 0.5;  // bound on the RMSE after recovery [m]
  double clock_shift = 0.0;        // [s] added to the stamps from kFaultStart (clock jump)
};

struct Outcome {
  std::size_t frames = 0, refused = 0, frames_after = 0;
  lvi::LioCounters counters;
  bool all_finite = true;
  double recovery_s = std::numeric_limits<double>::infinity();  // fault end → first update
  double rmse_before_m = 0.0, rmse_after_m = 0.0, max_after_m = 0.0;
};

Outcome replay(const std::vector<SimEvent>& events, const Fault& fault) {
  const Recording& rec = recording();
  lvi::LioConfig config;
  config.T_imu_lidar = rec.scenario->sensors.T_imu_lidar;
  config.imu.gravity_world = rec.scenario->sensors.imu.gravity_world;
  auto odo = lvi::LioOdometry::create(config);
  EXPECT_TRUE(odo.ok()) << odo.status();
  Outcome o;
  const double fault_end = rec.t0 + kFaultStart + fault.window;
  std::vector<lvi::SE3d> est_before, gt_before, est_after, gt_after;
  for (const auto& ev : events) {
    if (ev.type == SimEvent::Type::kImu) {
      (void)odo->addImu(ev.imu);  // refusals are counted in counters()
      continue;
    }
    auto f = odo->addLidar(ev.cloud);
    if (!f.ok()) {
      ++o.refused;
      continue;
    }
    ++o.frames;
    if (!f->T_world_imu.isFinite() || !f->pose_covariance.allFinite()) o.all_finite = false;
    // The ground truth at the true time of the sweep end (the clock-jump case reports shifted
    // stamps: the truth is looked up with the event's own, unshifted, time).
    const double shift = ev.time - rec.t0 >= kFaultStart ? fault.clock_shift : 0.0;
    const double t_true = f->stamp_end - shift - rec.scenario->sensors.lidar_time_offset;
    const lvi::SE3d gt = rec.scenario->T_world_imu(t_true);
    if (ev.time < rec.t0 + kFaultStart) {
      est_before.push_back(f->T_world_imu);
      gt_before.push_back(gt);
    } else if (ev.time > fault_end) {
      ++o.frames_after;
      if (f->updated && !std::isfinite(o.recovery_s)) o.recovery_s = ev.time - fault_end;
      est_after.push_back(f->T_world_imu);
      gt_after.push_back(gt);
    }
  }
  o.counters = odo->counters();
  // Align with the frames before the fault only, so that drift during the fault counts.
  auto before = lvi::eval::computeAte(gt_before, est_before, lvi::eval::Alignment::kSE3);
  EXPECT_TRUE(before.ok()) << before.status();
  if (before.ok() && !est_after.empty()) {
    o.rmse_before_m = before->translation_m.rmse;
    double sum2 = 0.0;
    for (std::size_t i = 0; i < est_after.size(); ++i) {
      const double e = (before->alignment.apply(est_after[i]).translation() - gt_after[i].translation()).norm();
      sum2 += e * e;
      o.max_after_m = std::max(o.max_after_m, e);
    }
    o.rmse_after_m = std::sqrt(sum2 / static_cast<double>(est_after.size()));
  }
  return o;
}

bool inWindow(const SimEvent& e, double t0, double window) {
  const double t = e.time - t0;
  return t >= kFaultStart && t < kFaultStart + window;
}

std::vector<SimEvent> lidarBlackout(const std::vector<SimEvent>& in, double t0, double window) {
  std::vector<SimEvent> out;
  for (const auto& e : in) {
    if (e.type == SimEvent::Type::kLidar && inWindow(e, t0, window)) continue;
    out.push_back(e);
  }
  return out;
}

std::vector<Fault> faults() {
  std::vector<Fault> f;
  f.push_back({"none", 0.0, [](const auto& in, double) { return in; }, 0.2});
  for (double w : {1.0, 3.0, 5.0}) {
    f.push_back({"lidar blackout " + std::to_string(static_cast<int>(w)) + " s", w,
                 [w](const auto& in, double t0) { return lidarBlackout(in, t0, w); }, w < 4.0 ? 0.5 : 1.5});
  }
  f.push_back({"imu dropout 0.3 s", 0.3, [](const auto& in, double t0) {
                 std::vector<SimEvent> out;
                 for (const auto& e : in) {
                   if (e.type == SimEvent::Type::kImu && inWindow(e, t0, 0.3)) continue;
                   out.push_back(e);
                 }
                 return out;
               }, 0.5});
  f.push_back({"imu + lidar duplicated", 2.0, [](const auto& in, double t0) {
                 std::vector<SimEvent> out;
                 for (const auto& e : in) {
                   out.push_back(e);
                   if (inWindow(e, t0, 2.0)) out.push_back(e);
                 }
                 return out;
               }, 0.5});
  f.push_back({"imu out of order", 2.0, [](const auto& in, double t0) {
                 std::vector<SimEvent> out = in;
                 for (std::size_t i = 0; i + 2 < out.size(); ++i) {
                   // swap every other pair of consecutive IMU samples in the window
                   if (out[i].type == SimEvent::Type::kImu && out[i + 1].type == SimEvent::Type::kImu &&
                       inWindow(out[i], t0, 2.0) && i % 4 == 0) {
                     std::swap(out[i], out[i + 1]);
                   }
                 }
                 return out;
               }, 0.5});
  f.push_back({"clock jump +0.5 s", 0.0, [](const auto& in, double t0) {
                 std::vector<SimEvent> out = in;
                 for (auto& e : out) {
                   if (e.time - t0 < kFaultStart) continue;
                   if (e.type == SimEvent::Type::kImu) e.imu.stamp += 0.5; else e.cloud.stamp += 0.5;
                 }
                 return out;
               }, 1.5, 0.5});
  f.push_back({"acc bias jump 0.3 m/s2", 0.0, [](const auto& in, double t0) {
                 std::vector<SimEvent> out = in;
                 for (auto& e : out) {
                   if (e.type == SimEvent::Type::kImu && e.time - t0 >= kFaultStart) e.imu.acc_imu.x() += 0.3;
                 }
                 return out;
               }, 0.5});
  f.push_back({"30% NaN/Inf points", 2.0, [](const auto& in, double t0) {
                 std::vector<SimEvent> out = in;
                 for (auto& e : out) {
                   if (e.type != SimEvent::Type::kLidar || !inWindow(e, t0, 2.0)) continue;
                   for (std::size_t k = 0; k < e.cloud.points.size(); ++k) {
                     if (k % 10 < 2) e.cloud.points[k].p.x() = std::numeric_limits<float>::quiet_NaN();
                     else if (k % 10 == 2) e.cloud.points[k].p.z() = std::numeric_limits<float>::infinity();
                   }
                 }
                 return out;
               }, 0.5});
  f.push_back({"empty scans 2 s", 2.0, [](const auto& in, double t0) {
                 std::vector<SimEvent> out = in;
                 for (auto& e : out) {
                   if (e.type == SimEvent::Type::kLidar && inWindow(e, t0, 2.0)) e.cloud.points.clear();
                 }
                 return out;
               }, 0.5});
  f.push_back({"10x scans 1 s", 1.0, [](const auto& in, double t0) {
                 std::vector<SimEvent> out = in;
                 for (auto& e : out) {
                   if (e.type != SimEvent::Type::kLidar || !inWindow(e, t0, 1.0)) continue;
                   const auto pts = e.cloud.points;
                   for (int r = 1; r < 10; ++r) e.cloud.points.insert(e.cloud.points.end(), pts.begin(), pts.end());
                 }
                 return out;
               }, 0.5});
  return f;
}

class FaultInjection : public ::testing::TestWithParam<std::size_t> {};

TEST_P(FaultInjection, NoCrashNoNanRecovers) {
  const Fault fault = faults()[GetParam()];
  const Recording& rec = recording();
  ASSERT_GT(rec.events.size(), 1000u);
  const Outcome o = replay(fault.apply(rec.events, rec.t0), fault);
  const auto& c = o.counters;
  std::printf("| %-24s | %5zu | %4zu | %4zu %4zu %4zu %4zu | %6.2f | %6.3f | %6.3f | %6.3f |\n", fault.name.c_str(),
              o.frames, o.refused, c.imu_rejected, c.sweeps_rejected, c.imu_gaps, c.updates_skipped, o.recovery_s,
              o.rmse_before_m, o.rmse_after_m, o.max_after_m);
  EXPECT_TRUE(o.all_finite) << fault.name;
  EXPECT_GT(o.frames_after, 20u) << fault.name << ": the odometry must carry on after the fault";
  EXPECT_LE(o.recovery_s, 1.0) << fault.name << ": no update within 1 s of the fault's end";
  EXPECT_LT(o.rmse_after_m, fault.max_error_after_m) << fault.name;
  // The health report: faults that corrupt input are counted, a clean run counts nothing.
  const std::size_t flagged = c.imu_rejected + c.sweeps_rejected + c.imu_gaps + o.refused;
  if (fault.name == "none") {
    EXPECT_EQ(flagged, 0u);
  } else if (fault.name.rfind("imu", 0) == 0 || fault.name.rfind("empty", 0) == 0 ||
             fault.name.rfind("clock", 0) == 0) {
    EXPECT_GT(flagged, 0u) << fault.name << " left no trace in the counters";
  }
}

INSTANTIATE_TEST_SUITE_P(Parking, FaultInjection, ::testing::Range<std::size_t>(0, faults().size()),
                         [](const ::testing::TestParamInfo<std::size_t>& info) {
                           std::string n = faults()[info.param].name;
                           for (char& ch : n) if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

}  // namespace
