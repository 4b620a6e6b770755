#include "lvi/io/trajectory_io.hpp"

#include <cmath>
#include <fstream>

#include "text.hpp"

namespace lvi::io {

using detail::LineReader;

Expected<std::vector<StampedPose>> readTumTrajectory(const std::filesystem::path& path,
                                                     TrajectoryReadStats* stats) {
  LineReader in;
  LVI_RETURN_IF_ERROR(in.open(path));
  std::vector<StampedPose> out;
  TrajectoryReadStats st;
  std::string line;
  std::vector<double> v;
  while (in.next(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty() || t.front() == '#') continue;
    const auto f = detail::split(t, " \t,", true);
    if (f.size() != 8)
      return Status::ParseError(in.where() + ": expected 8 values 'stamp tx ty tz qx qy qz qw', got " +
                                std::to_string(f.size()));
    std::size_t bad = 0;
    if (!detail::parseDoubles(f, v, &bad))
      return Status::ParseError(in.where() + ": value " + std::to_string(bad + 1) + " ('" +
                                std::string(f[bad]) + "') is not a finite number");
    const Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);
    if (q.norm() < 1e-9) return Status::ParseError(in.where() + ": zero quaternion");
    if (!out.empty() && !(v[0] > out.back().stamp)) {
      ++st.dropped_non_increasing;
      st.dropped_line_numbers.push_back(in.lineNumber());
      continue;
    }
    out.push_back({v[0], SE3d(q, Eigen::Vector3d(v[1], v[2], v[3]))});
  }
  if (in.bad()) return Status::IoError(path.string() + ": read error");
  if (stats != nullptr) *stats = std::move(st);
  return out;
}

Status writeTumTrajectory(const std::filesystem::path& path, const std::vector<StampedPose>& poses) {
  std::ofstream out;
  LVI_RETURN_IF_ERROR(detail::openForWrite(path, out));
  out << "# timestamp tx ty tz qx qy qz qw\n";
  for (const auto& p : poses) {
    const auto& q = p.T_world_body.so3().quaternion();
    const auto& t = p.T_world_body.translation();
    out << detail::fmt(p.stamp) << ' ' << detail::fmt(t.x()) << ' ' << detail::fmt(t.y()) << ' '
        << detail::fmt(t.z()) << ' ' << detail::fmt(q.x()) << ' ' << detail::fmt(q.y()) << ' '
        << detail::fmt(q.z()) << ' ' << detail::fmt(q.w()) << '\n';
  }
  return detail::checkWritten(path, out);
}

Expected<std::vector<SE3d>> readKittiPoses(const std::filesystem::path& path,
                                           std::vector<std::size_t>* frame_indices) {
  LineReader in;
  LVI_RETURN_IF_ERROR(in.open(path));
  std::vector<SE3d> out;
  std::vector<std::size_t> idx;
  std::string line;
  std::vector<double> v;
  std::size_t layout = 0;  // 12 or 13
  while (in.next(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty() || t.front() == '#') continue;
    const auto f = detail::splitWhitespace(t);
    if (f.size() != 12 && f.size() != 13)
      return Status::ParseError(in.where() + ": expected 12 values (3x4 row-major pose) or 13 "
                                "(frame index + pose), got " + std::to_string(f.size()));
    if (layout == 0) layout = f.size();
    if (f.size() != layout)
      return Status::ParseError(in.where() + ": " + std::to_string(f.size()) +
                                " values, but earlier lines have " + std::to_string(layout));
    std::size_t bad = 0;
    if (!detail::parseDoubles(f, v, &bad))
      return Status::ParseError(in.where() + ": value " + std::to_string(bad + 1) + " ('" +
                                std::string(f[bad]) + "') is not a finite number");
    const std::size_t o = layout == 13 ? 1 : 0;
    if (layout == 13) {
      // <= 2^53: an exact integer that fits std::size_t (a larger double is UB to convert).
      if (v[0] < 0.0 || v[0] != std::floor(v[0]) || v[0] > 9007199254740992.0)
        return Status::ParseError(in.where() + ": frame index '" + std::string(f[0]) +
                                  "' is not a non-negative integer");
      idx.push_back(static_cast<std::size_t>(v[0]));
    } else {
      idx.push_back(out.size());
    }
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) T(r, c) = v[o + 4 * r + c];
    const double det = T.topLeftCorner<3, 3>().determinant();
    if (!(det > 0.5))
      return Status::ParseError(in.where() + ": the 3x3 block is not a rotation (det " +
                                detail::fmt(det, 6) + ")");
    out.emplace_back(T);
  }
  if (in.bad()) return Status::IoError(path.string() + ": read error");
  if (frame_indices != nullptr) *frame_indices = std::move(idx);
  return out;
}

Status writeKittiPoses(const std::filesystem::path& path, const std::vector<SE3d>& poses,
                       const std::vector<std::size_t>* frame_indices) {
  if (frame_indices != nullptr && frame_indices->size() != poses.size())
    return Status::InvalidArgument("writeKittiPoses: " + std::to_string(frame_indices->size()) +
                                   " frame indices for " + std::to_string(poses.size()) + " poses");
  std::ofstream out;
  LVI_RETURN_IF_ERROR(detail::openForWrite(path, out));
  char buf[64];
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const Eigen::Matrix4d T = poses[i].matrix();
    if (frame_indices != nullptr) out << (*frame_indices)[i] << ' ';
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) {
        std::snprintf(buf, sizeof(buf), "%.12e", T(r, c));
        out << buf << ((r == 2 && c == 3) ? '\n' : ' ');
      }
  }
  return detail::checkWritten(path, out);
}

Expected<std::vector<double>> readTimesFile(const std::filesystem::path& path) {
  LineReader in;
  LVI_RETURN_IF_ERROR(in.open(path));
  std::vector<double> out;
  std::string line;
  while (in.next(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty() || t.front() == '#') continue;
    double v = 0.0;
    if (!detail::parseDouble(t, v) || !std::isfinite(v))
      return Status::ParseError(in.where() + ": '" + std::string(t) + "' is not a finite time in seconds");
    if (!out.empty() && !(v > out.back()))
      return Status::ParseError(in.where() + ": time " + detail::fmt(v) +
                                " does not increase (previous " + detail::fmt(out.back()) + ")");
    out.push_back(v);
  }
  if (in.bad()) return Status::IoError(path.string() + ": read error");
  return out;
}

Status writeTimesFile(const std::filesystem::path& path, const std::vector<double>& times) {
  std::ofstream out;
  LVI_RETURN_IF_ERROR(detail::openForWrite(path, out));
  char buf[64];
  for (double t : times) {
    std::snprintf(buf, sizeof(buf), "%.9e\n", t);
    out << buf;
  }
  return detail::checkWritten(path, out);
}

Expected<std::vector<StampedPose>> stampPoses(const std::vector<SE3d>& poses,
                                              const std::vector<double>& times) {
  if (poses.size() != times.size())
    return Status::InvalidArgument("stampPoses: " + std::to_string(poses.size()) + " poses but " +
                                   std::to_string(times.size()) + " times");
  std::vector<StampedPose> out(poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) out[i] = {times[i], poses[i]};
  return out;
}

}  // namespace lvi::io
