// Named, seeded, deterministic simulation scenarios: a World, the IMU's Trajectory through it and
// the sensor suite (LiDAR model, camera intrinsics, IMU model, non-identity extrinsics
// T_imu_lidar / T_imu_cam, per-sensor time offsets, rates). lvi::sim::Simulator turns one into a
// time-ordered stream of sensor data with ground truth.
//
//   name             what                                                       default length
//   parking          small lot with parked cars, poles, buildings; one lap      26 s, 81 m
//                    (unit tests: small camera, generates in seconds)
//   campus           ~1 km drive on a 3x3-block street grid among buildings     139 s, 924 m
//                    and trees, with a hill (pitch) and revisits (loops)
//   corridor         500 m straight corridor, textured walls; no geometric       126 s, 180 m
//                    structure along its axis within LiDAR range (degenerate)
//   tunnel           ~1.15 km gently curving tunnel spanning ~1200 m × 90 m,    125 s, 1166 m
//                    with lamps and niches (after the paper's tunnel)
//   handheld         aggressive 6-DoF hand-held motion in a furnished room      40 s
//                    (Livox-Avia-like LiDAR)
//   from_trajectory  a KITTI pose file (ScenarioOptions::trajectory_path)        the file's
//                    driven through a generated city with a road that follows    length
//                    the path's height
//   tunnel_loop      tunnel network: two 600 m galleries 90 m apart joined by    418 s, 2465 m
//                    8 cross-galleries; the outer ring once, then a zig-zag that
//                    revisits the main galleries 7 times (the paper's Table III)
//
// Same name + same options (seed included) → the same scenario, bit for bit.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/sim/camera_renderer.hpp"
#include "lvi/sim/imu_model.hpp"
#include "lvi/sim/lidar_model.hpp"
#include "lvi/sim/trajectory.hpp"
#include "lvi/sim/world.hpp"
#include "lvi/vision/camera_model.hpp"

namespace lvi::sim {

// Sensors of a scenario. Time offsets: a sensor's reported stamp = true time + offset [s]
// (the IMU's offset lives in imu.time_offset). Ground truth is always at the true time.
struct SensorSuite {
  bool enable_imu = true;
  bool enable_lidar = true;
  bool enable_camera = true;

  ImuModelConfig imu;                 // rate, noise, gravity, saturation, time offset
  LidarModel lidar = LidarModel::vlp16();  // sweep rate = 1 / lidar.sweep_period_s
  vision::CameraIntrinsics camera;    // width/height/fx/.../distortion
  RenderOptions render;               // exposure, noise, sky
  double camera_rate_hz = 20.0;       // [Hz] (10–30 typical)
  double exposure_amplitude = 0.0;    // relative auto-exposure swing: gain 1 + A sin(2π t / P)
  double exposure_period = 10.0;      // [s] P

  SE3d T_imu_lidar;                   // p_imu = T_imu_lidar · p_lidar
  SE3d T_imu_cam;                     // p_imu = T_imu_cam · p_cam (camera x right, y down, z fwd)
  double lidar_time_offset = 0.0;     // [s]
  double camera_time_offset = 0.0;    // [s]

  Status validate() const;
};

struct Scenario {
  std::string name;
  std::string description;
  std::uint64_t seed = 0;
  std::shared_ptr<const World> world;            // built
  std::shared_ptr<const Trajectory> trajectory;  // of the IMU frame, in world
  SensorSuite sensors;
  double t_start = 0.0;  // [s] simulated interval (true time), within the trajectory's span
  double t_end = 0.0;

  double duration() const { return t_end - t_start; }
  // Ground-truth poses of the sensors at true time t.
  SE3d T_world_imu(double t) const { return trajectory->T_world_imu(t); }
  SE3d T_world_lidar(double t) const { return trajectory->T_world_imu(t) * sensors.T_imu_lidar; }
  SE3d T_world_cam(double t) const { return trajectory->T_world_imu(t) * sensors.T_imu_cam; }
};

struct ScenarioOptions {
  std::uint64_t seed = 1;
  double duration = 0.0;           // [s] 0: the scenario's whole trajectory; else at most this
  std::string trajectory_path;     // from_trajectory: KITTI pose file (times: see
                                   // KittiTrajectoryOptions::times_path)
  std::string lidar;               // "": the scenario's; or vlp16 | hdl64e | os1_64 | os1_128 | avia
  double imu_rate_hz = 0.0;        // 0: the scenario's (200 Hz)
  double camera_rate_hz = 0.0;     // 0: the scenario's
  int camera_width = 0;            // 0: the scenario's; else the image is width × (3/4 width)
  bool noise_free = false;         // IMU, LiDAR and camera without any noise or bias
  double lidar_time_offset = 0.0;  // [s] added to the scenario's (0)
  double camera_time_offset = 0.0; // [s]
  double imu_time_offset = 0.0;    // [s]

  Status validate() const;
};

// The scenario `name` (see the table above). Errors: unknown name (the message lists the known
// ones), bad options, from_trajectory without a readable trajectory file.
Expected<Scenario> makeScenario(const std::string& name, const ScenarioOptions& options = {});

// The names makeScenario() knows, in the order of the table above.
std::vector<std::string> scenarioNames();

// A LiDAR model by short name (vlp16, hdl64e, os1_64, os1_128, avia); NotFound otherwise.
Expected<LidarModel> lidarModelByName(const std::string& name);

}  // namespace lvi::sim
