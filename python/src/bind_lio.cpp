// lvi_slam.LioConfig / LioOdometry: the LiDAR-inertial odometry front end, one sweep at a time.
#include "common.hpp"
#include "lvi/lio/lio_odometry.hpp"

namespace lvi::python {
namespace {

// Binds a field reached through a member path as a read/write property.
#define LVI_PROP(cls, name, expr, doc)                                                  \
  cls.def_property(                                                                     \
      name, [](const LioConfig& c) { return c.expr; },                                  \
      [](LioConfig& c, decltype(LioConfig{}.expr) v) { c.expr = v; }, doc)

py::dict frameDict(const LioFrame& f) {
  py::dict d;
  d["stamp_end"] = f.stamp_end;
  d["T_world_imu"] = poseToArray(f.T_world_imu);
  d["pose_covariance"] = Eigen::Matrix<double, 6, 6>(f.pose_covariance);
  d["initialising"] = f.initialising;
  d["updated"] = f.updated;
  d["converged"] = f.converged;
  d["iterations"] = f.iterations;
  d["map_points"] = f.map_points;
  return d;
}

}  // namespace

void bindLio(py::module_& m) {
  py::class_<LioConfig> cfg(m, "LioConfig", "LioOdometry's configuration (defaults as in C++; units SI)");
  cfg.def(py::init<>())
      .def_property(
          "mode", [](const LioConfig& c) { return c.mode == OdometryMode::kLio ? "lio" : "lidar_only"; },
          [](LioConfig& c, const std::string& v) {
            if (v == "lio") c.mode = OdometryMode::kLio;
            else if (v == "lidar_only") c.mode = OdometryMode::kLidarOnly;
            else invalid("mode must be 'lio' or 'lidar_only', not '" + v + "'");
          },
          "'lio' (IMU + LiDAR) or 'lidar_only' (constant-velocity prediction)")
      .def_property(
          "T_imu_lidar", [](const LioConfig& c) { return poseToArray(c.T_imu_lidar); },
          [](LioConfig& c, const ArrayD& T) { c.T_imu_lidar = poseFromArray(T, "T_imu_lidar"); },
          "extrinsic (4,4): p_imu = T_imu_lidar · p_lidar")
      .def("validate", [](const LioConfig& c) { check(c.validate()); }, "Raises with what is wrong.");
  LVI_PROP(cfg, "deskew", deskew, "undistort each sweep");
  LVI_PROP(cfg, "voxel_size", preprocess.voxel_size, "[m] sweep downsampling voxel");
  LVI_PROP(cfg, "min_range", preprocess.min_range, "[m] blind zone");
  LVI_PROP(cfg, "max_range", preprocess.max_range, "[m]");
  LVI_PROP(cfg, "map_voxel_size", map.voxel_size, "[m] local map voxel");
  LVI_PROP(cfg, "map_max_distance", map.max_distance, "[m] local map radius");
  LVI_PROP(cfg, "point_sigma", scan_to_map.point_sigma, "[m] point-to-plane residual sigma");
  LVI_PROP(cfg, "range_bearing_noise", scan_to_map.range_bearing_noise, "per-point sigma from range and bearing");
  LVI_PROP(cfg, "max_iterations", filter.max_iterations, "iterated-update iterations per sweep");
  LVI_PROP(cfg, "gyro_noise_density", imu.gyro_noise_density, "[rad/s/sqrt(Hz)]");
  LVI_PROP(cfg, "acc_noise_density", imu.acc_noise_density, "[m/s^2/sqrt(Hz)]");
  LVI_PROP(cfg, "gyro_bias_random_walk", imu.gyro_bias_random_walk, "[rad/s^2/sqrt(Hz)]");
  LVI_PROP(cfg, "acc_bias_random_walk", imu.acc_bias_random_walk, "[m/s^3/sqrt(Hz)]");

  py::class_<LioOdometry>(m, "LioOdometry", "LiDAR-inertial odometry (lvi/lio/lio_odometry.hpp)")
      .def(py::init([](const LioConfig& c) { return unwrap(LioOdometry::create(c)); }), py::arg("config") = LioConfig())
      .def(
          "add_imu",
          [](LioOdometry& o, double stamp, const Eigen::Vector3d& gyro, const Eigen::Vector3d& acc) {
            check(o.addImu(ImuSample{stamp, gyro, acc}));
          },
          py::arg("stamp"), py::arg("gyro"), py::arg("acc"), "One IMU sample: stamp [s], gyro [rad/s], acc [m/s^2].")
      .def(
          "add_lidar",
          [](LioOdometry& o, double stamp, const ArrayF& xyz, const py::object& time, const py::object& intensity) {
            return frameDict(unwrap(o.addLidar(cloudFromArrays(stamp, xyz, intensity, time, py::none()))));
          },
          py::arg("stamp"), py::arg("xyz"), py::arg("time") = py::none(), py::arg("intensity") = py::none(),
          "One sweep: stamp [s] of its start, xyz (N,3) LiDAR frame, per-point time offsets [s]. Returns the frame.")
      .def_property_readonly("initialized", &LioOdometry::initialized)
      .def_property_readonly("time", &LioOdometry::time)
      .def_property_readonly("pose", [](const LioOdometry& o) { return poseToArray(o.pose()); }, "T_world_imu (4,4)")
      .def("map_points", [](const LioOdometry& o) { return points3dToArray(o.map().points()); },
           "The local voxel map's points (N,3) in world [m].")
      .def_property_readonly("counters", [](const LioOdometry& o) {
        py::dict d;
        d["imu_rejected"] = o.counters().imu_rejected;
        d["sweeps_rejected"] = o.counters().sweeps_rejected;
        d["updates_skipped"] = o.counters().updates_skipped;
        d["updates_failed"] = o.counters().updates_failed;
        return d;
      });
}

}  // namespace lvi::python
