// lvi_slam.LviSlamConfig / LviSlam: the facade (lvi/lvi_slam.hpp). Built when lvi::slam is;
// otherwise lvi_slam.HAVE_SLAM is False. No Python callbacks: outputs are polled.
#include "common.hpp"

#if LVI_PYTHON_WITH_SLAM
#include <cstring>
#include "lvi/lvi_slam.hpp"
#endif

namespace lvi::python {

#if LVI_PYTHON_WITH_SLAM
namespace {

#define LVI_SLAM_PROP(cls, name, expr, doc)                                              \
  cls.def_property(                                                                      \
      name, [](const LviSlamConfig& c) { return c.expr; },                               \
      [](LviSlamConfig& c, decltype(LviSlamConfig{}.expr) v) { c.expr = v; }, doc)

py::dict stateDict(const SlamState& s) {
  py::dict d;
  d["stamp"] = s.stamp;
  d["T_world_imu"] = poseToArray(s.T_world_imu);
  d["v_world"] = Eigen::Vector3d(s.v_world);
  d["bias_gyro"] = Eigen::Vector3d(s.bias_gyro);
  d["bias_acc"] = Eigen::Vector3d(s.bias_acc);
  d["pose_covariance"] = Eigen::Matrix<double, 6, 6>(s.pose_covariance);
  d["health"] = toString(s.health);
  d["T_world_odom"] = poseToArray(s.T_world_odom);
  d["relocalised"] = s.relocalised;
  return d;
}

py::dict sensorDict(const SensorCounters& c) {
  py::dict d;
  d["received"] = c.received;
  d["processed"] = c.processed;
  d["late"] = c.late;
  d["invalid"] = c.invalid;
  d["rejected"] = c.rejected;
  d["disabled"] = c.disabled;
  return d;
}

}  // namespace

void bindSlam(py::module_& m) {
  m.attr("HAVE_SLAM") = true;
  py::class_<LviSlamConfig> cfg(m, "LviSlamConfig", "The facade's configuration (defaults as in C++)");
  cfg.def(py::init<>())
      .def_property(
          "lio", [](const LviSlamConfig& c) { return c.lio; }, [](LviSlamConfig& c, const LioConfig& l) { c.lio = l; },
          "the front end's LioConfig (a copy: modify it, then assign it back)")
      .def("validate", [](const LviSlamConfig& c) { check(c.validate()); });
  LVI_SLAM_PROP(cfg, "enable_lidar_update", enable_lidar_update, "");
  LVI_SLAM_PROP(cfg, "enable_backend", enable_backend, "pose graph over keyframes");
  LVI_SLAM_PROP(cfg, "enable_loop_closure", enable_loop_closure, "needs a detector (none from Python yet)");
  LVI_SLAM_PROP(cfg, "threaded", threaded, "back end on a worker thread; False: deterministic, inline");
  LVI_SLAM_PROP(cfg, "keyframe_distance", keyframes.distance, "[m]");
  LVI_SLAM_PROP(cfg, "keyframe_angle", keyframes.angle, "[rad]");
  LVI_SLAM_PROP(cfg, "keyframe_cloud_voxel", keyframes.cloud_voxel, "[m]");
  LVI_SLAM_PROP(cfg, "reorder_window", sync.reorder_window, "[s]");
  LVI_SLAM_PROP(cfg, "lidar_time_offset", sync.lidar_time_offset, "[s]");
  LVI_SLAM_PROP(cfg, "camera_time_offset", sync.camera_time_offset, "[s]");

  using Guard = py::call_guard<py::gil_scoped_release>;
  py::class_<LviSlam>(m, "LviSlam", "The SLAM facade: add IMU / LiDAR / images, read poses and the map back")
      .def(py::init([](const LviSlamConfig& c) { return unwrap(LviSlam::create(c)); }), py::arg("config") = LviSlamConfig())
      .def(
          "add_imu",
          [](LviSlam& s, double stamp, const Eigen::Vector3d& gyro, const Eigen::Vector3d& acc) {
            const ImuSample sample{stamp, gyro, acc};
            Status st;
            {
              py::gil_scoped_release release;
              st = s.addImu(sample);
            }
            check(st);
          },
          py::arg("stamp"), py::arg("gyro"), py::arg("acc"))
      .def(
          "add_lidar",
          [](LviSlam& s, double stamp, const ArrayF& xyz, const py::object& time, const py::object& intensity) {
            const PointCloud c = cloudFromArrays(stamp, xyz, intensity, time, py::none());
            Status st;
            {
              py::gil_scoped_release release;
              st = s.addLidar(c);
            }
            check(st);
          },
          py::arg("stamp"), py::arg("xyz"), py::arg("time") = py::none(), py::arg("intensity") = py::none(),
          "One sweep: stamp [s] of its start, xyz (N,3) in the LiDAR frame, per-point time offsets [s].")
      .def(
          "add_image",
          [](LviSlam& s, double stamp, const py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>& img) {
            if (img.ndim() != 2) invalid("image must be a 2-D uint8 array (grey)");
            GrayImage g(static_cast<int>(img.shape(1)), static_cast<int>(img.shape(0)));
            g.stamp = stamp;
            std::memcpy(g.data.data(), img.data(), g.data.size());
            Status st;
            {
              py::gil_scoped_release release;
              st = s.addImage(g);
            }
            check(st);
          },
          py::arg("stamp"), py::arg("image"))
      .def("flush", [](LviSlam& s) {
        Status st;
        {
          py::gil_scoped_release release;
          st = s.flush();
        }
        check(st);
      })
      .def("shutdown", &LviSlam::shutdown, py::arg("discard_pending") = false, Guard())
      .def("current_state", [](const LviSlam& s) { return stateDict(s.currentState()); })
      .def(
          "trajectory",
          [](const LviSlam& s) {
            const auto t = s.trajectory();
            py::array_t<double> stamps(static_cast<py::ssize_t>(t.size()));
            std::vector<SE3d> poses;
            for (std::size_t i = 0; i < t.size(); ++i) {
              stamps.mutable_at(static_cast<py::ssize_t>(i)) = t[i].stamp;
              poses.push_back(t[i].T_world_body);
            }
            return py::make_tuple(stamps, posesToArray(poses));
          },
          "Every processed sweep: (stamps (N,), T_world_imu (N,4,4)), corrected by the back end.")
      .def(
          "global_map",
          [](const LviSlam& s, double voxel) {
            const auto p = unwrap(s.globalMap(voxel));
            py::array_t<float> a({static_cast<py::ssize_t>(p.size()), py::ssize_t{3}});
            auto v = a.mutable_unchecked<2>();
            for (std::size_t i = 0; i < p.size(); ++i)
              for (int k = 0; k < 3; ++k) v(static_cast<py::ssize_t>(i), k) = p[i][k];
            return a;
          },
          py::arg("voxel_size") = 0.25, "Keyframe clouds in world (N,3) float32, voxel-downsampled [m].")
      .def("keyframes",
           [](const LviSlam& s) {
             py::list out;
             for (const auto& k : s.keyframes()) {
               py::dict d;
               d["id"] = k.id;
               d["stamp"] = k.stamp;
               d["T_odom_imu"] = poseToArray(k.T_odom_imu);
               d["T_world_imu"] = poseToArray(k.T_world_imu);
               d["loaded"] = k.loaded;
               out.append(d);
             }
             return out;
           })
      .def("counters",
           [](const LviSlam& s) {
             const auto c = s.counters();
             py::dict d;
             d["imu"] = sensorDict(c.imu);
             d["lidar"] = sensorDict(c.lidar);
             d["image"] = sensorDict(c.image);
             d["sweeps"] = c.sweeps;
             d["sweeps_updated"] = c.sweeps_updated;
             d["keyframes"] = c.keyframes;
             d["loops_proposed"] = c.loops_proposed;
             d["loops_accepted"] = c.loops_accepted;
             d["backend_runs"] = c.backend_runs;
             d["backend_failures"] = c.backend_failures;
             return d;
           })
      .def("save_map", [](const LviSlam& s, const std::string& path) { check(s.saveMap(path)); }, py::arg("path"))
      .def("load_map", [](LviSlam& s, const std::string& path) { check(s.loadMap(path)); }, py::arg("path"));
}
#else
void bindSlam(py::module_& m) { m.attr("HAVE_SLAM") = false; }
#endif

}  // namespace lvi::python
