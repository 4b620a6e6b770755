// EuRoC MAV (ASL folder format): mav0/imu0/data.csv, mav0/cam0/data.csv + data/<ns>.png,
// mav0/state_groundtruth_estimate0/data.csv, mav0/leica0/data.csv and each folder's sensor.yaml.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/imu_sample.hpp"
#include "lvi/core/log.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/io/dataset_source.hpp"
#include "lvi/io/dataset_writer.hpp"
#include "lvi/io/sensor_rig.hpp"

namespace lvi::io {

// The IMU log: "#timestamp [ns], w_RS_S_x y z [rad/s], a_RS_S_x y z [m/s^2]". Timestamps may be
// integers or spreadsheet-damaged scientific notation ("1.40363657975856E+018", ~10 us
// resolution). Lines that do not hold 7 finite numbers are dropped and counted (with their line
// numbers); so are samples whose time does not increase (out of order, counted separately).
// '#' lines and empty lines are skipped without counting. A file with no valid sample, or that
// cannot be opened, is an error.
struct EurocImuLog {
  std::vector<ImuSample> samples;
  std::size_t malformed_lines = 0;
  std::vector<std::size_t> malformed_line_numbers;   // 1-based
  std::size_t out_of_order_lines = 0;
  std::vector<std::size_t> out_of_order_line_numbers;
  // "imu0/data.csv: 36820 samples; dropped 7 malformed lines (36822, ..., 36828)" — for the user.
  std::string report() const;
};
Expected<EurocImuLog> readEurocImu(const std::filesystem::path& csv, LogSink* log = nullptr);
Status writeEurocImu(const std::filesystem::path& csv, const std::vector<ImuSample>& samples);

// state_groundtruth_estimate0/data.csv: ns, p_RS_R xyz, q_RS wxyz, v_RS_R xyz, b_w xyz, b_a xyz.
struct EurocGroundTruth {
  double stamp = 0.0;                                 // [s]
  SE3d T_world_body = SE3d::identity();               // R = world (Leica/Vicon), S = body (IMU)
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d gyro_bias = Eigen::Vector3d::Zero();  // [rad/s]
  Eigen::Vector3d acc_bias = Eigen::Vector3d::Zero();   // [m/s^2]
};
// Malformed rows are ParseErrors naming file:line (ground truth is not silently thinned).
Expected<std::vector<EurocGroundTruth>> readEurocGroundTruth(const std::filesystem::path& csv);

// leica0/data.csv: ns, p_RS_R xyz (prism position, world frame).
struct StampedPosition {
  double stamp = 0.0;
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
};
Expected<std::vector<StampedPosition>> readEurocLeica(const std::filesystem::path& csv);

// cam0/data.csv: ns, filename.
struct EurocImageEntry {
  double stamp = 0.0;
  std::string filename;
};
Expected<std::vector<EurocImageEntry>> readEurocImageList(const std::filesystem::path& csv);

// The few sensor.yaml fields lvi_slam uses, read with a small dependency-free parser
// (top-level "key: value" scalars and [a, b, ...] lists, possibly spread over lines; T_BS's
// nested "data:" list). Absent fields stay at their defaults; `has_*` say which were found.
struct EurocSensorYaml {
  std::string sensor_type;
  SE3d T_body_sensor = SE3d::identity();  // T_BS: p_body = T_BS * p_sensor
  bool has_T_BS = false;
  double rate_hz = 0.0;
  // camera
  int width = 0, height = 0;
  std::string camera_model, distortion_model;
  std::vector<double> intrinsics;   // fu fv cu cv
  std::vector<double> distortion;   // k1 k2 p1 p2
  // imu
  double gyroscope_noise_density = 0.0, gyroscope_random_walk = 0.0;
  double accelerometer_noise_density = 0.0, accelerometer_random_walk = 0.0;
  bool has_noise = false;
  // Every top-level key with its raw text (lists joined), for fields not parsed above.
  std::map<std::string, std::string> raw;
};
Expected<EurocSensorYaml> readEurocSensorYaml(const std::filesystem::path& path);

// The source behind open(kEuroc, ...): imu0 (streamed line by line, with the same dropping and
// counting as readEurocImu), cam0 and cam1 (camera ids 0, 1) when their data.csv exist, and
// ground truth from state_groundtruth_estimate0/data.csv (body = IMU). rig(): T_imu_cam =
// T_BS(imu0)^-1 · T_BS(cam0), camera from cam0/sensor.yaml, camera1 and T_imu_cam1 likewise from
// cam1/sensor.yaml (when present), noise and rate from imu0/sensor.yaml; T_imu_lidar = identity
// (EuRoC has no LiDAR).
Expected<std::unique_ptr<DatasetSource>> openEuroc(const std::filesystem::path& dir,
                                                   const OpenOptions& options = {});

// Writes <dir>/mav0/{imu0,cam0,state_groundtruth_estimate0}/data.csv (+ cam0/data/<ns>.png) and
// each sensor.yaml (imu0: T_BS = I, rate, noise; cam0: T_BS = T_imu_cam, intrinsics,
// distortion), plus body.yaml. When rig.camera1 is set (fx != 0), also cam1/ (data.csv, data/<ns>.png
// from writeCameraImage(1, ...), sensor.yaml with T_BS = T_imu_cam1): a stereo pair as in EuRoC. Ground truth rows: velocity by central differences of the poses
// (one-sided at the ends), biases zero. LiDAR sweeps are ignored (counted): EuRoC has no LiDAR.
Expected<std::unique_ptr<DatasetWriter>> makeEurocWriter(const std::filesystem::path& dir,
                                                         const SensorRig& rig);

}  // namespace lvi::io
