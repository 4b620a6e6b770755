#include "lvi/vision/stereo_points.hpp"

#include <cmath>

namespace lvi::vision {

Status StereoPointsConfig::validate() const {
  if (cell < 4 || cell > 256) return Status::InvalidArgument("StereoPointsConfig: cell must be in [4, 256] px");
  if (!(min_gradient >= 0.0) || !std::isfinite(min_gradient))
    return Status::InvalidArgument("StereoPointsConfig: min_gradient must be finite and >= 0");
  if (border < 0) return Status::InvalidArgument("StereoPointsConfig: border must be >= 0 px");
  if (!(min_depth > 0.0) || !(max_depth > min_depth) || !std::isfinite(max_depth))
    return Status::InvalidArgument("StereoPointsConfig: need 0 < min_depth < max_depth (finite) m");
  return match.validate().withContext("StereoPointsConfig");
}

Expected<StereoPointSource> StereoPointSource::create(const CameraIntrinsics& left, const CameraIntrinsics& right,
                                                      const SE3d& T_left_right, const StereoPointsConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  auto rect = StereoRectification::create(left, right, T_left_right, config.focal_scale);
  if (!rect) return rect.status();
  return StereoPointSource(std::move(*rect), config);
}

Expected<std::vector<Eigen::Vector3d>> StereoPointSource::points(const GrayImage& left, const GrayImage& right,
                                                                 StereoPointsStats* stats) const {
  auto l = rect_.rectifyLeft(left);
  if (!l) return l.status().withContext("StereoPointSource: left");
  auto r = rect_.rectifyRight(right);
  if (!r) return r.status().withContext("StereoPointSource: right");
  const ImageF& L = *l;
  // The strongest central-difference gradient of each cell (ties: the first in row order).
  const int c = config_.cell;
  const int b = std::max(config_.border, config_.match.half_window + 1);
  std::vector<Eigen::Vector2i> pixels;
  for (int v0 = b; v0 < L.height - b; v0 += c)
    for (int u0 = b; u0 < L.width - b; u0 += c) {
      double best = config_.min_gradient * config_.min_gradient;
      Eigen::Vector2i arg(-1, -1);
      for (int v = v0; v < std::min(v0 + c, L.height - b); ++v)
        for (int u = u0; u < std::min(u0 + c, L.width - b); ++u) {
          const double gx = 0.5 * (L.at(u + 1, v) - L.at(u - 1, v));
          const double gy = 0.5 * (L.at(u, v + 1) - L.at(u, v - 1));
          const double g2 = gx * gx + gy * gy;
          if (g2 > best) {
            best = g2;
            arg = Eigen::Vector2i(u, v);
          }
        }
      if (arg.x() >= 0) pixels.push_back(arg);
    }
  auto matched = matchStereoPoints(L, *r, rect_.rectified(), rect_.baseline(), pixels, config_.match);
  if (!matched) return matched.status().withContext("StereoPointSource");
  std::vector<Eigen::Vector3d> out;
  out.reserve(matched->size());
  const Eigen::Matrix3d R = rect_.R_left_rect().matrix();
  for (const auto& sp : *matched) {
    const double z = sp.p_left.z();
    if (!(z >= config_.min_depth && z <= config_.max_depth)) continue;
    out.push_back(R * sp.p_left);
  }
  if (stats) {
    stats->candidates = static_cast<int>(pixels.size());
    stats->matched = static_cast<int>(matched->size());
    stats->kept = static_cast<int>(out.size());
  }
  return out;
}

}  // namespace lvi::vision
