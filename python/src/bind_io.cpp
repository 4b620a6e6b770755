// lvi_slam.io: PLY/PCD clouds, TUM/KITTI trajectories, dataset readers (KITTI, KITTI raw, MulRan,
// EuRoC) as an iterator of (kind, dict) events.
#include <cstring>
#include <memory>
#include <variant>

#include "common.hpp"
#include "lvi/io/dataset_source.hpp"
#include "lvi/io/pcd.hpp"
#include "lvi/io/ply.hpp"
#include "lvi/io/trajectory_io.hpp"

namespace lvi::python {
namespace {

py::array_t<std::uint8_t> imageToArray(const GrayImage& img) {
  py::array_t<std::uint8_t> a({static_cast<py::ssize_t>(img.height), static_cast<py::ssize_t>(img.width)});
  if (!img.data.empty()) std::memcpy(a.mutable_data(), img.data.data(), img.data.size());
  return a;
}

py::tuple eventToPython(const io::SensorEvent& ev) {
  py::dict d;
  if (const auto* s = std::get_if<ImuSample>(&ev)) {
    d["stamp"] = s->stamp;
    d["gyro"] = Eigen::Vector3d(s->gyro_imu);
    d["acc"] = Eigen::Vector3d(s->acc_imu);
    return py::make_tuple("imu", d);
  }
  if (const auto* c = std::get_if<PointCloud>(&ev)) return py::make_tuple("lidar", cloudToDict(*c));
  if (const auto* f = std::get_if<io::CameraFrame>(&ev)) {
    d["stamp"] = f->image.stamp;
    d["camera_id"] = f->camera_id;
    d["image"] = imageToArray(f->image);
    return py::make_tuple("image", d);
  }
  if (const auto* g = std::get_if<io::GroundTruthPose>(&ev)) {
    d["stamp"] = g->stamp;
    d["T_world_body"] = poseToArray(g->T_world_body);
    return py::make_tuple("ground_truth", d);
  }
  const auto& fix = std::get<io::GnssFix>(ev);
  d["stamp"] = fix.stamp;
  d["latitude_deg"] = fix.latitude_deg;
  d["longitude_deg"] = fix.longitude_deg;
  d["altitude_m"] = fix.altitude_m;
  d["covariance"] = Eigen::Matrix3d(fix.covariance);
  return py::make_tuple("gnss", d);
}

// A DatasetSource as a Python iterator.
struct PyDataset {
  std::unique_ptr<io::DatasetSource> source;
  py::object next() {
    auto ev = unwrap(source->next());
    if (!ev) throw py::stop_iteration();
    return eventToPython(*ev);
  }
};

}  // namespace

void bindIo(py::module_& m) {
  m.def("read_ply", [](const std::string& path) { return cloudToDict(unwrap(io::readPly(path))); }, py::arg("path"),
        "Reads a PLY cloud: dict(stamp, xyz (N,3) float32, intensity, time, ring).");
  m.def("read_pcd", [](const std::string& path) { return cloudToDict(unwrap(io::readPcd(path))); }, py::arg("path"),
        "Reads a PCD cloud (ascii, binary, binary_compressed): same dict as read_ply.");
  m.def(
      "write_ply",
      [](const std::string& path, const ArrayF& xyz, const py::object& intensity, const py::object& time,
         const py::object& ring, double stamp, bool binary) {
        io::PlyWriteOptions o;
        o.binary = binary;
        check(io::writePly(path, cloudFromArrays(stamp, xyz, intensity, time, ring), o));
      },
      py::arg("path"), py::arg("xyz"), py::arg("intensity") = py::none(), py::arg("time") = py::none(),
      py::arg("ring") = py::none(), py::arg("stamp") = 0.0, py::arg("binary") = true);
  m.def(
      "write_pcd",
      [](const std::string& path, const ArrayF& xyz, const py::object& intensity, const py::object& time,
         const py::object& ring, double stamp) {
        check(io::writePcd(path, cloudFromArrays(stamp, xyz, intensity, time, ring)));
      },
      py::arg("path"), py::arg("xyz"), py::arg("intensity") = py::none(), py::arg("time") = py::none(),
      py::arg("ring") = py::none(), py::arg("stamp") = 0.0);

  m.def(
      "read_tum_trajectory",
      [](const std::string& path) {
        auto t = unwrap(io::readTumTrajectory(path));
        py::array_t<double> stamps(static_cast<py::ssize_t>(t.size()));
        std::vector<SE3d> poses;
        for (std::size_t i = 0; i < t.size(); ++i) {
          stamps.mutable_at(static_cast<py::ssize_t>(i)) = t[i].stamp;
          poses.push_back(t[i].T_world_body);
        }
        return py::make_tuple(stamps, posesToArray(poses));
      },
      py::arg("path"), "TUM trajectory → (stamps (N,), T_world_body (N,4,4)).");
  m.def(
      "write_tum_trajectory",
      [](const std::string& path, const ArrayD& stamps, const ArrayD& poses) {
        const auto s = vectorFromArray(stamps, "stamps");
        const auto p = posesFromArray(poses);
        if (s.size() != p.size()) invalid("stamps and poses differ in length");
        std::vector<io::StampedPose> t(s.size());
        for (std::size_t i = 0; i < s.size(); ++i) t[i] = {s[i], p[i]};
        check(io::writeTumTrajectory(path, t));
      },
      py::arg("path"), py::arg("stamps"), py::arg("poses"));
  m.def(
      "read_kitti_poses", [](const std::string& path) { return posesToArray(unwrap(io::readKittiPoses(path))); },
      py::arg("path"), "KITTI pose file → T_world_body (N,4,4).");
  m.def(
      "write_kitti_poses",
      [](const std::string& path, const ArrayD& poses) { check(io::writeKittiPoses(path, posesFromArray(poses))); },
      py::arg("path"), py::arg("poses"));
  m.def(
      "read_times_file",
      [](const std::string& path) {
        auto t = unwrap(io::readTimesFile(path));
        return py::array_t<double>(static_cast<py::ssize_t>(t.size()), t.data());
      },
      py::arg("path"));

  py::class_<PyDataset>(m, "Dataset", "A recorded sequence as an iterator of (kind, dict) events, in time order")
      .def("__iter__", [](PyDataset& d) -> PyDataset& { return d; })
      .def("__next__", &PyDataset::next)
      .def_property_readonly("T_imu_lidar", [](const PyDataset& d) { return poseToArray(d.source->rig().T_imu_lidar); })
      .def_property_readonly("T_imu_cam", [](const PyDataset& d) { return poseToArray(d.source->rig().T_imu_cam); })
      .def("stats", [](const PyDataset& d) {
        const auto s = d.source->stats();
        py::dict r;
        r["events"] = s.events;
        r["dropped_lines"] = s.dropped_lines;
        r["dropped_out_of_order"] = s.dropped_out_of_order;
        r["dropped_points"] = s.dropped_points;
        r["notes"] = s.notes;
        return r;
      });
  m.def(
      "open_dataset",
      [](const std::string& format, const std::string& path, const std::string& sequence, bool images, bool lidar,
         bool imu, bool ground_truth) {
        io::OpenOptions o;
        o.sequence = sequence;
        o.images = images;
        o.lidar = lidar;
        o.imu = imu;
        o.ground_truth = ground_truth;
        const auto f = unwrap(io::parseDatasetFormat(format));
        return PyDataset{unwrap(io::open(f, path, o))};
      },
      py::arg("format"), py::arg("path"), py::arg("sequence") = "00", py::arg("images") = true,
      py::arg("lidar") = true, py::arg("imu") = true, py::arg("ground_truth") = true,
      "Opens a dataset folder: format 'kitti' | 'kitti-raw' | 'mulran' | 'euroc'. Iterate it for "
      "('imu'|'lidar'|'image'|'ground_truth'|'gnss', dict) events.");
}

}  // namespace lvi::python
