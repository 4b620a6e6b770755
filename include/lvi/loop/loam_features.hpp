// LOAM-style feature points (the paper's Eq. 9–10, after LOAM): along each laser ring, the
// roughness of point q_i over its n neighbours q_j on the same ring (n/2 on each side),
//
//   R_i = ‖ Σ_{j≠i} (q_i − q_j) ‖ / (n · ‖q_i‖),                                  (Eq. 9)
//
// is dimensionless (≈ the angular resolution × a shape factor: 0 on a plane, large on a corner or
// a thin object). Points with R > β are edge points, R < β plane points (Eq. 10).
//
// Rings: from LidarPoint::ring when the cloud has more than one ring value; otherwise (KITTI .bin
// files, whose points are stored ring after ring in firing order) a new ring starts wherever the
// azimuth wraps around. Within a ring, points are taken in storage order (the firing order of a
// spinning scanner). Unreliable points are skipped as in LOAM: a neighbour window that spans a
// range jump (occlusion boundary) larger than `max_neighbour_gap`, and points closer than
// `min_range`.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/point_cloud.hpp"
#include "lvi/core/status.hpp"

namespace lvi::loop {

struct LoamFeatureConfig {
  int neighbours = 10;             // n of Eq. 9 (even; n/2 on each side)
  double beta = 0.004;             // β: edge if R > β, plane if R < β (Eq. 10)
  double max_neighbour_gap = 0.5;  // [m] consecutive points further apart than this (relative
                                   // to range: gap / range > this · 0.1) break the window
  double min_range = 1.0;          // [m]
  int max_edges_per_ring = 200;    // strongest edges kept per ring (0: all)
  int plane_stride = 2;            // keep every k-th plane point (≥ 1) to bound their number
  Status validate() const;
};

struct LoamFeatures {
  std::vector<Eigen::Vector3d> edges;   // LiDAR frame [m]
  std::vector<Eigen::Vector3d> planes;  // LiDAR frame [m]
  std::vector<double> edge_roughness;   // R of each edge point
  std::size_t rings = 0;                // rings found
};

// Roughness of every point (NaN where undefined: ring ends, gaps, too close), parallel to the
// cloud's points, and the number of rings found.
Status computeRoughness(const PointCloud& cloud_lidar, const LoamFeatureConfig& config,
                        std::vector<double>* roughness, std::size_t* rings = nullptr);

// Edge and plane points of a cloud. Errors: invalid config, null output. An empty cloud gives
// empty features and OK.
Status extractLoamFeatures(const PointCloud& cloud_lidar, const LoamFeatureConfig& config,
                           LoamFeatures* out);

}  // namespace lvi::loop
