// Fault injection (issue #10) through the LviSlam facade (inline, no back end) on a cheap recording
// of the simulator's `parking` (15 s, VLP-16 rings with 450 columns, IMU 200 Hz; a 96 px camera
// for the camera case only). The recorded stream is corrupted in a window and replayed. Each case
// checks: no crash, every output finite, the health sequence it should give, the recovery time
// (fault end → first LiDAR update with health ok) and the position error after recovery.
//
// Error after recovery (docs/reliability.md): the estimate is anchored to the ground truth at
// its first sweep (T_align = T_gt(t₀) · T_est(t₀)⁻¹, exact up to the initial attitude error; no
// fitting, so drift during the fault counts), and the error is the largest |p(T_align·T_est) −
// p_gt| over the sweeps from recovery to the end. After a kidnapping, no frame can be recovered
// without a map: the anchor is the first sweep after the reset, so it measures tracking again.
// Each case prints one row of the table of docs/reliability.md.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/lvi_slam.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

using lvi::Health;
using lvi::sim::SimEvent;

constexpr double kDuration = 15.0;   // [s] of `parking` (rest 0–2 s, then ~4 m/s; a corner at ~10 s)
constexpr double kFaultStart = 6.0;  // [s] after the first event, unless the case says otherwise

struct Event {
  SimEvent::Type type = SimEvent::Type::kImu;
  double time = 0.0;  // [s] simulator order key (reported stamp; offsets are 0 in `parking`)
  lvi::ImuSample imu;
  lvi::PointCloud cloud;
  lvi::GrayImage image;
};

struct Recording {
  std::shared_ptr<lvi::sim::Scenario> scenario;
  std::vector<Event> events;
  double t0 = 0.0;  // stamp of the first event
};

Recording record(bool camera) {
  Recording r;
  lvi::sim::ScenarioOptions opt;
  opt.duration = kDuration;
  if (camera) {
    opt.camera_width = 96;
    opt.camera_rate_hz = 10.0;
  }
  auto scenario = lvi::sim::makeScenario("parking", opt);
  EXPECT_TRUE(scenario.ok()) << scenario.status();
  r.scenario = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  r.scenario->sensors.enable_camera = camera;
  r.scenario->sensors.lidar.columns = 450;  // 0.8° azimuth: cheap, still enough structure
  auto sim = lvi::sim::Simulator::create(r.scenario);
  EXPECT_TRUE(sim.ok()) << sim.status();
  SimEvent ev;
  while (sim->next(&ev)) {
    Event e;
    e.type = ev.type;
    e.time = ev.time;
    if (ev.type == SimEvent::Type::kImu) e.imu = ev.imu;
    else if (ev.type == SimEvent::Type::kLidar) e.cloud = ev.cloud;
    else e.image = ev.image;
    r.events.push_back(std::move(e));
  }
  EXPECT_TRUE(sim->status().ok()) << sim->status();
  r.t0 = r.events.empty() ? 0.0 : r.events.front().time;
  return r;
}

const Recording& recording(bool camera) {
  static const Recording plain = record(false);
  if (!camera) return plain;
  static const Recording with_camera = record(true);
  return with_camera;
}

struct Fault {
  std::string name;
  double start = kFaultStart;  // [s] from the first event
  double window = 0.0;         // [s] length of the faulty window
  std::function<std::vector<Event>(const std::vector<Event>&, double t_from, double t_to)> apply;
  // Expected health: every one of `must_see` appears; kLost appears iff `lost`.
  std::vector<Health> must_see;
  bool lost = false;
  double max_recovery_s = 1.0;  // bound on fault end → first update with health ok
  double max_error_m = 0.5;     // bound on the error after recovery
  bool camera = false;
  // After the fault: true time = stamp − shift_after (clock jump, kidnapping); the reported
  // stamps are report_shift ahead of the original ones (clock jump).
  double shift_after = 0.0;
  double report_shift = 0.0;
  bool reanchor_after = false;  // kidnapping: anchor the error at the first sweep after the reset
  double min_refusals = 0;      // input the facade must refuse or count (invalid/late/rejected)
};

struct Outcome {
  bool all_finite = true;
  std::vector<Health> health;  // consecutive duplicates collapsed
  double recovery_s = std::numeric_limits<double>::infinity();
  double error_after_m = 0.0;
  std::size_t frames_after = 0;
  std::size_t refusals = 0;
  lvi::SlamCounters counters;
  double max_nees = 0.0, min_ratio = 1.0;  // divergence statistics outside the fault
};

lvi::LviSlamConfig configFor(const lvi::sim::Scenario& s, bool camera) {
  lvi::LviSlamConfig c;
  c.lio.T_imu_lidar = s.sensors.T_imu_lidar;
  c.lio.imu.gravity_world = s.sensors.imu.gravity_world;
  c.sync.lidar_time_offset = s.sensors.imu.time_offset - s.sensors.lidar_time_offset;
  c.threaded = false;
  c.enable_backend = false;  // the front end's faults; the back end has its own tests
  // A 5 s blackout must read "degraded", not "lost" (the default lost_after is 5 s).
  c.health.lost_after = 6.0;
  if (camera) {
    c.enable_vision = true;
    c.lio.vision.camera = s.sensors.camera;
    c.lio.vision.T_imu_cam = s.sensors.T_imu_cam;
    c.lio.vision.time_offset = s.sensors.camera_time_offset;
    c.sync.camera_time_offset = s.sensors.imu.time_offset - s.sensors.camera_time_offset;
  }
  return c;
}

Outcome replay(const Fault& fault) {
  const Recording& rec = recording(fault.camera);
  const double t_from = rec.t0 + fault.start, t_to = t_from + fault.window;
  const std::vector<Event> events = fault.apply(rec.events, t_from, t_to);
  Outcome o;
  auto slam = lvi::LviSlam::create(configFor(*rec.scenario, fault.camera));
  EXPECT_TRUE(slam.ok()) << slam.status();
  if (!slam.ok()) return o;
  struct Sample {
    double stamp;
    lvi::SE3d T;
    bool updated;
  };
  std::vector<Sample> frames;
  double reset_stamp = -std::numeric_limits<double>::infinity();
  Health last = Health::kInitialising;
  lvi::LviSlamCallbacks cb;
  cb.on_state = [&](const lvi::SlamState& s) {
    if (!s.T_world_imu.isFinite() || !s.v_world.allFinite() || !s.pose_covariance.allFinite()) o.all_finite = false;
    if (o.health.empty() || o.health.back() != s.health) o.health.push_back(s.health);
    last = s.health;
  };
  cb.on_frame = [&](const lvi::FrameInfo& f) {
    if (!f.T_world_imu.isFinite() || !f.pose_covariance.allFinite()) o.all_finite = false;
    if (f.diverged) {
      reset_stamp = f.stamp;
      o.recovery_s = std::numeric_limits<double>::infinity();
    }
    // Recovery: the first LiDAR update after the fault's end (reported time) with health ok.
    // (After a divergence reset: the first such update after the reset.)
    if (f.stamp > t_to + fault.report_shift && f.stamp > reset_stamp && f.updated && last == Health::kOk &&
        !std::isfinite(o.recovery_s))
      o.recovery_s = f.stamp - fault.report_shift - t_to;
    if (f.stamp < t_from || f.stamp > t_to + fault.report_shift + 1.0) {
      o.max_nees = std::max(o.max_nees, f.innovation_nees);
      o.min_ratio = std::min(o.min_ratio, f.match_ratio);
    }
    frames.push_back({f.stamp, f.T_world_imu, f.updated});
    if (std::getenv("LVI_FAULT_DEBUG") && f.stamp > t_from - 0.3 && f.stamp < t_to + 2.0)
      std::printf("  t %.2f upd %d nees %.1f ratio %.2f div %d\n", f.stamp, f.updated, f.innovation_nees, f.match_ratio, f.diverged);
  };
  (*slam)->setCallbacks(cb);
  for (const auto& e : events) {
    lvi::Status st;
    if (e.type == SimEvent::Type::kImu) st = (*slam)->addImu(e.imu);
    else if (e.type == SimEvent::Type::kLidar) st = (*slam)->addLidar(e.cloud);
    else st = (*slam)->addImage(e.image);
    if (!st.ok()) ++o.refusals;
  }
  EXPECT_TRUE((*slam)->flush().ok());
  o.counters = (*slam)->counters();
  const auto& c = o.counters;
  o.refusals = std::max(o.refusals, c.imu.invalid + c.imu.late + c.imu.rejected + c.lidar.invalid + c.lidar.late +
                                        c.lidar.rejected + c.image.invalid + c.image.late + c.image.rejected);
  // Error after recovery, anchored at the first sweep (or the first sweep after a reset).
  const auto& sc = *rec.scenario;
  auto truth = [&](double stamp) {
    const double shift = stamp > t_from ? fault.shift_after : 0.0;
    return sc.T_world_imu(stamp - shift - sc.sensors.imu.time_offset);
  };
  std::optional<lvi::SE3d> T_align;
  for (const auto& f : frames) {
    if (fault.reanchor_after && f.stamp <= reset_stamp) continue;
    if (!T_align) T_align = truth(f.stamp) * f.T.inverse();
    if (!std::isfinite(o.recovery_s) || f.stamp - fault.report_shift < t_to + o.recovery_s - 1e-9) continue;
    ++o.frames_after;
    const double e = ((*T_align * f.T).translation() - truth(f.stamp).translation()).norm();
    o.error_after_m = std::max(o.error_after_m, e);
  }
  return o;
}

bool inWindow(const Event& e, double from, double to) { return e.time >= from && e.time < to; }

template <typename Pred>
std::vector<Event> dropIf(const std::vector<Event>& in, Pred pred) {
  std::vector<Event> out;
  out.reserve(in.size());
  for (const auto& e : in)
    if (!pred(e)) out.push_back(e);
  return out;
}

std::vector<Fault> faults() {
  using T = SimEvent::Type;
  std::vector<Fault> f;
  f.push_back({"none", kFaultStart, 0.0, [](const auto& in, double, double) { return in; }, {Health::kOk}});
  for (double w : {1.0, 3.0, 5.0}) {
    Fault b{"lidar blackout " + std::to_string(static_cast<int>(w)) + " s", kFaultStart, w,
            [](const auto& in, double a, double b) {
              return dropIf(in, [&](const Event& e) { return e.type == T::kLidar && inWindow(e, a, b); });
            },
            {Health::kOk, Health::kDegraded}};
    b.max_error_m = w < 4.0 ? 0.5 : 1.0;
    f.push_back(b);
  }
  {
    Fault cam{"camera blackout 3 s", kFaultStart, 3.0, [](const auto& in, double a, double b) {
                return dropIf(in, [&](const Event& e) { return e.type == T::kCamera && inWindow(e, a, b); });
              }, {Health::kOk}};
    cam.camera = true;
    f.push_back(cam);
  }
  {
    Fault d{"imu dropout 0.3 s", kFaultStart, 0.3, [](const auto& in, double a, double b) {
              return dropIf(in, [&](const Event& e) { return e.type == T::kImu && inWindow(e, a, b); });
            }, {Health::kOk}};
    d.min_refusals = 1;  // the sweeps over the gap are refused (state bridged)
    f.push_back(d);
  }
  {
    Fault d{"duplicated stamps 2 s", kFaultStart, 2.0, [](const auto& in, double a, double b) {
              std::vector<Event> out;
              for (const auto& e : in) {
                out.push_back(e);
                if (inWindow(e, a, b)) out.push_back(e);
              }
              return out;
            }, {Health::kOk}};
    d.min_refusals = 1;
    f.push_back(d);
  }
  {
    // IMU pairs swapped (5 ms: inside the reorder window) and every 5th sweep held back 0.3 s
    // (beyond it: late, dropped and counted).
    Fault d{"out-of-order stamps 2 s", kFaultStart, 2.0, [](const auto& in, double a, double b) {
              std::vector<Event> out = in;
              for (std::size_t i = 0; i + 1 < out.size(); ++i)
                if (out[i].type == T::kImu && out[i + 1].type == T::kImu && inWindow(out[i], a, b) && i % 4 == 0)
                  std::swap(out[i], out[i + 1]);
              std::vector<Event> held, res;
              int k = 0;
              for (auto& e : out) {
                while (!held.empty() && held.front().time + 0.3 <= e.time) {
                  res.push_back(held.front());
                  held.erase(held.begin());
                }
                if (e.type == T::kLidar && inWindow(e, a, b) && (k++ % 5) == 0) held.push_back(e);
                else res.push_back(e);
              }
              for (auto& e : held) res.push_back(e);
              return res;
            }, {Health::kOk}};
    d.min_refusals = 1;
    f.push_back(d);
  }
  {
    Fault d{"clock jump +0.5 s", kFaultStart, 0.0, [](const auto& in, double a, double) {
              std::vector<Event> out = in;
              for (auto& e : out) {
                if (e.time < a) continue;
                e.time += 0.5;
                if (e.type == T::kImu) e.imu.stamp += 0.5;
                else if (e.type == T::kLidar) e.cloud.stamp += 0.5;
              }
              return out;
            }, {Health::kOk}};
    d.shift_after = 0.5;
    d.report_shift = 0.5;
    d.min_refusals = 1;  // the sweep over the jump sees an IMU gap
    d.max_error_m = 1.5;  // 0.5 s bridged at constant velocity
    f.push_back(d);
  }
  f.push_back({"bias jump acc 0.3 m/s2 gyro 0.01 rad/s", kFaultStart, 0.0,
               [](const auto& in, double a, double) {
                 std::vector<Event> out = in;
                 for (auto& e : out)
                   if (e.type == T::kImu && e.time >= a) {
                     e.imu.acc_imu.x() += 0.3;
                     e.imu.gyro_imu.z() += 0.01;
                   }
                 return out;
               },
               {Health::kOk}});
  {
    // Gyro clipped at ±0.5 rad/s, accelerometer at ±10 m/s², through the first corner (yaw rate
    // up to ~0.8 rad/s).
    Fault d{"saturated imu 2 s", 9.0, 2.0, [](const auto& in, double a, double b) {
              std::vector<Event> out = in;
              for (auto& e : out)
                if (e.type == T::kImu && inWindow(e, a, b)) {
                  e.imu.gyro_imu = e.imu.gyro_imu.cwiseMax(-0.5).cwiseMin(0.5);
                  e.imu.acc_imu = e.imu.acc_imu.cwiseMax(-10.0).cwiseMin(10.0);
                }
              return out;
            }, {Health::kOk, Health::kLost}};
    // Measured: the LIO loses the corner (12 m off), the divergence detector catches it ~2 s after
    // the window and resets; the error is then measured from the reset (as for a kidnapping).
    d.lost = true;
    d.reanchor_after = true;
    d.max_recovery_s = 4.0;
    d.max_error_m = 1.5;
    f.push_back(d);
  }
  f.push_back({"30% NaN/Inf points 2 s", kFaultStart, 2.0,
               [](const auto& in, double a, double b) {
                 std::vector<Event> out = in;
                 for (auto& e : out) {
                   if (e.type != T::kLidar || !inWindow(e, a, b)) continue;
                   for (std::size_t k = 0; k < e.cloud.points.size(); ++k) {
                     if (k % 10 < 2) e.cloud.points[k].p.x() = std::numeric_limits<float>::quiet_NaN();
                     else if (k % 10 == 2) e.cloud.points[k].p.z() = std::numeric_limits<float>::infinity();
                   }
                 }
                 return out;
               },
               {Health::kOk}});
  {
    Fault d{"empty scans 2 s", kFaultStart, 2.0, [](const auto& in, double a, double b) {
              std::vector<Event> out = in;
              for (auto& e : out)
                if (e.type == T::kLidar && inWindow(e, a, b)) e.cloud.points.clear();
              return out;
            }, {Health::kOk, Health::kDegraded}};
    d.min_refusals = 10;
    f.push_back(d);
  }
  f.push_back({"10x scans 1 s", kFaultStart, 1.0,
               [](const auto& in, double a, double b) {
                 std::vector<Event> out = in;
                 for (auto& e : out) {
                   if (e.type != T::kLidar || !inWindow(e, a, b)) continue;
                   const auto pts = e.cloud.points;
                   for (int r = 1; r < 10; ++r) e.cloud.points.insert(e.cloud.points.end(), pts.begin(), pts.end());
                 }
                 return out;
               },
               {Health::kOk}});
  {
    // Kidnapped: from 6 s the data come from 4 s further along the lap (~16 m away) with
    // continuous stamps. The divergence detector must reset the front end.
    Fault d{"kidnapped robot (16 m)", kFaultStart, 0.0, [](const auto& in, double a, double) {
              std::vector<Event> out;
              for (const auto& e : in) {
                if (e.time >= a && e.time < a + 4.0) continue;
                Event x = e;
                if (e.time >= a + 4.0) {
                  x.time -= 4.0;
                  if (x.type == T::kImu) x.imu.stamp -= 4.0;
                  else if (x.type == T::kLidar) x.cloud.stamp -= 4.0;
                }
                out.push_back(std::move(x));
              }
              return out;
            }, {Health::kOk, Health::kLost}};
    d.lost = true;
    d.shift_after = -4.0;
    d.reanchor_after = true;
    d.max_recovery_s = 2.0;
    d.max_error_m = 1.5;  // the new front end starts moving with a zero-velocity prior
    f.push_back(d);
  }
  return f;
}

const char* healthChar(Health h) {
  switch (h) {
    case Health::kInitialising: return "init";
    case Health::kOk: return "ok";
    case Health::kDegraded: return "degraded";
    case Health::kLost: return "lost";
  }
  return "?";
}

class FaultInjection : public ::testing::TestWithParam<std::size_t> {};

TEST_P(FaultInjection, NoCrashNoNanHealthAndRecovery) {
  const Fault fault = faults()[GetParam()];
  ASSERT_GT(recording(fault.camera).events.size(), 1000u);
  const Outcome o = replay(fault);
  std::string seq;
  for (Health h : o.health) seq += std::string(seq.empty() ? "" : " → ") + healthChar(h);
  const auto& c = o.counters;
  std::printf("| %s | %s | %.2f | %.3f | %zu | %zu |\n", fault.name.c_str(), seq.c_str(), o.recovery_s,
              o.error_after_m, o.refusals, c.divergences);
  std::printf("  (divergence statistics outside the fault: max NEES %.1f, min match ratio %.2f)\n", o.max_nees,
              o.min_ratio);
  EXPECT_TRUE(o.all_finite) << fault.name;
  ASSERT_FALSE(o.health.empty());
  EXPECT_EQ(o.health.front(), Health::kInitialising);
  EXPECT_EQ(o.health.back(), Health::kOk) << fault.name << ": " << seq;
  for (Health h : fault.must_see)
    EXPECT_NE(std::find(o.health.begin(), o.health.end(), h), o.health.end())
        << fault.name << ": " << healthChar(h) << " never reported (" << seq << ")";
  const bool saw_lost = std::find(o.health.begin(), o.health.end(), Health::kLost) != o.health.end();
  EXPECT_EQ(saw_lost, fault.lost) << fault.name << ": " << seq;
  EXPECT_EQ(c.divergences > 0, fault.lost) << fault.name << ": divergence resets " << c.divergences;
  EXPECT_LE(o.recovery_s, fault.max_recovery_s) << fault.name;
  EXPECT_GE(o.frames_after, 10u) << fault.name << ": the odometry must carry on after the fault";
  EXPECT_LT(o.error_after_m, fault.max_error_m) << fault.name;
  EXPECT_GE(static_cast<double>(o.refusals), fault.min_refusals) << fault.name << " left no trace in the counters";
  if (fault.name == "none") {
    EXPECT_EQ(o.refusals, 0u);
  }
}

INSTANTIATE_TEST_SUITE_P(Parking, FaultInjection, ::testing::Range<std::size_t>(0, faults().size()),
                         [](const ::testing::TestParamInfo<std::size_t>& info) {
                           std::string n = faults()[info.param].name;
                           for (char& ch : n)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return n;
                         });

}  // namespace

#include "../slam/slam_test_util.hpp"

namespace {

// No false divergence on a clean run at the default (full) sensor settings.
TEST(Divergence, NoResetOnACleanDefaultRun) {
  const auto& data = lvi_slam_test::simData(12.0);
  auto config = lvi_slam_test::makeConfig(*data.scenario, lvi::OdometryMode::kLio, false);
  auto slam = lvi::LviSlam::create(config);
  ASSERT_TRUE(slam.ok());
  double max_nees = 0.0, min_ratio = 1.0;
  lvi::LviSlamCallbacks cb;
  cb.on_frame = [&](const lvi::FrameInfo& f) {
    max_nees = std::max(max_nees, f.innovation_nees);
    min_ratio = std::min(min_ratio, f.match_ratio);
  };
  (*slam)->setCallbacks(cb);
  lvi_slam_test::feed(slam->get(), data);
  ASSERT_TRUE((*slam)->flush().ok());
  std::printf("clean default run: max NEES %.1f, min match ratio %.2f, ATE %.4f m\n", max_nees, min_ratio,
              lvi_slam_test::ateRmse(*data.scenario, (*slam)->trajectory()));
  EXPECT_EQ((*slam)->counters().divergences, 0u);
}

}  // namespace
