// Shared helpers of the lvi_slam Python module: Status → Python exception, SE3 ↔ 4x4 arrays,
// point arrays ↔ PointCloud.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"

namespace lvi::python {

namespace py = pybind11;

// Thrown by the bindings and translated to lvi_slam.Error (a RuntimeError; ValueError for
// InvalidArgument, OSError-like FileNotFoundError for NotFound) carrying Status::toString().
struct StatusError : std::runtime_error {
  StatusError(const Status& s) : std::runtime_error(s.toString()), code(s.code()) {}  // NOLINT
  StatusCode code;
};

inline void check(const Status& s) {
  if (!s.ok()) throw StatusError(s);
}
template <typename T>
T unwrap(Expected<T>&& e) {
  if (!e.ok()) throw StatusError(e.status());
  return std::move(e).value();
}
inline void invalid(const std::string& message) { throw StatusError(Status::InvalidArgument(message)); }

using ArrayD = py::array_t<double, py::array::c_style | py::array::forcecast>;
using ArrayF = py::array_t<float, py::array::c_style | py::array::forcecast>;

// (4, 4) → SE3d; the rotation must be orthonormal to 1e-3 (then re-normalised).
SE3d poseFromArray(const ArrayD& a, const char* what = "pose");
py::array_t<double> poseToArray(const SE3d& T);
// (N, 4, 4) ↔ vector<SE3d>
std::vector<SE3d> posesFromArray(const ArrayD& a, const char* what = "poses");
py::array_t<double> posesToArray(const std::vector<SE3d>& poses);
// (N, 3) ↔ vector<Vector3d>
std::vector<Eigen::Vector3d> points3dFromArray(const ArrayD& a, const char* what);
py::array_t<double> points3dToArray(const std::vector<Eigen::Vector3d>& p);
// (N,) → vector<double>
std::vector<double> vectorFromArray(const ArrayD& a, const char* what);

// A cloud as a dict: xyz (N,3) float32, intensity (N,) float32, time (N,) float32, ring (N,)
// uint16, stamp float.
py::dict cloudToDict(const PointCloud& c);
// From xyz (N,3) and optional per-point arrays (None: zeros).
PointCloud cloudFromArrays(double stamp, const ArrayF& xyz, const py::object& intensity, const py::object& time,
                           const py::object& ring);

void bindIo(py::module_& m);
void bindSim(py::module_& m);
void bindEval(py::module_& m);
void bindLio(py::module_& m);
void bindViewer(py::module_& m);
void bindSlam(py::module_& m);

}  // namespace lvi::python
