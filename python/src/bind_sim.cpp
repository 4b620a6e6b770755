// lvi_slam.sim: run a simulator scenario from Python; events and ground truth as NumPy arrays.
#include <cstring>
#include <memory>
#include <optional>

#include "common.hpp"
#include "lvi/sim/scenario.hpp"
#include "lvi/sim/simulator.hpp"

namespace lvi::python {
namespace {

struct PySimulator {
  std::shared_ptr<sim::Scenario> scenario;
  std::optional<sim::Simulator> simulator;
  sim::SimEvent event;

  py::dict truthDict(const sim::SensorTruth& t) const {
    py::dict d;
    d["t_true"] = t.t_true;
    d["stamp"] = t.stamp;
    d["T_world_imu"] = poseToArray(t.T_world_imu);
    d["T_world_sensor"] = poseToArray(t.T_world_sensor);
    d["v_world"] = Eigen::Vector3d(t.v_world);
    d["gyro_bias"] = Eigen::Vector3d(t.gyro_bias);
    d["acc_bias"] = Eigen::Vector3d(t.acc_bias);
    return d;
  }

  // The next event as (kind, dict), or None at the end; errors raise.
  py::object next() {
    if (!simulator->next(&event)) {
      check(simulator->status());
      return py::none();
    }
    py::dict d;
    const char* kind = "imu";
    switch (event.type) {
      case sim::SimEvent::Type::kImu:
        d["stamp"] = event.imu.stamp;
        d["gyro"] = Eigen::Vector3d(event.imu.gyro_imu);
        d["acc"] = Eigen::Vector3d(event.imu.acc_imu);
        break;
      case sim::SimEvent::Type::kLidar:
        kind = "lidar";
        d = cloudToDict(event.cloud);
        break;
      case sim::SimEvent::Type::kCamera: {
        kind = "image";
        d["stamp"] = event.image.stamp;
        py::array_t<std::uint8_t> img({static_cast<py::ssize_t>(event.image.height),
                                       static_cast<py::ssize_t>(event.image.width)});
        if (!event.image.data.empty()) std::memcpy(img.mutable_data(), event.image.data.data(), event.image.data.size());
        d["image"] = img;
        break;
      }
    }
    d["event_time"] = event.time;  // ordering key (a sweep: its end)
    d["index"] = event.index;
    d["truth"] = truthDict(event.truth);
    return py::make_tuple(kind, d);
  }
};

}  // namespace

void bindSim(py::module_& m) {
  m.def("scenario_names", &sim::scenarioNames, "Names makeScenario() knows (parking, campus, ...).");
  py::class_<PySimulator>(m, "Simulator",
                          "A simulator scenario run: iterate it for ('imu'|'lidar'|'image', dict) events in time "
                          "order, or call run() to collect them as arrays. Deterministic from the seed.")
      .def(py::init([](const std::string& name, std::uint64_t seed, double duration, const std::string& lidar,
                       bool noise_free, bool imu, bool lidar_on, bool camera, int camera_width) {
             sim::ScenarioOptions o;
             o.seed = seed;
             o.duration = duration;
             o.lidar = lidar;
             o.noise_free = noise_free;
             o.camera_width = camera_width;
             auto s = std::make_shared<sim::Scenario>(unwrap(sim::makeScenario(name, o)));
             s->sensors.enable_imu = imu;
             s->sensors.enable_lidar = lidar_on;
             s->sensors.enable_camera = camera;
             PySimulator p;
             p.scenario = s;
             p.simulator.emplace(unwrap(sim::Simulator::create(s)));
             return p;
           }),
           py::arg("name"), py::arg("seed") = 1, py::arg("duration") = 0.0, py::arg("lidar") = "",
           py::arg("noise_free") = false, py::arg("imu") = true, py::arg("lidar_enabled") = true,
           py::arg("camera") = false, py::arg("camera_width") = 0)
      .def_property_readonly("name", [](const PySimulator& p) { return p.scenario->name; })
      .def_property_readonly("description", [](const PySimulator& p) { return p.scenario->description; })
      .def_property_readonly("t_start", [](const PySimulator& p) { return p.scenario->t_start; })
      .def_property_readonly("t_end", [](const PySimulator& p) { return p.scenario->t_end; })
      .def_property_readonly("T_imu_lidar", [](const PySimulator& p) { return poseToArray(p.scenario->sensors.T_imu_lidar); })
      .def_property_readonly("T_imu_cam", [](const PySimulator& p) { return poseToArray(p.scenario->sensors.T_imu_cam); })
      .def_property_readonly("imu_rate_hz", [](const PySimulator& p) { return p.scenario->sensors.imu.rate_hz; })
      .def_property_readonly("lidar_total", [](const PySimulator& p) { return p.simulator->lidarTotal(); })
      .def_property_readonly("imu_total", [](const PySimulator& p) { return p.simulator->imuTotal(); })
      .def_property_readonly("progress", [](const PySimulator& p) { return p.simulator->progress(); })
      .def("T_world_imu",
           [](const PySimulator& p, const ArrayD& t) -> py::object {
             if (t.ndim() == 0) return poseToArray(p.scenario->T_world_imu(*t.data()));
             std::vector<SE3d> out;
             for (double v : vectorFromArray(t, "t")) out.push_back(p.scenario->T_world_imu(v));
             return posesToArray(out);
           },
           py::arg("t"), "Ground-truth IMU pose(s) at true time(s) t [s]: (4,4) or (N,4,4).")
      .def("next", &PySimulator::next, "The next event as (kind, dict), or None at the end.")
      .def("__iter__", [](PySimulator& p) -> PySimulator& { return p; })
      .def("__next__",
           [](PySimulator& p) {
             py::object e = p.next();
             if (e.is_none()) throw py::stop_iteration();
             return e;
           })
      .def(
          "run",
          [](PySimulator& p) {
            std::vector<double> imu_t;
            std::vector<Eigen::Vector3d> gyro, acc;
            std::vector<SE3d> imu_gt;
            py::list lidar, images;
            while (true) {
              py::object e = p.next();
              if (e.is_none()) break;
              const auto kind = py::cast<std::string>(e.cast<py::tuple>()[0]);
              if (kind == "imu") {
                imu_t.push_back(p.event.imu.stamp);
                gyro.push_back(p.event.imu.gyro_imu);
                acc.push_back(p.event.imu.acc_imu);
                imu_gt.push_back(p.event.truth.T_world_imu);
              } else if (kind == "lidar") {
                lidar.append(e.cast<py::tuple>()[1]);
              } else {
                images.append(e.cast<py::tuple>()[1]);
              }
            }
            py::dict imu;
            imu["stamp"] = py::array_t<double>(static_cast<py::ssize_t>(imu_t.size()), imu_t.data());
            imu["gyro"] = points3dToArray(gyro);
            imu["acc"] = points3dToArray(acc);
            imu["T_world_imu"] = posesToArray(imu_gt);
            py::dict out;
            out["imu"] = imu;
            out["lidar"] = lidar;
            out["images"] = images;
            return out;
          },
          "Runs the rest of the scenario: dict(imu=dict(stamp (N,), gyro (N,3), acc (N,3), T_world_imu (N,4,4)), "
          "lidar=[cloud dicts with 'truth'], images=[...]).");
}

}  // namespace lvi::python
