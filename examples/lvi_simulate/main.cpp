// lvi_simulate: generate a simulator scenario and write it as a KITTI odometry, KITTI raw,
// MulRan or EuRoC sequence, with ground truth.
//
//   lvi_simulate --scenario parking --out /tmp/parking --format euroc [--duration 10] [--seed 7]
//
// Progress goes to stderr, a summary to stdout. Exit status: 0 on success, 1 on a runtime error,
// 2 on bad arguments.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "lvi/io/dataset_source.hpp"
#include "lvi/io/dataset_writer.hpp"
#include "lvi/io/sensor_rig.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace {

struct Args {
  std::string scenario = "parking";
  std::string out;
  std::string format = "euroc";
  double duration = 0.0;
  std::uint64_t seed = 1;
  std::string lidar;
  std::string trajectory;
  double imu_rate = 0.0;
  double camera_rate = 0.0;
  int camera_width = 0;
  double stereo_baseline = 0.3;  // [m] euroc: cam1 this far along cam0's +x (0: cam0 only)
  bool noise_free = false;
  bool quiet = false;
};

std::string usage() {
  std::ostringstream s;
  s << "Usage: lvi_simulate --scenario NAME --out DIR --format kitti|kitti-raw|mulran|euroc\n"
       "                    [--duration S] [--seed N] [--lidar MODEL] [--trajectory FILE]\n"
       "                    [--imu-rate HZ] [--camera-rate HZ] [--camera-width PX]\n"
       "                    [--stereo-baseline M] [--noise-free] [--quiet]\n\n"
       "Generates a simulated sequence with ground truth and writes it in a dataset layout.\n\n"
       "  --scenario NAME    one of:";
  for (const auto& n : lvi::sim::scenarioNames()) s << " " << n;
  s << " (default parking)\n"
       "  --out DIR          output folder (created)\n"
       "  --format F         kitti | kitti-raw | mulran | euroc (default euroc)\n"
       "  --duration S       simulate at most S seconds (default: the whole scenario)\n"
       "  --seed N           random seed (default 1): same seed, same bytes\n"
       "  --lidar MODEL      vlp16 | hdl64e | os1_64 | os1_128 | avia (default: the scenario's;\n"
       "                     mulran defaults to os1_64, the format's 64 x 1024 Ouster grid)\n"
       "  --trajectory FILE  KITTI pose file for --scenario from_trajectory\n"
       "  --imu-rate HZ, --camera-rate HZ, --camera-width PX   override the scenario's sensors\n"
       "  --stereo-baseline M  euroc: also render cam1, M metres along cam0's +x, with the\n"
       "                     same intrinsics (default 0.3; 0: cam0 only)\n"
       "  --noise-free       no IMU, LiDAR or image noise and zero IMU biases\n"
       "  --quiet            no progress bar\n";
  return s.str();
}

// Returns 0 when parsed, 1 for --help, 2 for an error (message in *error).
int parseArgs(int argc, char** argv, Args* a, std::string* error) {
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    auto value = [&](std::string* out) {
      if (i + 1 >= argc) {
        *error = "missing value after " + key;
        return false;
      }
      *out = argv[++i];
      return true;
    };
    auto number = [&](double* out) {
      std::string v;
      if (!value(&v)) return false;
      char* end = nullptr;
      *out = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !std::isfinite(*out)) {
        *error = key + " expects a number, got '" + v + "'";
        return false;
      }
      return true;
    };
    double d = 0.0;
    if (key == "-h" || key == "--help") return 1;
    if (key == "--scenario") { if (!value(&a->scenario)) return 2; }
    else if (key == "--out") { if (!value(&a->out)) return 2; }
    else if (key == "--format") { if (!value(&a->format)) return 2; }
    else if (key == "--lidar") { if (!value(&a->lidar)) return 2; }
    else if (key == "--trajectory") { if (!value(&a->trajectory)) return 2; }
    else if (key == "--duration") { if (!number(&a->duration)) return 2; }
    else if (key == "--imu-rate") { if (!number(&a->imu_rate)) return 2; }
    else if (key == "--camera-rate") { if (!number(&a->camera_rate)) return 2; }
    else if (key == "--stereo-baseline") {
      if (!number(&a->stereo_baseline)) return 2;
      if (a->stereo_baseline < 0.0) {
        *error = "--stereo-baseline must be >= 0";
        return 2;
      }
    }
    else if (key == "--camera-width") {
      if (!number(&d)) return 2;
      a->camera_width = static_cast<int>(d);
    } else if (key == "--seed") {
      std::string v;
      if (!value(&v)) return 2;
      char* end = nullptr;
      a->seed = std::strtoull(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0') {
        *error = "--seed expects a non-negative integer, got '" + v + "'";
        return 2;
      }
    } else if (key == "--noise-free") a->noise_free = true;
    else if (key == "--quiet") a->quiet = true;
    else {
      *error = "unknown argument '" + key + "'";
      return 2;
    }
  }
  if (a->out.empty()) {
    *error = "--out DIR is required";
    return 2;
  }
  return 0;
}

lvi::io::SensorRig toRig(const lvi::sim::SensorSuite& s) {
  lvi::io::SensorRig rig;
  rig.T_imu_lidar = s.T_imu_lidar;
  rig.T_imu_cam = s.T_imu_cam;
  if (s.enable_camera) {
    rig.camera.fx = s.camera.fx;
    rig.camera.fy = s.camera.fy;
    rig.camera.cx = s.camera.cx;
    rig.camera.cy = s.camera.cy;
    rig.camera.width = s.camera.width;
    rig.camera.height = s.camera.height;
    if (s.camera.model == lvi::vision::DistortionModel::kRadialTangential) {
      rig.camera.k1 = s.camera.dist[0];
      rig.camera.k2 = s.camera.dist[1];
      rig.camera.p1 = s.camera.dist[2];
      rig.camera.p2 = s.camera.dist[3];
    }
  }
  rig.imu_rate_hz = s.imu.rate_hz;
  rig.lidar_rate_hz = 1.0 / s.lidar.sweep_period_s;
  rig.camera_rate_hz = s.camera_rate_hz;
  rig.imu_noise.gyro_noise_density = s.imu.noise.gyro_noise_density;
  rig.imu_noise.acc_noise_density = s.imu.noise.acc_noise_density;
  rig.imu_noise.gyro_random_walk = s.imu.noise.gyro_bias_random_walk;
  rig.imu_noise.acc_random_walk = s.imu.noise.acc_bias_random_walk;
  return rig;
}

void drawProgress(double fraction, double sim_t, double wall_s) {
  constexpr int kWidth = 40;
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(kWidth, '.');
  std::fprintf(stderr, "\r[%s] %5.1f%%  sim %7.2f s  wall %6.1f s", bar.c_str(), 100.0 * fraction,
               sim_t, wall_s);
  std::fflush(stderr);
}

int fail(const std::string& what, const lvi::Status& s) {
  std::fprintf(stderr, "\nlvi_simulate: %s: %s\n", what.c_str(), s.toString().c_str());
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  std::string error;
  const int parsed = parseArgs(argc, argv, &args, &error);
  if (parsed == 1) {
    std::cout << usage();
    return 0;
  }
  if (parsed == 2) {
    std::fprintf(stderr, "lvi_simulate: %s\n\n%s", error.c_str(), usage().c_str());
    return 2;
  }
  auto format = lvi::io::parseDatasetFormat(args.format);
  if (!format.ok()) {
    std::fprintf(stderr, "lvi_simulate: %s\n", format.status().toString().c_str());
    return 2;
  }

  lvi::sim::ScenarioOptions opt;
  opt.seed = args.seed;
  opt.duration = args.duration;
  opt.trajectory_path = args.trajectory;
  opt.lidar = args.lidar;
  if (opt.lidar.empty() && *format == lvi::io::DatasetFormat::kMulran) opt.lidar = "os1_64";
  opt.imu_rate_hz = args.imu_rate;
  opt.camera_rate_hz = args.camera_rate;
  opt.camera_width = args.camera_width;
  opt.noise_free = args.noise_free;
  auto scenario = lvi::sim::makeScenario(args.scenario, opt);
  if (!scenario.ok()) {
    std::fprintf(stderr, "lvi_simulate: %s\n", scenario.status().toString().c_str());
    return 2;
  }
  lvi::sim::SensorSuite& suite = scenario->sensors;
  // Skip what the format cannot hold (the writer would count and drop it anyway).
  if (*format == lvi::io::DatasetFormat::kEuroc) suite.enable_lidar = false;
  if (*format == lvi::io::DatasetFormat::kMulran) suite.enable_camera = false;
  // KITTI frames pair one image with each sweep: trigger the camera with the LiDAR.
  if ((*format == lvi::io::DatasetFormat::kKittiOdometry ||
       *format == lvi::io::DatasetFormat::kKittiRaw) && args.camera_rate <= 0.0)
    suite.camera_rate_hz = 1.0 / suite.lidar.sweep_period_s;

  lvi::io::SensorRig rig = toRig(suite);
  // EuRoC: a stereo pair (cam1 = cam0's intrinsics, displaced along cam0's +x), rendered below.
  const bool stereo = *format == lvi::io::DatasetFormat::kEuroc && suite.enable_camera && args.stereo_baseline > 0.0;
  if (stereo) {
    rig.camera1 = rig.camera;
    rig.T_imu_cam1 = suite.T_imu_cam * lvi::SE3d(lvi::SO3d(), Eigen::Vector3d(args.stereo_baseline, 0.0, 0.0));
  }
  auto writer = lvi::io::makeDatasetWriter(*format, args.out, rig);
  if (!writer.ok()) return fail("cannot create the " + args.format + " writer", writer.status());
  const auto shared = std::make_shared<const lvi::sim::Scenario>(std::move(scenario).value());
  const lvi::sim::SensorSuite& sensors = shared->sensors;  // `suite` was moved from
  auto sim = lvi::sim::Simulator::create(shared);
  if (!sim.ok()) return fail("cannot start the simulator", sim.status());
  std::optional<lvi::sim::CameraRenderer> cam1;
  if (stereo) {
    auto r = lvi::sim::CameraRenderer::create(sensors.camera, sensors.render.supersampling);
    if (!r.ok()) return fail("cannot create the cam1 renderer", r.status());
    cam1.emplace(std::move(r).value());
  }

  std::fprintf(stderr, "lvi_simulate: scenario '%s' (%s), %.1f s, seed %llu -> %s (%s)\n",
               shared->name.c_str(), shared->description.c_str(), shared->duration(),
               static_cast<unsigned long long>(shared->seed), args.out.c_str(),
               args.format.c_str());
  const auto t0 = std::chrono::steady_clock::now();
  auto wall = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  lvi::sim::SimEvent ev;
  double last_draw = -1.0;
  std::size_t points = 0;
  double path_length = 0.0;
  Eigen::Vector3d last_p = shared->T_world_imu(shared->t_start).translation();
  while (sim->next(&ev)) {
    lvi::Status s;
    switch (ev.type) {
      case lvi::sim::SimEvent::Type::kImu: {
        s = writer.value()->writeImu(ev.imu);
        // Ground truth at the IMU rate, on the true clock (sensor stamps add their offsets).
        if (s.ok()) s = writer.value()->writeGroundTruth(ev.truth.t_true, ev.truth.T_world_imu);
        const Eigen::Vector3d p = ev.truth.T_world_imu.translation();
        path_length += (p - last_p).norm();
        last_p = p;
        break;
      }
      case lvi::sim::SimEvent::Type::kLidar:
        points += ev.cloud.size();
        s = writer.value()->writeLidar(ev.cloud);
        break;
      case lvi::sim::SimEvent::Type::kCamera:
        s = writer.value()->writeImage(ev.image);
        if (s.ok() && cam1) {
          // The same instant and gain as cam0; its own noise stream (seeded by seed and index).
          lvi::sim::RenderOptions ro = sensors.render;
          ro.exposure = ev.truth.exposure;
          std::mt19937_64 rng(shared->seed * 0x9E3779B97F4A7C15ULL + 0x5157ULL + ev.index);
          lvi::GrayImage right = cam1->render(*shared->world, ev.truth.T_world_imu * rig.T_imu_cam1, ro, &rng);
          right.stamp = ev.image.stamp;
          s = writer.value()->writeCameraImage(1, right);
        }
        break;
    }
    if (!s.ok()) return fail("writing " + args.out, s);
    const double w = wall();
    if (!args.quiet && w - last_draw > 0.2) {
      drawProgress(sim->progress(), ev.truth.t_true - shared->t_start, w);
      last_draw = w;
    }
  }
  if (!sim->status().ok()) return fail("simulation failed", sim->status());
  const lvi::Status fin = writer.value()->finish();
  if (!fin.ok()) return fail("finishing " + args.out, fin);
  const double w = wall();
  if (!args.quiet) {
    drawProgress(1.0, shared->duration(), w);
    std::fprintf(stderr, "\n");
  }

  const lvi::io::WriterStats& st = writer.value()->stats();
  std::printf("lvi_simulate summary\n");
  std::printf("  scenario      %s, seed %llu: %s\n", shared->name.c_str(),
              static_cast<unsigned long long>(shared->seed), shared->description.c_str());
  std::printf("  simulated     %.2f s, path %.1f m, world of %zu primitives\n", shared->duration(),
              path_length, shared->world->numPrimitives());
  char lidar[64] = "LiDAR off", camera[64] = "camera off";
  if (sensors.enable_lidar)
    std::snprintf(lidar, sizeof(lidar), "LiDAR %s %.0f Hz", sensors.lidar.name.c_str(),
                  1.0 / sensors.lidar.sweep_period_s);
  if (sensors.enable_camera)
    std::snprintf(camera, sizeof(camera), "camera %dx%d %.0f Hz", sensors.camera.width,
                  sensors.camera.height, sensors.camera_rate_hz);
  std::printf("  sensors       IMU %.0f Hz, %s, %s\n", sensors.imu.rate_hz, lidar, camera);
  std::printf("  generated     %zu IMU samples, %zu sweeps (%zu points), %zu images\n",
              sim->imuCount(), sim->lidarCount(), points, sim->cameraCount());
  std::printf("  written       %zu IMU, %zu sweeps, %zu images, %zu ground-truth poses (%s) -> %s\n",
              st.imu, st.lidar, st.images, st.ground_truth, args.format.c_str(), args.out.c_str());
  if (st.ignored_imu + st.ignored_lidar + st.ignored_images + st.dropped_points > 0)
    std::printf("  not in format %zu IMU, %zu sweeps, %zu images ignored; %zu points dropped\n",
                st.ignored_imu, st.ignored_lidar, st.ignored_images, st.dropped_points);
  std::printf("  speed         %.2f s wall, %.2f simulated s per wall s\n", w,
              w > 0.0 ? shared->duration() / w : 0.0);
  return 0;
}
