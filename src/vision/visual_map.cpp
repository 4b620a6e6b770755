#include "lvi/vision/visual_map.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace lvi::vision {

Status VisualMapConfig::validate() const {
  if (max_points < 1) return Status::InvalidArgument("VisualMapConfig: max_points must be >= 1");
  if (max_observations < 1)
    return Status::InvalidArgument("VisualMapConfig: max_observations must be >= 1");
  if (!(new_observation_angle >= 0.0) || !std::isfinite(new_observation_angle))
    return Status::InvalidArgument("VisualMapConfig: new_observation_angle must be >= 0 rad");
  if (max_failures < 1) return Status::InvalidArgument("VisualMapConfig: max_failures must be >= 1");
  return Status::Ok();
}

bool VisualMap::addObservation(std::size_t index, PatchObservation obs) {
  VisualPoint& pt = points_[index];
  const double cos_min = std::cos(config_.new_observation_angle);
  for (const auto& o : pt.observations)
    if (o.view_dir_world.dot(obs.view_dir_world) > cos_min) return false;
  pt.observations.push_back(std::move(obs));
  if (static_cast<int>(pt.observations.size()) > config_.max_observations)
    pt.observations.erase(pt.observations.begin());
  return true;
}

int VisualMap::referenceIndex(const VisualPoint& point, const Eigen::Vector3d& cam_centre_world) {
  const Eigen::Vector3d d = cam_centre_world - point.p_world;
  const double norm = d.norm();
  if (!(norm > 0.0) || point.observations.empty()) return point.observations.empty() ? -1 : 0;
  const Eigen::Vector3d v = d / norm;
  int best = -1;
  double best_cos = -2.0;
  for (std::size_t i = 0; i < point.observations.size(); ++i) {
    const double c = point.observations[i].view_dir_world.dot(v);
    if (c > best_cos) {  // ties: the older observation
      best_cos = c;
      best = static_cast<int>(i);
    }
  }
  return best;
}

std::size_t VisualMap::prune() {
  const std::size_t before = points_.size();
  points_.erase(std::remove_if(points_.begin(), points_.end(),
                               [&](const VisualPoint& p) {
                                 return p.failures >= config_.max_failures || p.observations.empty();
                               }),
                points_.end());
  if (points_.size() > config_.max_points) {
    // Keep the most recently seen (stable: older insertion order wins ties).
    std::vector<std::size_t> idx(points_.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::stable_sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) {
      return points_[a].last_seen > points_[b].last_seen;
    });
    idx.resize(config_.max_points);
    std::sort(idx.begin(), idx.end());
    std::vector<VisualPoint> kept;
    kept.reserve(idx.size());
    for (std::size_t i : idx) kept.push_back(std::move(points_[i]));
    points_ = std::move(kept);
  }
  return before - points_.size();
}

bool affineWarp(const CameraIntrinsics& intr, const SE3d& T_world_cam_ref,
                const Eigen::Vector2d& uv_ref, const SE3d& T_world_cam_cur,
                const Eigen::Vector3d& p_world, const Eigen::Vector3d& n_world,
                Eigen::Matrix2d* A) {
  const SE3d T_ref_world = T_world_cam_ref.inverse();
  const Eigen::Vector3d p_ref = T_ref_world * p_world;
  const Eigen::Vector3d n_ref = n_world.squaredNorm() > 0.5 ? Eigen::Vector3d(T_ref_world.so3() * n_world.normalized())
                                                      : Eigen::Vector3d(-p_ref.normalized());
  const SE3d T_cur_ref = T_world_cam_cur.inverse() * T_world_cam_ref;
  // The plane nᵀ x = nᵀ p_ref; the ray through a pixel hits it at s·ray, s = nᵀp / nᵀray.
  const double np = n_ref.dot(p_ref);
  auto transfer = [&](const Eigen::Vector2d& uv, Eigen::Vector2d* out) {
    const Eigen::Vector3d ray = unproject(intr, uv);
    const double nr = n_ref.dot(ray);
    if (!(std::abs(nr) > 0.05 * ray.norm())) return false;  // grazing: > 87°
    const double s = np / nr;
    if (!(s > 0.0)) return false;
    return project(intr, Eigen::Vector3d(T_cur_ref * (s * ray)), out);
  };
  Eigen::Vector2d ux0, ux1, uy0, uy1;
  const double h = 1.0;
  if (!transfer(uv_ref + Eigen::Vector2d(h, 0), &ux1) || !transfer(uv_ref - Eigen::Vector2d(h, 0), &ux0) ||
      !transfer(uv_ref + Eigen::Vector2d(0, h), &uy1) || !transfer(uv_ref - Eigen::Vector2d(0, h), &uy0))
    return false;
  Eigen::Matrix2d M;
  M.col(0) = (ux1 - ux0) / (2 * h);
  M.col(1) = (uy1 - uy0) / (2 * h);
  const double det = M.determinant();
  if (!(std::abs(det) > 0.1 && std::abs(det) < 10.0) || !M.allFinite()) return false;
  *A = M;
  return true;
}

}  // namespace lvi::vision
