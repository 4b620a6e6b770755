#include "lvi/lidar/scan_to_map.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

namespace lvi {

namespace {
constexpr int kMaxNeighbours = 32;
}  // namespace

Status ScanToMapConfig::validate() const {
  if (num_neighbours < 3 || num_neighbours > kMaxNeighbours)
    return Status::InvalidArgument("ScanToMapConfig: num_neighbours must be in 3..32, got " +
                                   std::to_string(num_neighbours));
  if (!(max_neighbour_distance > 0.0))
    return Status::InvalidArgument("ScanToMapConfig: max_neighbour_distance must be > 0 [m]");
  if (!(max_residual > 0.0))
    return Status::InvalidArgument("ScanToMapConfig: max_residual must be > 0 [m]");
  if (!(point_sigma > 0.0))
    return Status::InvalidArgument("ScanToMapConfig: point_sigma must be > 0 [m]");
  if (range_bearing_noise && !(sigma_range > 0.0 && sigma_bearing >= 0.0))
    return Status::InvalidArgument(
        "ScanToMapConfig: sigma_range must be > 0 [m] and sigma_bearing >= 0 [rad]");
  if (!(reassociate_translation >= 0.0) || !(reassociate_rotation >= 0.0))
    return Status::InvalidArgument(
        "ScanToMapConfig: reassociate_translation [m] and reassociate_rotation [rad] must be >= 0");
  if (range_bearing_noise && !(sigma_plane >= 0.0))
    return Status::InvalidArgument("ScanToMapConfig: sigma_plane must be >= 0 [m]");
  if (!(plane.max_point_distance > 0.0))
    return Status::InvalidArgument("ScanToMapConfig: plane.max_point_distance must be > 0 [m]");
  return Status::Ok();
}

void associatePlanes(const VoxelMap& map, const std::vector<Eigen::Vector3d>& points_lidar,
                     const SE3d& T_world_lidar, const ScanToMapConfig& config,
                     std::vector<PlaneCorrespondence>* out, AssociationStats* stats_out) {
  AssociationStats stats;
  stats.points = points_lidar.size();
  out->clear();
  out->reserve(points_lidar.size());  // one allocation at most, none once the buffer has grown
  std::array<Eigen::Vector3d, kMaxNeighbours> nbr;
  std::array<double, kMaxNeighbours> sq;
  const int k = std::min(config.num_neighbours, kMaxNeighbours);
  const Eigen::Matrix3d R_wl = T_world_lidar.rotationMatrix();
  const Eigen::Vector3d t_wl = T_world_lidar.translation();
  const double var_const = config.point_sigma * config.point_sigma;
  Plane<double> plane;
  // The k-NN is bound by cache misses on the map: start those of the points a few ahead early
  // (table entry kAhead points ahead, the voxel's points kAhead / 2 ahead). Hints only.
  // Each point is mapped to the world once, kAhead points ahead, into a ring of kAhead.
  constexpr std::size_t kAhead = 8;
  const std::size_t n = points_lidar.size();
  std::array<Eigen::Vector3d, kAhead> ring;  // p_world of points i .. i + kAhead − 1 (mod kAhead)
  ring.fill(Eigen::Vector3d::Zero());
  for (std::size_t j = 0; j < std::min(n, kAhead); ++j) {
    ring[j] = R_wl * points_lidar[j] + t_wl;
    map.prefetch(ring[j]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector3d& p_l = points_lidar[i];
    const Eigen::Vector3d p_w = ring[i % kAhead];
    if (i + kAhead < n) {
      ring[i % kAhead] = R_wl * points_lidar[i + kAhead] + t_wl;
      map.prefetch(ring[i % kAhead]);
    }
    if (i + kAhead / 2 < n) map.prefetchPoints(ring[(i + kAhead / 2) % kAhead]);
    const int found = map.knn(p_w, k, config.max_neighbour_distance, nbr.data(), sq.data());
    if (found < k) {
      ++stats.no_neighbours;
      continue;
    }
    if (fitPlane(nbr.data(), static_cast<std::size_t>(found), config.plane, &plane) !=
        PlaneFitResult::kOk) {
      ++stats.not_planar;
      continue;
    }
    const double r = plane.signedDistance(p_w);
    if (!(std::abs(r) <= config.max_residual)) {
      ++stats.gated;
      continue;
    }
    PlaneCorrespondence c;
    c.index = static_cast<std::uint32_t>(i);
    c.n_world = plane.normal;
    c.q_world = plane.centroid;
    c.variance = config.range_bearing_noise
                     ? pointToPlaneVariance<double>(p_l, R_wl.transpose() * plane.normal,
                                                    config.sigma_range, config.sigma_bearing,
                                                    config.sigma_plane)
                     : var_const;
    out->push_back(c);
  }
  stats.matched = out->size();
  if (stats_out) *stats_out = stats;
}

}  // namespace lvi
