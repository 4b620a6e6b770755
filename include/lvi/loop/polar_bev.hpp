// Polar bird's-eye-view projection of a LiDAR scan: the input of LC-Net (lvi/loop/lcnet_detector.hpp).
//
// Grid: `rings` range bins over [min_range, max_range) of the horizontal distance ρ = √(x² + y²)
// and `sectors` azimuth bins over [-π, π) of atan2(y, x), both in the LiDAR frame. Sector k covers
// azimuth [-π + k·Δ, -π + (k+1)·Δ), Δ = 2π / sectors, so a rotation of the scan by +Δ about z
// shifts every column by +1 (circularly): yaw becomes a column shift.
// Two channels per cell, both in [0, 1], 0 for an empty cell:
//   0: height, (max z − z_min) / (z_max − z_min), clipped (z in the LiDAR frame [m]);
//   1: density, log(1 + n) / log(1 + density_saturation), clipped (n points in the cell).
// Layout: row-major [channel][ring][sector], float32, as the ONNX encoder expects (NCHW, N = 1).
#pragma once

#include <cstddef>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/status.hpp"

namespace lvi::loop {

struct PolarBevConfig {
  int rings = 20;                    // range bins
  int sectors = 120;                 // azimuth bins (3° each by default)
  double min_range = 1.0;            // [m] closer points (the vehicle itself) are dropped
  double max_range = 50.0;           // [m]
  double z_min = -3.0;               // [m] height mapped to 0
  double z_max = 7.0;                // [m] height mapped to 1
  double density_saturation = 30.0;  // points per cell mapped to density 1

  static constexpr int kChannels = 2;
  std::size_t size() const { return static_cast<std::size_t>(kChannels) * rings * sectors; }
  Status validate() const;
};

// The projection of `cloud` (LiDAR frame). Non-finite points are skipped. Errors: bad config,
// an empty cloud, or no point inside the grid.
Expected<std::vector<float>> projectPolarBev(const PointCloud& cloud, const PolarBevConfig& config);

}  // namespace lvi::loop
