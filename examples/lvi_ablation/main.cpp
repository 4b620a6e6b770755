// lvi_ablation: the shape of the paper's Table I on a simulator scenario. Every mode runs the
// same simulated sequence (same scenario, seed and duration); the table gives ms per frame
// (median, front end on the caller's thread), ATE RMSE after SE(3) alignment and the relative
// translational error (KITTI devkit method on segments of 1/10..8/10 of the path; 100..800 m
// when the path is longer than 800 m). Modes this build cannot run print "n/a (reason)".
// The camera modes (VIO-only, LVI, full) use the simulator's camera (intrinsics, distortion,
// T_imu_cam, time offset) at --camera-width px and --camera-rate Hz; the table also gives the
// wall time of every input call per frame (camera updates included) and the camera updates the
// filter took.
//
//   lvi_ablation [--scenario parking] [--duration 20] [--seed 1] [--config FILE.yaml]
//                [--camera-width 320] [--camera-rate 10] [--modes all|lio,vio,lvi,full,loop,lio_be,lio_loop]
//                [--markdown FILE] [--quiet]
//
// Exit status: 0 success, 1 a mode failed to run, 2 bad arguments.
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"
#include "lvi/vision/visual_update.hpp"
#include "lvi_example/engine.hpp"
#include "lvi_example/run_config.hpp"
#include "lvi_example/summary.hpp"

namespace ex = lvi::example;

namespace {

struct Mode {
  std::string key;  // --modes name
  std::string name;
  bool paper;          // one of Table I's rows (else a supplementary row)
  bool needs_vision;
  bool lidar = true;   // false: VIO-only (sweeps give the visual points' depth, no LiDAR update)
  bool imu = true;
  bool backend = false;
  bool loop = false;
};

struct Row {
  std::string name;
  std::optional<ex::RunSummary> summary;
  std::string reason;  // why n/a
  ex::ImageStats images;
  bool vision = false;
};

struct Args {
  std::string scenario = "parking";
  double duration = 20.0;
  unsigned long long seed = 1;
  std::string config;
  std::string markdown;
  std::string loop_detector = "scancontext";
  int camera_width = 320;    // [px] simulator camera (0: the scenario's)
  double camera_rate = 10.0; // [Hz] (0: the scenario's)
  std::string modes = "all";
  bool quiet = false;
};

struct ModeResult {
  ex::RunSummary summary;
  ex::ImageStats images;
};

lvi::Expected<ModeResult> runMode(const Args& a, const ex::RunConfig& base, const Mode& m) {
  lvi::sim::ScenarioOptions opt;
  opt.seed = a.seed;
  opt.duration = a.duration;
  opt.lidar = base.lidar_model;
  opt.camera_width = a.camera_width;
  opt.camera_rate_hz = a.camera_rate;
  auto scenario = lvi::sim::makeScenario(a.scenario, opt);
  if (!scenario) return scenario.status();
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  shared->sensors.enable_camera = m.needs_vision;  // rendering only where a mode uses images
  auto sim = lvi::sim::Simulator::create(shared);
  if (!sim) return sim.status();

  ex::EngineOptions o;
  o.config = base;
  o.config.modules.imu = m.imu;
  o.config.modules.lidar = m.lidar;
  o.config.modules.vision = m.needs_vision;
  o.config.lio.visual_update = m.needs_vision;
  o.config.lio.lidar_update = m.lidar;
  if (m.needs_vision) {
    lvi::vision::VisualUpdateConfig& v = o.config.lio.vision;
    if (!base.has_camera_intrinsics) v.camera = shared->sensors.camera;
    v.T_imu_cam = base.has_T_imu_cam ? base.T_imu_cam : shared->sensors.T_imu_cam;
    if (!base.has_camera_time_offset)
      v.time_offset = shared->sensors.camera_time_offset - shared->sensors.imu.time_offset;
    LVI_RETURN_IF_ERROR(v.validate().withContext("camera"));
  }
  o.config.modules.backend = m.backend;
  o.config.modules.loop_closure = m.loop;
  o.config.lio.mode = m.imu ? lvi::OdometryMode::kLio : lvi::OdometryMode::kLidarOnly;
  if (!base.has_T_imu_lidar) o.config.lio.T_imu_lidar = shared->sensors.T_imu_lidar;
  o.config.lio.imu.gravity_world = shared->sensors.imu.gravity_world;
  o.loop_detector = a.loop_detector;
  o.threaded = false;  // deterministic: the same numbers on every run
  auto engine = ex::haveSlamEngine() ? ex::makeSlamEngine(o) : ex::makeLioEngine(o);
  if (!engine) return engine.status();

  ex::GroundTruthTrack gt;
  lvi::sim::SimEvent ev;
  std::size_t sweeps = 0;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      gt.add(ev.truth.t_true + shared->sensors.imu.time_offset, ev.truth.T_world_imu);
      if (m.imu) (*engine)->addImu(ev.imu);
    } else if (ev.type == lvi::sim::SimEvent::Type::kCamera) {
      (*engine)->addImage(ev.image);
    } else if (ev.type == lvi::sim::SimEvent::Type::kLidar) {
      (*engine)->addLidar(ev.cloud);
      if (!a.quiet && ++sweeps % 20 == 0) {
        std::fprintf(stderr, "\r%-34s %5.1f%%", m.name.c_str(), 100.0 * sim->progress());
        std::fflush(stderr);
      }
    }
  }
  if (!a.quiet) std::fprintf(stderr, "\r%-34s done  \n", m.name.c_str());
  if (!sim->status().ok()) return sim->status();
  LVI_RETURN_IF_ERROR((*engine)->finish());
  ex::RunRecord rec;
  rec.est = (*engine)->trajectory();
  rec.ms = (*engine)->frameMs();
  for (const auto& p : rec.est) rec.gt.push_back(gt.at(p.stamp));
  ModeResult r;
  r.summary = ex::summarize(rec, a.scenario, (*engine)->mode());
  r.summary.input_ms_per_frame = rec.est.empty() ? 0.0 : (*engine)->inputMs() / static_cast<double>(rec.est.size());
  r.images = (*engine)->images();
  return r;
}

std::string cell(const std::optional<double>& v, const char* fmt) {
  if (!v) return "n/a (no ground truth)";
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, *v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"lvi_ablation: the paper's Table I (LIO-only, VIO-only, LVI without back end, full,\n"
               "full with loop closure) on a simulator scenario, as a Markdown table.",
               "lvi_ablation"};
  app.add_option("--scenario", a.scenario, "simulator scenario")->capture_default_str();
  app.add_option("--duration", a.duration, "simulated seconds (0: the whole scenario)")->capture_default_str();
  app.add_option("--seed", a.seed, "simulator seed")->capture_default_str();
  app.add_option("--config", a.config, "YAML run configuration (module switches are set per mode)");
  app.add_option("--loop-detector", a.loop_detector, "scancontext | distance | lcnet")->capture_default_str();
  app.add_option("--camera-width", a.camera_width, "simulator camera width [px] (0: the scenario's)")->capture_default_str();
  app.add_option("--camera-rate", a.camera_rate, "simulator camera rate [Hz] (0: the scenario's)")->capture_default_str();
  app.add_option("--modes", a.modes, "all, or a comma list of lio vio lvi full loop lio_be lio_loop")->capture_default_str();
  app.add_option("--markdown", a.markdown, "also write the table to this file");
  app.add_flag("--quiet", a.quiet, "no progress");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::printf("%s", app.help().c_str());
    return 0;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "lvi_ablation: %s\n\n%s", e.what(), app.help().c_str());
    return 2;
  }
  ex::RunConfig base;
  if (!a.config.empty()) {
    auto c = ex::loadRunConfigFile(a.config);
    if (!c) {
      std::fprintf(stderr, "lvi_ablation: %s\n", c.status().toString().c_str());
      return 2;
    }
    base = std::move(*c);
  }

  if (a.camera_width != 0 && a.camera_width < 16) {
    std::fprintf(stderr, "lvi_ablation: --camera-width must be 0 or >= 16 px\n");
    return 2;
  }
  const bool slam = ex::haveSlamEngine();
  //                 key         name                             paper  vision lidar  imu   backend loop
  const std::vector<Mode> all_modes = {
      {"lio", "LIO-only", true, false, true, true, false, false},
      {"vio", "VIO-only", true, true, false, true, false, false},
      {"lvi", "LVI without back end", true, true, true, true, false, false},
      {"full", "full (LVI + back end)", true, true, true, true, true, false},
      {"loop", "full with loop closure", true, true, true, true, true, true},
      {"lio_be", "LIO + back end", false, false, true, true, true, false},
      {"lio_loop", "LIO + back end + loop closure", false, false, true, true, true, true},
  };
  std::vector<Mode> modes;
  if (a.modes == "all") {
    modes = all_modes;
  } else {
    std::stringstream ss(a.modes);
    std::string k;
    while (std::getline(ss, k, ',')) {
      auto it = std::find_if(all_modes.begin(), all_modes.end(), [&](const Mode& m) { return m.key == k; });
      if (it == all_modes.end()) {
        std::fprintf(stderr, "lvi_ablation: --modes: unknown mode '%s' (lio vio lvi full loop lio_be lio_loop)\n", k.c_str());
        return 2;
      }
      modes.push_back(*it);
    }
  }
  std::vector<Row> rows;
  int failures = 0;
  for (const Mode& m : modes) {
    Row r;
    r.name = m.name;
    if (m.backend && !slam) {
      r.reason = "n/a (built without lvi::slam: no back end)";
    } else if (m.loop && !ex::haveLoopDetector()) {
      r.reason = "n/a (built without lvi::loop: no loop detector)";
    } else {
      auto s = runMode(a, base, m);
      if (s) {
        r.summary = std::move(s->summary);
        r.images = s->images;
        r.vision = m.needs_vision;
      } else {
        r.reason = "n/a (failed: " + s.status().toString() + ")";
        ++failures;
      }
    }
    rows.push_back(std::move(r));
  }

  std::ostringstream md;
  char head[256];
  char cam[96] = "scenario's camera";
  if (a.camera_width > 0 || a.camera_rate > 0)
    std::snprintf(cam, sizeof(cam), "camera %s px at %s Hz", a.camera_width > 0 ? std::to_string(a.camera_width).c_str() : "scenario",
                  a.camera_rate > 0 ? std::to_string(static_cast<int>(a.camera_rate)).c_str() : "scenario");
  std::snprintf(head, sizeof(head), "Ablation on `%s` (seed %llu, %s, %s), back end inline (deterministic).\n\n",
                a.scenario.c_str(), a.seed, a.duration > 0 ? (std::to_string(a.duration) + " s").c_str() : "whole scenario", cam);
  md << head;
  md << "| mode | ms per frame (median, sweep) | ms per frame (all input, mean) | ATE RMSE [m] | rel. translational error [%] | camera updates |\n";
  md << "|---|---|---|---|---|---|\n";
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& r = rows[i];
    const std::string name = modes[i].paper ? r.name : r.name + " (not in Table I)";
    if (!r.summary) {
      md << "| " << name << " | " << r.reason << " | " << r.reason << " | " << r.reason << " | " << r.reason << " | |\n";
      continue;
    }
    char ms[32], in[32], upd[64] = "-";
    std::snprintf(ms, sizeof(ms), "%.2f", r.summary->ms_median);
    std::snprintf(in, sizeof(in), "%.2f", r.summary->input_ms_per_frame);
    if (r.vision) std::snprintf(upd, sizeof(upd), "%zu of %zu images", r.images.updated, r.images.received);
    md << "| " << name << " | " << ms << " | " << in << " | " << cell(r.summary->ate_rmse_m, "%.4f") << " | "
       << cell(r.summary->rel_t_percent, "%.3f") << " | " << upd << " |\n";
  }
  for (const Row& r : rows)
    if (r.summary) {
      char buf[256];
      std::snprintf(buf, sizeof(buf), "\nPath %.1f m over %zu frames; relative error on segments %.1f-%.1f m.\n",
                    r.summary->gt_length_m, r.summary->frames, r.summary->segment_min_m, r.summary->segment_max_m);
      md << buf;
      break;
    }
  std::printf("%s", md.str().c_str());
  if (!a.markdown.empty()) {
    std::ofstream f(a.markdown);
    f << md.str();
    if (!f) {
      std::fprintf(stderr, "lvi_ablation: cannot write %s\n", a.markdown.c_str());
      return 1;
    }
  }
  return failures > 0 ? 1 : 0;
}
