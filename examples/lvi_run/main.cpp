// lvi_run: runs the system on a simulator scenario or a recorded dataset and tells how good the
// result is. Outputs (in --out): trajectory_kitti.txt, trajectory_tum.txt, groundtruth_*.txt,
// map.ply, map.pcd, trajectory.png, summary.json. docs/usage.md lists every flag.
//
//   lvi_run                                   (the embedded default: --sim parking)
//   lvi_run --sim campus --duration 60
//   lvi_run --kitti DIR [--sequence 00]       (LiDAR-only: KITTI odometry has no IMU)
//   lvi_run --kitti-raw DRIVE | --mulran SEQ | --euroc DIR
//   lvi_run --config examples/configs/vlp16.yaml --sim parking --summary-json out.json
//   lvi_run --sim corridor --mode lvio --camera-width 320   (LIO | VIO | LVIO: --mode)
//
// Camera (docs/usage.md "Modes"): --mode auto (default) runs LVIO where the source has a camera
// with calibration (the simulator's rig, KITTI raw's image_00) and LIO elsewhere; --mode
// lio|vio|lvio asks for one, and a source without a calibrated camera is then an error.
// EuRoC (camera + IMU, no LiDAR): auto and vio run stereo VIO, the visual map's depth from
// cam0/cam1 stereo matching (docs/vision.md §7); lio and lvio are not available.
//
// Exit status: 0 success, 1 runtime error, 2 bad arguments or configuration (a missing camera
// calibration included), 3 the requested mode is not available (EuRoC: LIO/LVIO, or no images).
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
#include "lvi/io/euroc.hpp"
#include "lvi/io/pcd.hpp"
#include "lvi/io/ply.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/eval/umeyama.hpp"
#include "lvi/sim/simulator.hpp"
#include "lvi/vision/stereo_points.hpp"
#include "lvi/vision/visual_update.hpp"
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
  std::string mode = "auto";    // auto | lio | vio | lvio
  int camera_width = 0;         // simulator camera width [px] (0: the config's / scenario's)
  double camera_rate = 0.0;     // simulator camera rate [Hz]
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
  if (a.mode == "lio") {
    c->modules.lidar = true;
    c->modules.vision = false;
  } else if (a.mode == "vio") {
    c->modules.lidar = false;
    c->modules.vision = true;
  } else if (a.mode == "lvio") {
    c->modules.lidar = true;
    c->modules.vision = true;
  }
  if (a.camera_width > 0) c->sim_camera_width = a.camera_width;
  if (a.camera_rate > 0.0) c->sim_camera_rate_hz = a.camera_rate;
  if (!a.lidar.empty()) c->lidar_model = a.lidar;
  c->lio.mode = c->modules.imu ? lvi::OdometryMode::kLio : lvi::OdometryMode::kLidarOnly;
}

struct Setup {
  ex::RunConfig config;
  std::string source;
  std::vector<std::string> notes;
  bool vision_explicit = false;  // --mode vio|lvio (or modules.lidar off): no silent fallback to LIO
  std::string mode_override;     // the summary's mode when the engine's words do not fit (EuRoC)
};

// The camera the source gives (simulator rig or dataset calibration).
struct SourceCamera {
  lvi::vision::CameraIntrinsics intrinsics;  // width 0: the source has no calibrated camera
  lvi::SE3d T_imu_cam;
  double time_offset = 0.0;  // [s] camera stamp − IMU clock
  std::string what;          // "the simulator's rig", "calib_cam_to_cam.txt K_00/D_00", ...
};

lvi::vision::CameraIntrinsics toIntrinsics(const lvi::io::CameraCalib& k) {
  lvi::vision::CameraIntrinsics c;
  if (!k.valid()) return c;
  c = lvi::vision::CameraIntrinsics::pinhole(k.width, k.height, k.fx, k.fy, k.cx, k.cy);
  if (k.k1 != 0.0 || k.k2 != 0.0 || k.p1 != 0.0 || k.p2 != 0.0) {
    c.model = lvi::vision::DistortionModel::kRadialTangential;
    c.dist = {k.k1, k.k2, k.p1, k.p2};
  }
  return c;
}

std::string describeCamera(const lvi::vision::VisualUpdateConfig& v) {
  const auto& k = v.camera;
  const char* model = k.model == lvi::vision::DistortionModel::kNone ? "no distortion"
                      : k.model == lvi::vision::DistortionModel::kRadialTangential ? "radtan"
                                                                                    : "equidistant";
  const Eigen::Vector3d t = v.T_imu_cam.translation();
  char buf[320];
  std::snprintf(buf, sizeof(buf), "%dx%d fx %.1f fy %.1f cx %.1f cy %.1f, %s; t_imu_cam (%.3f %.3f %.3f) m; time offset %.4f s",
                k.width, k.height, k.fx, k.fy, k.cx, k.cy, model, t.x(), t.y(), t.z(), v.time_offset);
  return buf;
}

// Merges the source's camera into the config (the file's camera.intrinsics, extrinsics.T_imu_cam
// and camera.time_offset win) and checks it. Vision that was not asked for explicitly falls back
// to LIO with a note when the source has no camera or the mode cannot use one; asked for
// explicitly, that is an error (exit status 2).
lvi::Status setupCamera(Setup* setup, const SourceCamera& cam, const std::string& source_name) {
  ex::RunConfig& c = setup->config;
  if (!c.modules.vision) return lvi::Status::Ok();
  auto unavailable = [&](const std::string& why) {
    if (setup->vision_explicit)
      return lvi::Status::InvalidArgument("vision (--mode " + std::string(c.modules.lidar ? "lvio" : "vio") +
                                          "): " + why);
    c.modules.vision = false;
    setup->notes.push_back("vision off (LIO): " + why);
    return lvi::Status::Ok();
  };
  if (!c.modules.imu) return unavailable("the visual update needs the IMU (not with --lidar-only / modules.imu off)");
  lvi::vision::VisualUpdateConfig& v = c.lio.vision;
  if (!c.has_camera_intrinsics) v.camera = cam.intrinsics;
  if (v.camera.width <= 0)
    return unavailable(source_name + " gives no camera calibration (missing calibration: give camera.intrinsics "
                       "and extrinsics.T_imu_cam in --config, or run with --mode lio)");
  if (c.has_T_imu_cam) v.T_imu_cam = c.T_imu_cam;
  else if (cam.intrinsics.width > 0) v.T_imu_cam = cam.T_imu_cam;
  else return unavailable("camera.intrinsics given but no extrinsics.T_imu_cam, and " + source_name + " has no camera extrinsic");
  if (!c.has_camera_time_offset) v.time_offset = cam.time_offset;
  const lvi::Status st = v.validate();
  if (!st.ok()) return lvi::Status::InvalidArgument("vision: bad camera configuration: " + st.message());
  setup->notes.push_back("camera from " + (c.has_camera_intrinsics ? std::string("--config camera.intrinsics") : cam.what) +
                         ": " + describeCamera(v));
  return lvi::Status::Ok();
}

// The engine the flags ask for; `auto` is the facade where built.
lvi::Expected<std::unique_ptr<ex::Engine>> makeEngine(const Args& a, const Setup& s, std::vector<std::string>* notes) {
  ex::EngineOptions o;
  o.config = s.config;
  o.loop_detector = a.loop_detector;
  o.lcnet_model = a.lcnet_model;
  o.threaded = !a.inline_backend;
  // The LIO engine reads the switches from LioConfig (the facade sets them from its own).
  o.config.lio.visual_update = o.config.modules.vision;
  o.config.lio.lidar_update = o.config.modules.lidar;
  if (a.engine == "lio" || (a.engine == "auto" && !ex::haveSlamEngine())) {
    if (a.engine == "auto") notes->push_back("lvi_run was built without lvi::slam: front end only (no back end, no loop closure)");
    return ex::makeLioEngine(o);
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
  ex::RunSummary sum = ex::summarize(rec, setup.source, setup.mode_override.empty() ? engine.mode() : setup.mode_override);
  sum.input_ms_per_frame = rec.est.empty() ? 0.0 : engine.inputMs() / static_cast<double>(rec.est.size());
  const ex::ImageStats im = engine.images();
  sum.vision = setup.config.modules.vision;
  sum.images = im.received;
  sum.image_updates = im.updated;
  sum.image_skips = im.skipped;
  sum.image_refusals = im.refused;
  if (sum.vision && im.updated == 0)
    notes.push_back("vision was on but no camera update was accepted" +
                    (im.first_skip.empty() ? std::string() : " (first skip: " + im.first_skip + ")"));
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
  opt.camera_width = setup.config.sim_camera_width;
  opt.camera_rate_hz = setup.config.sim_camera_rate_hz;
  auto scenario = lvi::sim::makeScenario(a.sim, opt);
  if (!scenario) return fail(kExitUsage, scenario.status().toString());
  auto shared = std::make_shared<lvi::sim::Scenario>(std::move(*scenario));
  ex::RunConfig& c = setup.config;
  // The camera of the simulator's rig: intrinsics with distortion, T_imu_cam, and the offset of
  // the camera's clock against the IMU's (both stamps = true time + their offsets).
  SourceCamera cam;
  cam.intrinsics = shared->sensors.camera;
  cam.T_imu_cam = shared->sensors.T_imu_cam;
  cam.time_offset = shared->sensors.camera_time_offset - shared->sensors.imu.time_offset;
  cam.what = "the simulator's rig";
  if (const lvi::Status st = setupCamera(&setup, cam, "the simulator"); !st.ok()) return fail(kExitUsage, st.toString());
  // Images only when something uses them (rendering costs time).
  shared->sensors.enable_camera = c.modules.vision;
  if (c.modules.vision && c.has_camera_intrinsics &&
      (c.lio.vision.camera.width != shared->sensors.camera.width || c.lio.vision.camera.height != shared->sensors.camera.height))
    return fail(kExitUsage, "vision: camera.intrinsics is " + std::to_string(c.lio.vision.camera.width) + "x" +
                                std::to_string(c.lio.vision.camera.height) + " but the simulator renders " +
                                std::to_string(shared->sensors.camera.width) + "x" +
                                std::to_string(shared->sensors.camera.height) + " (set camera.sim_width or drop camera.intrinsics)");
  auto sim = lvi::sim::Simulator::create(shared);
  if (!sim) return fail(kExitRuntime, sim.status().toString());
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
  oo.images = c.modules.vision;  // read (and decode) images only when the visual update runs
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
    case lvi::io::DatasetFormat::kEuroc:
      return kExitRuntime;  // runEuroc (stereo VIO) handles EuRoC
  }
  if (!c.modules.imu) oo.imu = false;
  if (!c.modules.imu) oo.images = false;  // no visual update without the IMU (setupCamera says so)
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
  // The camera: KITTI raw's image_00 (K_00/D_00 or the rectified P_rect_00, T_imu_cam from
  // calib_imu_to_velo + calib_velo_to_cam); KITTI odometry and MulRan readers give none.
  SourceCamera cam;
  cam.intrinsics = toIntrinsics(rig.camera);
  cam.T_imu_cam = rig.T_imu_cam;
  cam.time_offset = 0.0;  // the readers' stamps are on one clock
  cam.what = std::string(name) + " calibration" +
             (format == lvi::io::DatasetFormat::kKittiRaw ? (oo.kitti_raw_rectified ? " (rectified image_00, P_rect_00)" : " (image_00, K_00/D_00)") : "");
  if (const lvi::Status st = setupCamera(&setup, cam, std::string(name)); !st.ok()) return fail(kExitUsage, st.toString());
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
      if (img->camera_id == 0 && c.modules.vision) (*engine)->addImage(img->image);
    }
  }
  progress.update((*engine)->frames(), -1.0, 0.0, true);
  progress.done();
  const lvi::io::DatasetStats ds = (*src)->stats();
  for (const auto& n : ds.notes) notes.push_back("reader: " + n);
  if (sweeps == 0) notes.push_back("the dataset gave no LiDAR sweep");
  return finish(a, setup, **engine, gt, notes);
}

// ---- EuRoC: stereo VIO (docs/vision.md §7). The visual map's depth comes from cam0/cam1 stereo
// matching on the rectified pair; the points of each pair go to the front end as a "depth sweep"
// in the cam0 frame (T_imu_lidar := T_imu_cam0, no LiDAR update), which seeds the visual map as
// the LiDAR does in LVIO; the camera update and the IMU propagation are the same as everywhere.

// The camera of mav0/camN/sensor.yaml; errors name the missing file or key (exit status 2).
lvi::Expected<lvi::vision::CameraIntrinsics> eurocCamera(const fs::path& mav, int cam, lvi::SE3d* T_body_cam) {
  const fs::path rel = fs::path("mav0") / ("cam" + std::to_string(cam)) / "sensor.yaml";
  const fs::path p = mav / ("cam" + std::to_string(cam)) / "sensor.yaml";
  std::error_code ec;
  if (!fs::exists(p, ec))
    return lvi::Status::InvalidArgument("missing " + rel.string() + " (stereo VIO needs the cam0 and cam1 calibration: T_BS, resolution, intrinsics, distortion)");
  auto y = lvi::io::readEurocSensorYaml(p);
  if (!y) return y.status();
  auto missing = [&](const std::string& key, const std::string& what) {
    return lvi::Status::InvalidArgument(rel.string() + ": missing key '" + key + "' (" + what + ")");
  };
  if (!y->has_T_BS) return missing("T_BS", "4x4 sensor-to-body transform, data: [16 values]");
  if (y->width <= 0 || y->height <= 0) return missing("resolution", "[width, height] px");
  if (y->intrinsics.size() != 4) return missing("intrinsics", "[fu, fv, cu, cv] px");
  if (y->raw.count("distortion_model") == 0) return missing("distortion_model", "radial-tangential or equidistant");
  if (y->distortion.size() != 4) return missing("distortion_coefficients", "4 values");
  lvi::vision::CameraIntrinsics k = lvi::vision::CameraIntrinsics::pinhole(
      y->width, y->height, y->intrinsics[0], y->intrinsics[1], y->intrinsics[2], y->intrinsics[3]);
  const std::string& m = y->distortion_model;
  if (m == "radial-tangential" || m == "radtan" || m == "plumb_bob") k.model = lvi::vision::DistortionModel::kRadialTangential;
  else if (m == "equidistant" || m == "fisheye") k.model = lvi::vision::DistortionModel::kEquidistant;
  else if (m == "none") k.model = lvi::vision::DistortionModel::kNone;
  else return lvi::Status::InvalidArgument(rel.string() + ": distortion_model '" + m + "' is not supported (radial-tangential, equidistant, none)");
  for (int i = 0; i < 4; ++i) k.dist[static_cast<std::size_t>(i)] = y->distortion[static_cast<std::size_t>(i)];
  if (const lvi::Status st = k.validate(); !st.ok()) return st.withContext(rel.string());
  *T_body_cam = y->T_body_sensor;
  return k;
}

int runEuroc(const Args& a, Setup setup, const fs::path& dir) {
  ex::RunConfig& c = setup.config;
  if (a.mode == "lio" || a.mode == "lvio")
    return fail(kExitUnavailable, "--euroc --mode " + a.mode + ": EuRoC has no LiDAR (camera + IMU only); run --mode vio "
                "(stereo VIO) or --mode auto");
  if (!c.modules.vision)
    return fail(kExitUnavailable, "--euroc: EuRoC has no LiDAR, so the camera is the only update, and vision is off "
                "(--no-vision or modules.vision: false): nothing to run");
  if (!c.modules.imu) return fail(kExitUsage, "--euroc: stereo VIO needs the IMU (not with --lidar-only / modules.imu off)");
  c.modules.lidar = false;
  setup.vision_explicit = true;
  if (a.mode == "auto") setup.notes.push_back("--mode auto on EuRoC (camera + IMU, no LiDAR): stereo VIO");
  if (c.modules.loop_closure) {
    c.modules.loop_closure = false;
    setup.notes.push_back("loop closure off: the loop detectors work on LiDAR sweeps");
  }
  std::error_code ec;
  const fs::path mav = fs::is_directory(dir / "mav0", ec) ? dir / "mav0" : dir;
  if (!fs::is_directory(mav / "imu0", ec) && !fs::is_directory(mav / "cam0", ec))
    return fail(kExitUsage, "--euroc " + dir.string() + ": no mav0/ (or imu0/, cam0/) folder: not an EuRoC sequence");
  // Calibration first (exit 2 with the missing file or key), then the data (exit 3).
  lvi::SE3d T_body_cam0, T_body_cam1;
  auto k0 = eurocCamera(mav, 0, &T_body_cam0);
  if (!k0) return fail(kExitUsage, "--euroc: " + k0.status().message());
  auto k1 = eurocCamera(mav, 1, &T_body_cam1);
  if (!k1) return fail(kExitUsage, "--euroc: " + k1.status().message());
  if (!fs::exists(mav / "imu0" / "data.csv", ec))
    return fail(kExitUnavailable, "--euroc: missing mav0/imu0/data.csv: stereo VIO needs the IMU log");
  for (int cam = 0; cam < 2; ++cam) {
    const fs::path csv = mav / ("cam" + std::to_string(cam)) / "data.csv";
    auto list = fs::exists(csv, ec) ? lvi::io::readEurocImageList(csv)
                                    : lvi::Expected<std::vector<lvi::io::EurocImageEntry>>(lvi::Status::NotFound(""));
    if (!list.ok() && list.status().code() != lvi::StatusCode::kNotFound) return fail(kExitUsage, "--euroc: " + list.status().toString());
    if (!list.ok() || list->empty())
      return fail(kExitUnavailable,
                  "--euroc " + dir.string() + ": this EuRoC folder has no images (mav0/cam" + std::to_string(cam) +
                      "/data.csv " + (list.ok() ? "is empty" : "not found") +
                      "; its cam0/ and cam1/ may hold only sensor.yaml). Stereo VIO needs the cam0 and cam1 "
                      "images (the full ASL download has them in mav0/cam*/data/). Nothing was run.");
  }
  lvi::io::OpenOptions oo;
  oo.images = true;
  auto src = lvi::io::open(lvi::io::DatasetFormat::kEuroc, dir, oo);
  if (!src) return fail(kExitUsage, src.status().toString());
  const lvi::io::SensorRig& rig = (*src)->rig();
  if (!c.has_imu_noise) {
    c.lio.imu.gyro_noise_density = rig.imu_noise.gyro_noise_density;
    c.lio.imu.acc_noise_density = rig.imu_noise.acc_noise_density;
    c.lio.imu.gyro_bias_random_walk = rig.imu_noise.gyro_random_walk;
    c.lio.imu.acc_bias_random_walk = rig.imu_noise.acc_random_walk;
  }
  SourceCamera cam;
  cam.intrinsics = *k0;
  cam.T_imu_cam = rig.T_imu_cam;
  cam.what = "EuRoC mav0/cam0/sensor.yaml";
  if (const lvi::Status st = setupCamera(&setup, cam, "EuRoC"); !st.ok()) return fail(kExitUsage, st.toString());
  // The stereo pair: T_cam0_cam1 from the two T_BS (the body frame cancels).
  const lvi::SE3d T_cam0_cam1 = T_body_cam0.inverse() * T_body_cam1;
  lvi::vision::StereoPointsConfig sc;
  auto stereo = lvi::vision::StereoPointSource::create(*k0, *k1, T_cam0_cam1, sc);
  if (!stereo) return fail(kExitUsage, "--euroc: stereo pair: " + stereo.status().toString());
  {
    const auto& r = stereo->rectification().rectified();
    char buf[200];
    std::snprintf(buf, sizeof(buf), "stereo depth: baseline %.3f m, rectified f %.1f px, ZNCC %dx%d, depth %.1f-%.1f m, one point per %d px cell",
                  stereo->rectification().baseline(), r.fx, 2 * sc.match.half_window + 1, 2 * sc.match.half_window + 1,
                  sc.min_depth, sc.max_depth, sc.cell);
    setup.notes.push_back(buf);
  }
  // The depth sweeps: cam0-frame points at one instant (no deskew), lightly thinned.
  c.lio.T_imu_lidar = c.lio.vision.T_imu_cam;
  c.lio.deskew = false;
  c.lio.preprocess.min_range = 0.5 * sc.min_depth;
  c.lio.preprocess.max_range = 2.0 * sc.max_depth;
  c.lio.preprocess.voxel_size = 0.1;
  c.lio.preprocess.min_output_points = 0;
  c.lio.preprocess.fallback_voxel_size = 0.0;
  c.lio.preprocess.time_mode = lvi::PointTimeMode::kKeep;
  if (c.modules.imu && rig.imu_rate_hz > 0.0 && 2.5 / rig.imu_rate_hz > c.lio.imu.max_dt) c.lio.imu.max_dt = 2.5 / rig.imu_rate_hz;
  setup.source = "EuRoC " + dir.string();
  setup.mode_override = "VIO (IMU + stereo camera, stereo depth)";
  std::vector<std::string> notes;
  auto engine = makeEngine(a, setup, &notes);
  if (!engine) return fail(kExitUsage, engine.status().toString());
  ex::GroundTruthTrack gt;
  Progress progress(a.quiet, 0);
  std::optional<lvi::GrayImage> left, right;
  std::size_t pairs = 0, unpaired = 0, stereo_errors = 0;
  long long stereo_points = 0;
  std::string first_stereo_error;
  auto processPair = [&]() {
    lvi::vision::StereoPointsStats ss;
    auto pts = stereo->points(*left, *right, &ss);
    ++pairs;
    const double t_imu = left->stamp - c.lio.vision.time_offset;
    lvi::PointCloud cloud;
    if (pts) {
      stereo_points += ss.kept;
      cloud.reserve(pts->size());
      for (const auto& p : *pts) {
        lvi::LidarPoint lp;
        lp.p = p.cast<float>();
        cloud.push_back(lp);
      }
    } else {
      ++stereo_errors;
      if (first_stereo_error.empty()) first_stereo_error = pts.status().toString();
    }
    // Before the first accepted sweep: the depth sweep initialises the state and the map, then
    // the image; afterwards: the image updates the state, then its depth sweep (1 us later)
    // places the new points at the updated pose.
    if ((*engine)->frames() == 0) {
      cloud.stamp = t_imu;
      if (!cloud.empty()) (*engine)->addLidar(cloud);
      if ((*engine)->frames() > 0) (*engine)->addImage(*left);
    } else {
      (*engine)->addImage(*left);
      cloud.stamp = t_imu + 1e-6;
      if (!cloud.empty()) (*engine)->addLidar(cloud);
    }
    left.reset();
    right.reset();
    const auto& ms = (*engine)->frameMs();
    progress.update((*engine)->frames(), -1.0, ms.empty() ? 0.0 : ms.back());
  };
  for (;;) {
    auto ev = (*src)->next();
    if (!ev) return fail(kExitRuntime, ev.status().toString());
    if (!ev->has_value()) break;
    const lvi::io::SensorEvent& e = **ev;
    if (const auto* g = std::get_if<lvi::io::GroundTruthPose>(&e)) {
      gt.add(g->stamp, g->T_world_body);
    } else if (const auto* imu = std::get_if<lvi::ImuSample>(&e)) {
      (*engine)->addImu(*imu);
    } else if (const auto* img = std::get_if<lvi::io::CameraFrame>(&e)) {
      auto& slot = img->camera_id == 0 ? left : right;
      if (slot) ++unpaired;  // its partner never came
      slot = img->image;
      if (left && right) {
        if (std::abs(left->stamp - right->stamp) < 1e-6) {
          processPair();
          if (a.max_frames >= 0 && static_cast<long long>(pairs) >= a.max_frames) break;
        } else {
          ++unpaired;  // keep the newer one
          (left->stamp < right->stamp ? left : right).reset();
        }
      }
    }
  }
  progress.update((*engine)->frames(), -1.0, 0.0, true);
  progress.done();
  const lvi::io::DatasetStats ds = (*src)->stats();
  for (const auto& n : ds.notes) notes.push_back("reader: " + n);
  char buf[200];
  std::snprintf(buf, sizeof(buf), "%zu stereo pairs, %.1f depth points per pair; %zu images without a partner", pairs,
                pairs > 0 ? static_cast<double>(stereo_points) / static_cast<double>(pairs) : 0.0, unpaired);
  notes.push_back(buf);
  if (stereo_errors > 0) notes.push_back("stereo matching failed on " + std::to_string(stereo_errors) + " pairs: " + first_stereo_error);
  if (pairs == 0) notes.push_back("no stereo pair (cam0 and cam1 images with the same stamp)");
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
  src->add_option("--euroc", a.euroc, "EuRoC folder holding mav0/: stereo VIO (cam0 + cam1 images and sensor.yaml, imu0)");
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
  app.add_flag("--no-vision", a.no_vision, "do not use images (= --mode lio)");
  app.add_option("--mode", a.mode, "auto (LVIO where the source has a calibrated camera, else LIO) | lio | vio (camera + IMU, LiDAR for depth only) | lvio")
      ->check(CLI::IsMember({"auto", "lio", "vio", "lvio"}))->capture_default_str();
  app.add_option("--camera-width", a.camera_width, "simulator camera width [px] (height 3/4 of it; 0: the scenario's)");
  app.add_option("--camera-rate", a.camera_rate, "simulator camera rate [Hz] (0: the scenario's)");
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
  if (a.no_vision && (a.mode == "vio" || a.mode == "lvio")) return fail(kExitUsage, "--no-vision contradicts --mode " + a.mode);
  if (a.camera_width != 0 && a.camera_width < 16) return fail(kExitUsage, "--camera-width must be >= 16 px");
  if (!(a.camera_rate >= 0.0 && a.camera_rate <= 1000.0)) return fail(kExitUsage, "--camera-rate must be in [0, 1000] Hz");
  applyFlags(a, &setup.config);
  setup.vision_explicit = a.mode == "vio" || a.mode == "lvio" || !setup.config.modules.lidar;
  if (const lvi::Status v = setup.config.validate(); !v.ok()) return fail(kExitUsage, v.toString());
  if (a.engine == "slam" && !ex::haveSlamEngine()) return fail(kExitUnavailable, "--engine slam: built without lvi::slam");
  if (!setup.config.modules.lidar && !setup.config.modules.vision)
    return fail(kExitUsage, "modules.lidar and modules.vision are both off: nothing would update the state");
  if (!setup.config.modules.lidar && !setup.config.modules.imu)
    return fail(kExitUsage, "VIO (modules.lidar off) needs the IMU");

  using F = lvi::io::DatasetFormat;
  if (!a.kitti.empty()) return runDataset(a, setup, F::kKittiOdometry, a.kitti);
  if (!a.kitti_raw.empty()) return runDataset(a, setup, F::kKittiRaw, a.kitti_raw);
  if (!a.mulran.empty()) return runDataset(a, setup, F::kMulran, a.mulran);
  if (!a.euroc.empty()) return runEuroc(a, setup, a.euroc);
  if (a.sim.empty()) a.sim = "parking";
  return runSim(a, setup);
}
