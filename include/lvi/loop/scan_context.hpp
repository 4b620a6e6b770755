// A Scan Context-style polar descriptor (after the idea of Kim & Kim, "Scan Context: Egocentric
// Spatial Descriptor for Place Recognition within 3D Point Cloud Map", IROS 2018; written here from
// the published description, no reference code).
//
// The LiDAR-frame x–y plane around the sensor is split into `num_rings` rings of equal width out
// to `max_radius` and `num_sectors` sectors of equal angle; bin (r, s) holds the largest height
// z + `height_offset` of the points falling in it (0 when empty, so the offset should lift the
// ground above 0). Sector s covers azimuth [s, s+1)·2π/num_sectors measured from +x,
// counter-clockwise (about +z).
//
// Rotating the sensor about z by a yaw ψ shifts the columns: a scene point at azimuth θ in the
// match frame appears at θ − ψ in a query frame rotated by ψ (p_match = Rz(ψ) p_query). The
// column-shift distance compares the query descriptor with every cyclic shift of the match's:
//
//   d(Q, M) = min_k  (1/|V_k|) Σ_{s ∈ V_k} (1 − cos(Q_s, M_{s+k}))
//
// over the columns V_k that are non-empty in both (cosine distance per column, as in the paper);
// the best k gives the yaw ψ ≈ k · 2π/num_sectors (query → match rotation about z).
//
// Retrieval keys: the ring key (per ring, the fraction of non-empty bins — rotation invariant)
// for the k-d tree, and the sector key (per sector, the mean bin height) to pre-align the shift
// search.
#pragma once

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/status.hpp"

namespace lvi::loop {

struct ScanContextConfig {
  int num_rings = 20;          // radial bins
  int num_sectors = 60;        // azimuth bins (6° each)
  double max_radius = 80.0;    // [m] points further out are ignored
  double min_radius = 1.0;     // [m] closer points (the vehicle itself) are ignored
  double height_offset = 2.0;  // [m] added to z (LiDAR frame) so that the ground is > 0
  // Sector-key pre-alignment: the full column-shift search is restricted to ±search_window
  // sectors around the best sector-key shift (num_sectors/2 or more: search every shift).
  int search_window = 60;
  Status validate() const;
};

struct ScanContext {
  int num_rings = 0;
  int num_sectors = 0;
  Eigen::MatrixXf bins;        // num_rings × num_sectors, max height + offset [m], 0 = empty
  Eigen::VectorXf ring_key;    // num_rings: fraction of non-empty sectors per ring
  Eigen::VectorXf sector_key;  // num_sectors: mean bin value per sector [m]
  bool empty() const { return bins.size() == 0; }
};

// Descriptor of a LiDAR-frame cloud. Errors: invalid config, empty cloud, no point in range.
Expected<ScanContext> makeScanContext(const PointCloud& cloud_lidar, const ScanContextConfig& config);

struct ScanContextMatch {
  double distance = 1.0;  // in [0, 1]; 0 = identical (after the shift)
  int shift = 0;          // k: query column s matches match column s + k
  double yaw = 0.0;       // [rad] rotation about z taking query coordinates to match coordinates
};

// Column-shift distance between two descriptors of the same shape (1 when none overlaps).
// search_window as in the config (≥ num_sectors/2: exhaustive).
ScanContextMatch scanContextDistance(const ScanContext& query, const ScanContext& match,
                                     int search_window);

}  // namespace lvi::loop
