// Preprocessing of one LiDAR sweep before registration: per-point time normalisation, removal of
// non-finite points, range and blind-zone filters, the optional KITTI HDL-64E vertical-angle
// correction, and deterministic voxel-grid downsampling. Every dropped point is counted.
//
// Order of operations (each on the survivors of the previous one):
//   1. point times: kept, or synthesised for sensors that do not provide them (see PointTimeMode);
//      then shifted so that the earliest point has time 0 (the cloud's stamp moves with them) and
//      points later than `max_time_offset` are dropped;
//   2. non-finite coordinates/intensity/time dropped;
//   3. range ρ = ‖p‖ kept in [min_range, max_range] (min_range is the blind zone around the
//      sensor, e.g. the vehicle itself);
//   4. KITTI correction: each point rotated upward by `kitti_correction_deg` about p × z (the
//      HDL-64E's intrinsic calibration error in the KITTI odometry scans);
//   5. voxel-grid downsampling: the first point (in input order) of each voxel is kept, so the
//      output is independent of hashing and keeps real per-point times and rings; a sweep left
//      with fewer than `min_output_points` is downsampled again on the finer fallback grid.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "lvi/core/point_cloud.hpp"
#include "lvi/core/status.hpp"
#include "lvi/lidar/voxel_map.hpp"  // VoxelKey, VoxelKeyHash

namespace lvi {

enum class PointTimeMode {
  kKeep,         // the driver's per-point times (offsets from the stamp) are used
  kFromAzimuth,  // spinning LiDAR without times: from each point's azimuth relative to the first
                 // point of its ring, for a sensor spinning once per `scan_period`
  kFromIndex,    // non-repetitive (Livox-like) scans in acquisition order: t_i = i/(n−1) · period
  kAuto,         // kKeep when the sweep's times differ, else kFromAzimuth (spinning sensors whose
                 // files carry no times, e.g. KITTI raw .bin)
};

enum class SpinDirection { kCounterClockwise, kClockwise };  // seen from above (+z)

struct PreprocessConfig {
  double min_range = 1.0;    // [m] blind zone: closer returns are dropped
  double max_range = 120.0;  // [m]
  double voxel_size = 0.5;   // [m] downsampling grid; 0 disables downsampling
  // Sparse sweeps (small rooms, narrow FoV): when the grid leaves fewer than `min_output_points`
  // points, the sweep is downsampled again with the finer `fallback_voxel_size` (0: off).
  std::size_t min_output_points = 0;
  double fallback_voxel_size = 0.0;  // [m] (0: off)
  PointTimeMode time_mode = PointTimeMode::kKeep;  // kAuto for spinning sensors of unknown files
  double scan_period = 0.1;       // [s] sweep duration (10 Hz) for synthesised times
  SpinDirection spin_direction = SpinDirection::kCounterClockwise;  // kFromAzimuth
  double max_time_offset = 0.25;  // [s] later points (after normalisation) are dropped
  bool kitti_vertical_correction = false;
  double kitti_correction_deg = 0.205;  // [deg]

  Status validate() const;
};

// What happened to the points of one sweep (input = sum of the drops + output).
struct PreprocessStats {
  std::size_t input = 0;
  std::size_t non_finite = 0;
  std::size_t too_close = 0;
  std::size_t too_far = 0;
  std::size_t time_out_of_range = 0;
  std::size_t downsampled = 0;  // merged into another point's voxel
  std::size_t output = 0;
  double time_shift = 0.0;      // [s] added to the stamp by time normalisation
};

// Scratch buffers of preprocess()/voxelDownsample(), kept by the caller across sweeps so that the
// per-sweep path allocates nothing once they have grown (optional: null allocates per call).
struct PreprocessWorkspace {
  PointCloud work;  // the filtered copy of the input
  // Occupied voxels of the downsampling grid: open addressing with linear probing, at most half
  // full; an entry is occupied when its stamp equals `generation`, so clearing is O(1).
  struct SeenEntry {
    VoxelKey key;
    std::uint32_t stamp = 0;
  };
  std::vector<SeenEntry> seen;  // power-of-two size
  std::uint32_t generation = 0;
  // The buffers grow to the largest sweep seen. After kShrinkAfterSweeps sweeps in a row that
  // needed at most 1/kShrinkRatio of them, they are reallocated at the size those sweeps need,
  // so one huge sweep (a 10x burst, a merged map) does not hold its memory for good; a steady
  // stream never reallocates.
  static constexpr std::size_t kShrinkRatio = 8;
  static constexpr std::uint32_t kShrinkAfterSweeps = 64;
  std::uint32_t oversized_sweeps = 0;  // consecutive sweeps with seen > kShrinkRatio × need
  std::uint32_t oversized_work = 0;    // the same for work's capacity
};

// Preprocesses `in` into `out` (which may not alias `in`). An empty or all-invalid sweep gives an
// empty `out` and OK (the stats say why); only an invalid config is an error. `stats` and `ws`
// may be null.
Status preprocess(const PointCloud& in, const PreprocessConfig& config, PointCloud* out,
                  PreprocessStats* stats = nullptr, PreprocessWorkspace* ws = nullptr);

// Step 5 alone: keeps the first point of each voxel of `voxel_size` [m], in input order.
// `ws` (optional) provides the voxel set; `in` must not alias `out`.
void voxelDownsample(const PointCloud& in, double voxel_size, PointCloud* out,
                     PreprocessWorkspace* ws = nullptr);

}  // namespace lvi
