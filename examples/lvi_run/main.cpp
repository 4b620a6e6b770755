// lvi_run: runs the system on a simulator scenario or a recorded dataset and tells how good the
// result is. Outputs (in --out): trajectory_kitti.txt, trajectory_tum.txt, groundtruth_*.txt,
// map.ply, map.pcd, trajectory.png, summary.json. docs/usage.md lists every flag.
//
//   lvi_run                                   (the embedded default: --sim parking)
//   lvi_run --sim campus --duration 60
//   lvi_run --kitti DIR [--sequence 00]       (LiDAR-only: KITTI odometry has no IMU)
//   lvi_run --kitti-raw DRIVE | --mulran SEQ | --euroc DIR
//   lvi_run --config examples/configs/vlp16.yaml --sim parking --summary-json out.json
//
// Exit status: 0 success, 1 runtime error, 2 bad arguments or configuration, 3 the requested
// mode is not available in this build (e.g. EuRoC without the visual front end).
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <CLI/CLI.hpp>

#include "lvi/io/dataset_source.hpp"
#include "lvi/io/pcd.hpp"
#include "lvi/io/ply.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/eval/umeyama.hpp"
#include "lvi/sim/simulator.hpp"
#ifdef LVI_RUN_HAVE_VIEWER
#include "lvi/viewer/viewer_html.hpp"
#endif
#include "lvi_example/engine.hpp"
#include "lvi_example/kitti_layout.hpp"
#include "lvi_example/run_config.hpp"
#include "lvi_example/summary.hpp"

namespace fs = std::filesystem;
namespace ex = lvi::example;

namespace {

constexpr int kExitOk = 0, kExitRuntime = 1, kExitUsage = 2, kExitUnavailable = 3;

struct Args {
  std::string sim, kitti, kitti_raw, mulran, euroc;
  std::string config;
  std::string sequence = "00";
  std::string out = "lvi_out";
  std::string summary_json;
  std::string lidar;
  std::string engine = "auto";  // auto | slam | lio
  std::string loop_detector = "scancontext";
  std::string lcnet_model;
  double duration = 0.0;
  unsigned long long seed = 1;
  long long max_frames = -1;
  bool lidar_only = false, no_deskew = false, no_backend = false, no_loop = false, no_vision = false;
  bool inline_backend = false;
  bool kitti_raw_distorted = false, kitti_raw_rectified = false;
  bool quiet = false, no_plot = false, no_map = false;
  std::string viewer;  // --viewer OUT.html: the self-contained web viewer page
  double map_export_voxel = 0.2;
  double voxel = -1.0, map_voxel = -1.0, sigma = -1.0;
  int iterations = -1;
  bool range_bearing = false;
};

int fail(int code, const std::string& what) {
  std::fprintf(stderr, "\nlvi_run: %s\n", what.c_str());
  return code;
}

// Progress on stderr, redrawn every 10 frames (so a redirected log stays short).
class Progress {
 public:
  Progress(bool quiet, std::size_t total) : quiet_(quiet), total_(total), t0_(ex::Clock::now()) {}
  void update(std::size_t frames, double fraction, double ms_last, bool force = false) {
    if (quiet_ || (!force && frames % 10 != 0) || frames == last_) return;
    last_ = frames;
    if (fraction < 0.0 && total_ > 0) fraction = static_cast<double>(frames) / static_cast<double>(total_);
    const double wall = ex::msSince(t0_) / 1000.0;
    if (fraction >= 0.0) {
      const int width = 40;
      const int filled = static_cast<int>(std::min(1.0, fraction) * width);
      std::fprintf(stderr, "\r[%.*s%*s] %5.1f%%  %zu frames  %6.1f ms/frame  %6.1f s", filled,
                   "########################################", width - filled, "", 100.0 * std::min(1.0, fraction),
                   frames, ms_last, wall);
    } else {
      std::fprintf(stderr, "\r%zu frames  %6.1f ms/frame  %6.1f s", frames, ms_last, wall);
    }
    std::fflush(stderr);
  }
  void done() {
    if (!quiet_) std::fprintf(stderr, "\n");
  }

 private:
  bool quiet_;
  std::size_t total_;
  std::size_t last_ = static_cast<std::size_t>(-1);
  ex::Clock::time_point t0_;
};

std::size_t countFiles(const fs::path& dir, const std::string& ext) {
  std::size_t n = 0;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return 0;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().extension() == ext) ++n;
  return n;
}

// A folder below `dir` (depth <= 3) that holds `name`, or empty.
fs::path findBelow(const fs::path& dir, const fs::path& name) {
  std::error_code ec;
  if (fs::exists(dir / name, ec)) return dir;
  for (auto it = fs::recursive_directory_iterator(dir, ec); it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (it.depth() > 3) {
      it.disable_recursion_pending();
      continue;
    }
    if (it->is_directory(ec) && fs::exists(it->path() / name, ec)) return it->path();
  }
  return {};
}

void applyFlags(const Args& a, ex::RunConfig* c) {
  if (a.voxel >= 0) c->lio.preprocess.voxel_size = a.voxel;
  if (a.map_voxel > 0) c->lio.map.voxel_size = a.map_voxel;
  if (a.sigma > 0) c->lio.scan_to_map.point_sigma = a.sigma;
  if (a.iterations > 0) c->lio.filter.max_iterations = a.iterations;
  if (a.range_bearing) c->lio.scan_to_map.range_bearing_noise = true;
  if (a.lidar_only) c->modules.imu = false;
  if (a.no_deskew) c->lio.deskew = false;
  if (a.no_backend) c->modules.backend = false;
  if (a.no_loop) c->modules.loop_closure = false;
  if (a.no_vision) c->modules.vision = false;
  if (!a.lidar.empty()) c->lidar_model = a.lidar;
  c->lio.mode = c->modules.imu ? lvi::OdometryMode::kLio : lvi::OdometryMode::kLidarOnly;
}

struct Setup {
  ex::RunConfig config;
  std::string source;
  std::vector<std::string> notes;
};

// The engine the flags ask for; `auto` is the facade where built.
lvi::Expected<std::unique_ptr<ex::Engine>> makeEngine(const Args& a, const Setup& s, std::vector<std::string>* notes) {
  ex::EngineOptions o;
  o.config = s.config;
  o.loop_detector = a.loop_detector;
  o.lcnet_model = a.lcnet_model;
  o.threaded = !a.inline_backend;
  if (a.engine == "lio" || (a.engine == "auto" && !ex::haveSlamEngine())) {
    if (a.engine == "auto") notes->push_back("lvi_run was built without lvi::slam: front end only (no back end, no loop closure)");
    return ex::makeLioEngine(o);
  }
  if (o.config.modules.vision) {
    o.config.modules.vision = false;  // no visual front end to give images to yet
    notes->push_back("vision: no visual front end in this build; images are not used");
  }
  if (o.config.modules.loop_closure && o.config.modules.backend && !ex::haveLoopDetector())
    notes->push_back("loop closure: no loop detector built (lvi::loop); the back end runs without loops");
  return ex::makeSlamEngine(o);
}

struct Outcome {
  ex::RunRecord record;
  std::vector<std::string> notes;
};

int finish(const Args& a, const Setup& setup, ex::Engine& engine, const ex::GroundTruthTrack& gt_track,
           std::vector<std::string> notes) {
  const lvi::Status fin = engine.finish();
  if (!fin.ok()) notes.push_back("finish: " + fin.toString());
  ex::RunRecord rec;
  rec.est = engine.trajectory();
  rec.ms = engine.frameMs();
  for (const auto& p : rec.est) rec.gt.push_back(gt_track.at(p.stamp));
  if (gt_track.size() > 0 && std::none_of(rec.gt.begin(), rec.gt.end(), [](const auto& g) { return g.has_value(); }))
    notes.push_back("ground truth present but no frame stamp falls within it");

  const fs::path out(a.out);
  lvi::Status st = ex::writeTrajectories(out, rec);
  if (!st.ok()) return fail(kExitRuntime, st.toString());
  ex::RunSummary sum = ex::summarize(rec, setup.source, engine.mode());
  for (auto& d : engine.details()) sum.extra.push_back(std::move(d));
  if (!setup.config.name.empty()) sum.extra.emplace_back("config", setup.config.name);

  std::vector<std::string> written = {(out / "trajectory_kitti.txt").string(), (out / "trajectory_tum.txt").string()};
  if (!a.no_map) {
    auto pts = engine.mapPoints(a.map_export_voxel);
    if (pts) {
      lvi::PointCloud cloud;
      cloud.reserve(pts->size());
      for (const auto& p : *pts) {
        lvi::LidarPoint lp;
        lp.p = p;
        cloud.push_back(lp);
      }
      lvi::io::PlyWriteOptions po;
      po.with_time = po.with_ring = false;
      lvi::io::PcdWriteOptions co;
      co.with_time = co.with_ring = false;
      st = lvi::io::writePly(out / "map.ply", cloud, po);
      if (st.ok()) st = lvi::io::writePcd(out / "map.pcd", cloud, co);
      if (!st.ok()) return fail(kExitRuntime, st.toString());
      written.push_back((out / "map.ply").string() + " and .pcd (" + std::to_string(cloud.size()) + " points)");
    } else {
      notes.push_back("map not exported: " + pts.status().toString());
    }
  }
  if (!a.viewer.empty()) {
#ifdef LVI_RUN_HAVE_VIEWER
    // Map, estimate and (aligned into the estimate's frame) ground truth in one HTML page.
    lvi::viewer::ViewerScene scene;
    scene.title = "lvi_run: " + setup.source;
    auto pts = engine.mapPoints(a.map_export_voxel);
    if (pts) scene.map_points = *pts;
    std::vector<Eigen::Vector3d> est_matched, gt_matched;
    for (std::size_t k = 0; k < rec.est.size(); ++k) {
      scene.trajectory.push_back(rec.est[k].T_world_body.translation());
      if (k < rec.gt.size() && rec.gt[k]) {
        est_matched.push_back(rec.est[k].T_world_body.translation());
        gt_matched.push_back(rec.gt[k]->translation());
      }
    }
    if (est_matched.size() >= 3) {
      auto al = lvi::eval::umeyamaAlignment(est_matched, gt_matched, /*with_scale=*/false);
      if (al.ok()) {
        for (const auto& p_gt : gt_matched) scene.ground_truth.push_back(al->R_gt_est.transpose() * (p_gt - al->t_gt_est));
      }
    }
    st = pts ? lvi::viewer::writeViewerHtml(a.viewer, scene) : pts.status();
    if (st.ok()) written.push_back(a.viewer);
    else notes.push_back("viewer page not written: " + st.toString());
#else
    notes.push_back("viewer page not written: this build has no lvi::viewer");
#endif
  }
  if (!a.no_plot) {
    ex::PlotOptions po;
    po.title = "lvi_run: " + setup.source;
    st = ex::writeTrajectoryPlot(out / "trajectory.png", rec, po);
    if (st.ok()) written.push_back((out / "trajectory.png").string());
    else notes.push_back("plot not written: " + st.toString());
  }
  for (const auto& w : written) sum.extra.emplace_back("wrote", w);
  for (auto& n : setup.notes) sum.notes.push_back(n);
  for (auto& n : notes) sum.notes.push_back(std::move(n));
  ex::printSummary(stdout, sum);
  st = ex::writeSummaryJson(out / "summary.json", sum);
  if (st.ok() && !a.summary_json.empty()) st = ex::writeSummaryJson(a.summary_json, sum);
  if (!st.ok()) return fail(kExitRuntime, st.toString());
  return kExitOk;
}

int runSim(const Args& a, Setup setup) {
  lvi::sim::ScenarioOptions opt;
  opt.seed = a.seed;
  opt.duration = a.duration;
  opt.lidar = setup.config.lidar_model;
  auto scenario = lvi::sim::makeScenario(a.sim, opt);
  if (!scenario) return fail(kExitUsage, scenario.status().toString());
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  // Images only when something can use them (rendering costs time).
  shared->sensors.enable_camera = false;
  auto sim = lvi::sim::Simulator::create(shared);
  if (!sim) return fail(kExitRuntime, sim.status().toString());
  ex::RunConfig& c = setup.config;
  if (!c.has_T_imu_lidar) c.lio.T_imu_lidar = shared->sensors.T_imu_lidar;
  c.lio.imu.gravity_world = shared->sensors.imu.gravity_world;
  setup.source = "sim " + a.sim + " (seed " + std::to_string(a.seed) + ", " + shared->sensors.lidar.name + ")";
  std::vector<std::string> notes;
  auto engine = makeEngine(a, setup, &notes);
  if (!engine) return fail(kExitUsage, engine.status().toString());
  ex::GroundTruthTrack gt;
  Progress progress(a.quiet, 0);
  lvi::sim::SimEvent ev;
  while (sim->next(&ev)) {
    if (ev.type == lvi::sim::SimEvent::Type::kImu) {
      // Ground truth at the IMU rate, on the IMU clock (the estimate's stamps).
      gt.add(ev.truth.t_true + shared->sensors.imu.time_offset, ev.truth.T_world_imu);
      if (c.modules.imu) (*engine)->addImu(ev.imu);
    } else if (ev.type == lvi::sim::SimEvent::Type::kLidar) {
      (*engine)->addLidar(ev.cloud);
      const auto& ms = (*engine)->frameMs();
      progress.update((*engine)->frames(), sim->progress(), ms.empty() ? 0.0 : ms.back());
      if (a.max_frames >= 0 && static_cast<long long>(sim->lidarCount()) >= a.max_frames) break;
    } else {
      (*engine)->addImage(ev.image);
    }
  }
  progress.update((*engine)->frames(), 1.0, 0.0, true);
  progress.done();
  if (!sim->status().ok()) return fail(kExitRuntime, "simulator: " + sim->status().toString());
  return finish(a, setup, **engine, gt, notes);
}

int runDataset(const Args& a, Setup setup, lvi::io::DatasetFormat format, fs::path dir) {
  ex::RunConfig& c = setup.config;
  lvi::io::OpenOptions oo;
  oo.sequence = a.sequence;
  oo.images = false;  // no visual front end yet (see makeEngine)
  std::size_t total = 0;
  std::vector<std::string> notes;
  const char* name = lvi::io::toString(format);
  switch (format) {
    case lvi::io::DatasetFormat::kKittiOdometry: {
      auto layout = ex::resolveKittiLayout(dir, a.sequence, fs::path(a.out) / "kitti_layout");
      if (!layout) return fail(kExitUsage, layout.status().toString());
      if (layout->mapped) notes.push_back("flat KITTI folder mapped to the standard layout in " + layout->root.string());
      dir = layout->root;
      total = countFiles(dir / "sequences" / a.sequence / "velodyne", ".bin");
      if (total == 0) total = countFiles(dir / "velodyne", ".bin");
      // KITTI odometry has no IMU and its scans are motion-compensated.
      c.modules.imu = false;
      c.lio.mode = lvi::OdometryMode::kLidarOnly;
      c.lio.deskew = false;
      c.lio.preprocess.kitti_vertical_correction = true;
      c.lio.preprocess.time_mode = lvi::PointTimeMode::kKeep;
      oo.imu = false;
      break;
    }
    case lvi::io::DatasetFormat::kKittiRaw: {
      // Simulated drives (our writer leaves velodyne_points/lvi_spin_direction.txt) hold
      // distorted images; the real *_sync drives rectified ones.
      const bool simulated = !findBelow(dir, fs::path("velodyne_points") / "lvi_spin_direction.txt").empty();
      oo.kitti_raw_rectified = a.kitti_raw_rectified || (!a.kitti_raw_distorted && !simulated);
      const fs::path vd = findBelow(dir, fs::path("velodyne_points") / "data");
      if (!vd.empty()) total = countFiles(vd / "velodyne_points" / "data", ".bin");
      break;
    }
    case lvi::io::DatasetFormat::kMulran: {
      total = countFiles(dir / "sensor_data" / "Ouster", ".bin");
      break;
    }
    case lvi::io::DatasetFormat::kEuroc: {
      return fail(kExitUnavailable,
                  "--euroc: EuRoC has no LiDAR, so it needs the visual-inertial path, and this build "
                  "has no visual front end (LioOdometry::addImage / LviSlam vision are not built). "
                  "Nothing was run. The reader itself works: lvi_simulate --format euroc writes such "
                  "folders and tests/io reads them.");
    }
  }
  if (!c.modules.imu) oo.imu = false;
  auto src = lvi::io::open(format, dir, oo);
  if (!src) return fail(kExitUsage, src.status().toString());
  const lvi::io::SensorRig& rig = (*src)->rig();
  if (!c.has_T_imu_lidar) c.lio.T_imu_lidar = rig.T_imu_lidar;
  if (!c.has_imu_noise) {
    c.lio.imu.gyro_noise_density = rig.imu_noise.gyro_noise_density;
    c.lio.imu.acc_noise_density = rig.imu_noise.acc_noise_density;
    c.lio.imu.gyro_bias_random_walk = rig.imu_noise.gyro_random_walk;
    c.lio.imu.acc_bias_random_walk = rig.imu_noise.acc_random_walk;
  }
  // Sparse IMU logs (KITTI raw's 10 Hz oxts): accept gaps of 2.5 sample periods.
  if (c.modules.imu && rig.imu_rate_hz > 0.0 && 2.5 / rig.imu_rate_hz > c.lio.imu.max_dt) {
    c.lio.imu.max_dt = 2.5 / rig.imu_rate_hz;
    notes.push_back("imu.max_dt raised to " + std::to_string(c.lio.imu.max_dt) + " s for the " +
                    std::to_string(rig.imu_rate_hz) + " Hz IMU");
  }
  setup.source = std::string(name) + " " + dir.string();
  auto engine = makeEngine(a, setup, &notes);
  if (!engine) return fail(kExitUsage, engine.status().toString());
  ex::GroundTruthTrack gt;
  Progress progress(a.quiet, total);
  std::size_t sweeps = 0;
  for (;;) {
    auto ev = (*src)->next();
    if (!ev) return fail(kExitRuntime, ev.status().toString());
    if (!ev->has_value()) break;
    const lvi::io::SensorEvent& e = **ev;
    if (const auto* g = std::get_if<lvi::io::GroundTruthPose>(&e)) {
      gt.add(g->stamp, g->T_world_body);
    } else if (const auto* imu = std::get_if<lvi::ImuSample>(&e)) {
      if (c.modules.imu) (*engine)->addImu(*imu);
    } else if (const auto* cloud = std::get_if<lvi::PointCloud>(&e)) {
      (*engine)->addLidar(*cloud);
      ++sweeps;
      const auto& ms = (*engine)->frameMs();
      progress.update((*engine)->frames(), -1.0, ms.empty() ? 0.0 : ms.back());
      if (a.max_frames >= 0 && static_cast<long long>(sweeps) >= a.max_frames) break;
    } else if (const auto* img = std::get_if<lvi::io::CameraFrame>(&e)) {
      if (img->camera_id == 0) (*engine)->addImage(img->image);
    }
  }
  progress.update((*engine)->frames(), -1.0, 0.0, true);
  progress.done();
  const lvi::io::DatasetStats ds = (*src)->stats();
  for (const auto& n : ds.notes) notes.push_back("reader: " + n);
  if (sweeps == 0) notes.push_back("the dataset gave no LiDAR sweep");
  return finish(a, setup, **engine, gt, notes);
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  CLI::App app{"lvi_run: LiDAR-inertial(-visual) SLAM on a simulator scenario or a recorded dataset.\n"
               "Prints a summary (frames, ms per frame, Hz, ATE after SE(3) alignment, KITTI segment\n"
               "errors) and writes trajectories, the map and a plot into --out.",
               "lvi_run"};
  auto* src = app.add_option_group("source", "what to run on (default: --sim parking)");
  std::string names;
  for (const auto& n : lvi::sim::scenarioNames()) names += (names.empty() ? "" : " ") + n;
  src->add_option("--sim", a.sim, "simulator scenario: " + names);
  src->add_option("--kitti", a.kitti, "KITTI odometry folder (root with sequences/, a sequence folder, or a flat folder of .bin + calib*.txt + times*.txt)");
  src->add_option("--kitti-raw", a.kitti_raw, "KITTI raw drive folder (<date>_drive_NNNN_sync) or a folder with one date/drive");
  src->add_option("--mulran", a.mulran, "MulRan sequence folder (sensor_data/, global_pose.csv)");
  src->add_option("--euroc", a.euroc, "EuRoC folder holding mav0/ (needs the visual front end)");
  src->require_option(0, 1);
  app.add_option("--config", a.config, "YAML run configuration (examples/configs/*.yaml; schema in docs/usage.md)");
  app.add_option("--sequence", a.sequence, "KITTI odometry sequence")->capture_default_str();
  app.add_option("--duration", a.duration, "simulate at most S seconds (0: the whole scenario)");
  app.add_option("--seed", a.seed, "simulator seed")->capture_default_str();
  app.add_option("--lidar", a.lidar, "simulator LiDAR: vlp16 hdl64e os1_64 os1_128 avia");
  app.add_option("--max-frames", a.max_frames, "stop after N LiDAR sweeps");
  app.add_flag("--lidar-only", a.lidar_only, "ignore the IMU (constant-velocity prediction)");
  app.add_flag("--no-deskew", a.no_deskew, "do not undistort sweeps");
  app.add_flag("--no-backend", a.no_backend, "no pose graph (and no loop closure)");
  app.add_flag("--no-loop", a.no_loop, "no loop closure");
  app.add_flag("--no-vision", a.no_vision, "do not use images");
  app.add_option("--engine", a.engine, "auto (the LviSlam facade where built) | slam | lio (the front end alone)")
      ->check(CLI::IsMember({"auto", "slam", "lio"}))->capture_default_str();
  app.add_option("--loop-detector", a.loop_detector, "scancontext | distance | lcnet (lvi::loop::makeLoopDetector)")
      ->capture_default_str();
  app.add_option("--lcnet-model", a.lcnet_model, "ONNX model of the LC-Net detector (--loop-detector lcnet)");
  app.add_flag("--inline-backend", a.inline_backend, "back end on the caller's thread (deterministic) instead of a worker");
  app.add_flag("--kitti-raw-distorted", a.kitti_raw_distorted, "KITTI raw: report K_00/D_00 (simulated drives; auto-detected)");
  app.add_flag("--kitti-raw-rectified", a.kitti_raw_rectified, "KITTI raw: report the rectified camera (real *_sync drives)");
  app.add_option("--voxel", a.voxel, "sweep downsampling voxel [m]");
  app.add_option("--map-voxel", a.map_voxel, "map voxel size [m]");
  app.add_option("--sigma", a.sigma, "point-to-plane residual sigma [m]");
  app.add_option("--iterations", a.iterations, "iterated-update iterations per sweep");
  app.add_flag("--range-bearing-noise", a.range_bearing, "per-point residual noise from range and bearing");
  app.add_option("--out", a.out, "output folder")->capture_default_str();
  app.add_option("--summary-json", a.summary_json, "also write the summary as JSON to this file");
  app.add_option("--map-export-voxel", a.map_export_voxel, "voxel of the exported map [m] (0: every point)")->capture_default_str();
  app.add_flag("--no-plot", a.no_plot, "do not write trajectory.png");
  app.add_flag("--no-map", a.no_map, "do not write map.ply / map.pcd");
  app.add_option("--viewer", a.viewer, "also write a self-contained web viewer page (map, trajectory, ground truth)");
  app.add_flag("--quiet", a.quiet, "no progress bar");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::printf("%s", app.help().c_str());
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "lvi_run: %s\n\n%s", e.what(), app.help().c_str());
    return kExitUsage;
  }
  if (a.kitti_raw_distorted && a.kitti_raw_rectified) return fail(kExitUsage, "give at most one of --kitti-raw-distorted and --kitti-raw-rectified");
  if (!(a.map_export_voxel >= 0.0)) return fail(kExitUsage, "--map-export-voxel must be >= 0");

  Setup setup;
  if (!a.config.empty()) {
    auto cfg = ex::loadRunConfigFile(a.config);
    if (!cfg) return fail(kExitUsage, cfg.status().toString());
    setup.config = std::move(*cfg);
  }
  applyFlags(a, &setup.config);
  if (const lvi::Status v = setup.config.validate(); !v.ok()) return fail(kExitUsage, v.toString());
  if (a.engine == "slam" && !ex::haveSlamEngine()) return fail(kExitUnavailable, "--engine slam: built without lvi::slam");
  if (!setup.config.modules.lidar)
    return fail(kExitUnavailable, "modules.lidar is off: the VIO-only mode needs the visual front end, not in this build");

  using F = lvi::io::DatasetFormat;
  if (!a.kitti.empty()) return runDataset(a, setup, F::kKittiOdometry, a.kitti);
  if (!a.kitti_raw.empty()) return runDataset(a, setup, F::kKittiRaw, a.kitti_raw);
  if (!a.mulran.empty()) return runDataset(a, setup, F::kMulran, a.mulran);
  if (!a.euroc.empty()) return runDataset(a, setup, F::kEuroc, a.euroc);
  if (a.sim.empty()) a.sim = "parking";
  return runSim(a, setup);
}
