// The lvi_slam Python module (pybind11): io, sim, eval, LioOdometry, LviSlam, viewer.
// Library errors (lvi::Status) become Python exceptions whose message is Status::toString():
// lvi_slam.Error (RuntimeError) and its subclasses InvalidArgumentError (also a ValueError) and
// NotFoundError (also a FileNotFoundError).
#include "common.hpp"

#include <cmath>

namespace lvi::python {

SE3d poseFromArray(const ArrayD& a, const char* what) {
  if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4)
    invalid(std::string(what) + " must be a (4, 4) array");
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = a.at(r, c);
  if (!T.allFinite()) invalid(std::string(what) + " is not finite");
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-3 || R.determinant() < 0.0)
    invalid(std::string(what) + ": the 3x3 block is not a rotation");
  return SE3d(Eigen::Quaterniond(R).normalized(), T.topRightCorner<3, 1>());
}

py::array_t<double> poseToArray(const SE3d& T) {
  py::array_t<double> out({4, 4});
  auto v = out.mutable_unchecked<2>();
  const Eigen::Matrix4d M = T.matrix();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) v(r, c) = M(r, c);
  return out;
}

std::vector<SE3d> posesFromArray(const ArrayD& a, const char* what) {
  if (a.ndim() != 3 || a.shape(1) != 4 || a.shape(2) != 4) invalid(std::string(what) + " must be an (N, 4, 4) array");
  std::vector<SE3d> out;
  out.reserve(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    ArrayD one({4, 4});
    auto o = one.mutable_unchecked<2>();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) o(r, c) = a.at(i, r, c);
    out.push_back(poseFromArray(one, (std::string(what) + "[" + std::to_string(i) + "]").c_str()));
  }
  return out;
}

py::array_t<double> posesToArray(const std::vector<SE3d>& poses) {
  py::array_t<double> out({static_cast<py::ssize_t>(poses.size()), py::ssize_t{4}, py::ssize_t{4}});
  auto v = out.mutable_unchecked<3>();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Matrix4d M = poses[i].matrix();
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) v(static_cast<py::ssize_t>(i), r, c) = M(r, c);
  }
  return out;
}

std::vector<Eigen::Vector3d> points3dFromArray(const ArrayD& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3) invalid(std::string(what) + " must be an (N, 3) array");
  std::vector<Eigen::Vector3d> out(static_cast<std::size_t>(a.shape(0)));
  auto v = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) out[static_cast<std::size_t>(i)] = {v(i, 0), v(i, 1), v(i, 2)};
  return out;
}

py::array_t<double> points3dToArray(const std::vector<Eigen::Vector3d>& p) {
  py::array_t<double> out({static_cast<py::ssize_t>(p.size()), py::ssize_t{3}});
  auto v = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < p.size(); ++i)
    for (int k = 0; k < 3; ++k) v(static_cast<py::ssize_t>(i), k) = p[i][k];
  return out;
}

std::vector<double> vectorFromArray(const ArrayD& a, const char* what) {
  if (a.ndim() != 1) invalid(std::string(what) + " must be a 1-D array");
  return std::vector<double>(a.data(), a.data() + a.shape(0));
}

py::dict cloudToDict(const PointCloud& c) {
  const auto n = static_cast<py::ssize_t>(c.size());
  py::array_t<float> xyz({n, py::ssize_t{3}});
  py::array_t<float> intensity(n), time(n);
  py::array_t<std::uint16_t> ring(n);
  auto X = xyz.mutable_unchecked<2>();
  auto I = intensity.mutable_unchecked<1>();
  auto T = time.mutable_unchecked<1>();
  auto R = ring.mutable_unchecked<1>();
  for (py::ssize_t i = 0; i < n; ++i) {
    const LidarPoint& p = c.points[static_cast<std::size_t>(i)];
    X(i, 0) = p.p.x(); X(i, 1) = p.p.y(); X(i, 2) = p.p.z();
    I(i) = p.intensity; T(i) = p.time; R(i) = p.ring;
  }
  py::dict d;
  d["stamp"] = c.stamp;
  d["xyz"] = xyz;
  d["intensity"] = intensity;
  d["time"] = time;
  d["ring"] = ring;
  return d;
}

PointCloud cloudFromArrays(double stamp, const ArrayF& xyz, const py::object& intensity, const py::object& time,
                           const py::object& ring) {
  if (xyz.ndim() != 2 || xyz.shape(1) != 3) invalid("xyz must be an (N, 3) array");
  const auto n = xyz.shape(0);
  auto column = [&](const py::object& o, const char* name) -> std::vector<float> {
    if (o.is_none()) return std::vector<float>(static_cast<std::size_t>(n), 0.0f);
    ArrayF a = py::cast<ArrayF>(o);
    if (a.ndim() != 1 || a.shape(0) != n)
      invalid(std::string(name) + " must be a 1-D array with one value per point (" + std::to_string(n) + ")");
    return std::vector<float>(a.data(), a.data() + n);
  };
  const auto I = column(intensity, "intensity");
  const auto T = column(time, "time");
  const auto R = column(ring, "ring");
  PointCloud c;
  c.stamp = stamp;
  c.points.resize(static_cast<std::size_t>(n));
  auto X = xyz.unchecked<2>();
  for (py::ssize_t i = 0; i < n; ++i) {
    LidarPoint& p = c.points[static_cast<std::size_t>(i)];
    p.p = {X(i, 0), X(i, 1), X(i, 2)};
    p.intensity = I[static_cast<std::size_t>(i)];
    p.time = T[static_cast<std::size_t>(i)];
    const float r = R[static_cast<std::size_t>(i)];
    if (!(r >= 0.0f && r <= 65535.0f)) invalid("ring values must be in [0, 65535]");
    p.ring = static_cast<std::uint16_t>(r);
  }
  return c;
}

}  // namespace lvi::python

PYBIND11_MODULE(lvi_slam, m) {
  namespace py = pybind11;
  using namespace lvi::python;
  m.doc() = "lvi_slam: LiDAR-inertial-visual SLAM (Python bindings; docs/python.md)";
  static py::exception<StatusError> error(m, "Error", PyExc_RuntimeError);
  // Leaked on purpose: the types live as long as the interpreter (no decref after finalisation).
  static PyObject* invalid_error = PyErr_NewException(
      "lvi_slam.InvalidArgumentError", py::make_tuple(error, py::handle(PyExc_ValueError)).ptr(), nullptr);
  static PyObject* not_found_error = PyErr_NewException(
      "lvi_slam.NotFoundError", py::make_tuple(error, py::handle(PyExc_FileNotFoundError)).ptr(), nullptr);
  m.attr("InvalidArgumentError") = py::handle(invalid_error);
  m.attr("NotFoundError") = py::handle(not_found_error);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const StatusError& e) {
      PyObject* type = error.ptr();
      if (e.code == lvi::StatusCode::kInvalidArgument) type = invalid_error;
      else if (e.code == lvi::StatusCode::kNotFound) type = not_found_error;
      PyErr_SetString(type, e.what());
    }
  });
  m.attr("__version__") = "0.1.0";

  auto io = m.def_submodule("io", "dataset readers, trajectories, PLY/PCD clouds");
  bindIo(io);
  auto sim = m.def_submodule("sim", "the simulator: scenarios, sensor events, ground truth");
  bindSim(sim);
  auto ev = m.def_submodule("eval", "trajectory metrics: ATE, RPE, KITTI segment errors");
  bindEval(ev);
  bindLio(m);
  auto viewer = m.def_submodule("viewer", "self-contained HTML viewer pages");
  bindViewer(viewer);
  bindSlam(m);
}
