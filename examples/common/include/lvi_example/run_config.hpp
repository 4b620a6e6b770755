// The examples' run configuration and its YAML form (parsed here, in the examples, never in the
// library: the library takes config structs). docs/usage.md documents the schema; the files in
// examples/configs/ are complete examples.
//
//   auto cfg = lvi::example::loadRunConfigFile("examples/configs/vlp16.yaml");
//   if (!cfg) { fprintf(stderr, "%s\n", cfg.status().toString().c_str()); }
//
// parseRunConfigYaml() never throws and never exits: every problem (YAML syntax, an unknown key,
// a value of the wrong type, a non-finite number, a config that fails validate()) is a Status that
// names the key ("registration.point_sigma: expects a number, got 'abc'").
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/lio/lio_odometry.hpp"

namespace lvi::example {

// Which parts of the system run (the paper's modules). What the build does not have is reported
// by the binaries, never faked.
struct ModuleSwitches {
  bool imu = true;           // false: LiDAR-only odometry (constant-velocity prediction)
  bool lidar = true;         // false: no LiDAR updates (VIO only, needs the vision module)
  bool vision = true;        // the visual update (where the build and the data have a camera)
  bool backend = true;       // keyframe pose graph (where built)
  bool loop_closure = true;  // loop detection and closure (needs the back end)
};

struct RunConfig {
  std::string name;     // free text, printed in the summary
  LioConfig lio;        // odometry: IMU model, extrinsic T_imu_lidar, preprocessing, map, filter
  ModuleSwitches modules;
  std::string lidar_model;  // simulator LiDAR (vlp16 hdl64e os1_64 os1_128 avia), "" = scenario's

  // What the file set explicitly (the rest comes from the dataset's calibration or the defaults).
  bool has_T_imu_lidar = false;
  bool has_T_imu_cam = false;
  bool has_imu_noise = false;  // any of the four IMU noise densities
  SE3d T_imu_cam;              // used when has_T_imu_cam
  // The camera section (docs/usage.md "camera"): lio.vision holds the update's parameters; its
  // intrinsics and time offset replace the simulator's / dataset's only where the file gave them.
  bool has_camera_intrinsics = false;   // camera.intrinsics (all of width height fx fy cx cy)
  bool has_camera_time_offset = false;  // camera.time_offset
  int sim_camera_width = 0;             // [px] simulator camera width (0: the scenario's)
  double sim_camera_rate_hz = 0.0;      // [Hz] simulator camera rate (0: the scenario's)

  Status validate() const;
};

// Parses a YAML document into `base` (keys absent from the text keep base's values).
// Size limit: 1 MiB. Errors: ParseError (syntax, unknown key, wrong type, out-of-range value)
// or the InvalidArgument of RunConfig::validate().
Expected<RunConfig> parseRunConfigYaml(std::string_view text, const RunConfig& base);
Expected<RunConfig> parseRunConfigYaml(std::string_view text);

// Reads and parses a file (IoError when it cannot be read; errors are prefixed with the path).
Expected<RunConfig> loadRunConfigFile(const std::filesystem::path& path, const RunConfig& base = {});

}  // namespace lvi::example
