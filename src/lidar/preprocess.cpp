#include "lvi/lidar/preprocess.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "lvi/lidar/voxel_map.hpp"  // VoxelKey, VoxelKeyHash

namespace lvi {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
}  // namespace

Status PreprocessConfig::validate() const {
  if (!(min_range >= 0.0) || !(max_range > min_range))
    return Status::InvalidArgument("PreprocessConfig: need 0 <= min_range < max_range [m], got " +
                                   std::to_string(min_range) + ", " + std::to_string(max_range));
  if (!(voxel_size >= 0.0) || !std::isfinite(voxel_size))
    return Status::InvalidArgument("PreprocessConfig: voxel_size must be >= 0 [m] (0 = off)");
  if (!(scan_period > 0.0))
    return Status::InvalidArgument("PreprocessConfig: scan_period must be > 0 [s]");
  if (!(max_time_offset > 0.0))
    return Status::InvalidArgument("PreprocessConfig: max_time_offset must be > 0 [s]");
  if (!(fallback_voxel_size >= 0.0) || !std::isfinite(fallback_voxel_size))
    return Status::InvalidArgument("PreprocessConfig: fallback_voxel_size must be >= 0 [m] (0 = off)");
  if (!std::isfinite(kitti_correction_deg) || std::abs(kitti_correction_deg) > 5.0)
    return Status::InvalidArgument("PreprocessConfig: kitti_correction_deg must be in [-5, 5]");
  return Status::Ok();
}

void voxelDownsample(const PointCloud& in, double voxel_size, PointCloud* out,
                     PreprocessWorkspace* ws) {
  out->stamp = in.stamp;
  out->points.clear();
  if (!(voxel_size > 0.0)) {
    out->points = in.points;
    return;
  }
  const double inv = 1.0 / voxel_size;
  PreprocessWorkspace local;
  PreprocessWorkspace& w = ws ? *ws : local;
  // Table of at least 2 × the input (load ≤ 1/2); a new generation empties it.
  std::size_t size = 1024;
  while (size < 2 * in.size()) size *= 2;
  if (w.seen.size() >= PreprocessWorkspace::kShrinkRatio * size) {
    if (++w.oversized_sweeps >= PreprocessWorkspace::kShrinkAfterSweeps) {
      std::vector<PreprocessWorkspace::SeenEntry>().swap(w.seen);  // free it; reallocated below
      w.oversized_sweeps = 0;
    }
  } else {
    w.oversized_sweeps = 0;
  }
  if (w.seen.size() < size) {
    w.seen.assign(size, PreprocessWorkspace::SeenEntry{});
    w.generation = 0;
  }
  if (++w.generation == 0) {  // stamps wrapped: clear them once
    std::fill(w.seen.begin(), w.seen.end(), PreprocessWorkspace::SeenEntry{});
    w.generation = 1;
  }
  const std::uint32_t gen = w.generation;
  const std::size_t mask = w.seen.size() - 1;
  PreprocessWorkspace::SeenEntry* table = w.seen.data();
  out->reserve(in.size());
  // The last voxel of each ring (already in the set): a spinning LiDAR's consecutive returns of
  // one laser often fall in the same voxel, which then needs no hash lookup. Same output.
  constexpr std::size_t kRings = 256;
  std::array<VoxelKey, kRings> last_key;
  std::array<bool, kRings> has_last{};
  for (const auto& pt : in.points) {
    const VoxelKey key{floorToInt32(pt.p.x() * inv), floorToInt32(pt.p.y() * inv),
                       floorToInt32(pt.p.z() * inv)};
    const std::size_t ring = pt.ring;
    if (ring < kRings) {
      if (has_last[ring] && last_key[ring] == key) continue;
      last_key[ring] = key;
      has_last[ring] = true;
    }
    std::size_t i = VoxelKeyHash{}(key) & mask;
    bool found = false;
    while (table[i].stamp == gen) {
      if (table[i].key == key) {
        found = true;
        break;
      }
      i = (i + 1) & mask;
    }
    if (found) continue;
    table[i].key = key;
    table[i].stamp = gen;
    out->push_back(pt);
  }
}

Status preprocess(const PointCloud& in, const PreprocessConfig& config, PointCloud* out,
                  PreprocessStats* stats_out, PreprocessWorkspace* ws) {
  LVI_RETURN_IF_ERROR(config.validate());
  if (out == nullptr || out == &in)
    return Status::InvalidArgument("preprocess: `out` must be a different, non-null cloud");
  PreprocessStats stats;
  stats.input = in.size();
  PointCloud local;
  PointCloud& work = ws ? ws->work : local;
  work.stamp = in.stamp;
  if (ws != nullptr) {  // the copy reuses its capacity; give it back after a long oversized run
    const std::size_t need = std::max<std::size_t>(in.size(), 1024);
    if (work.points.capacity() > PreprocessWorkspace::kShrinkRatio * need) {
      if (++ws->oversized_work >= PreprocessWorkspace::kShrinkAfterSweeps) {
        decltype(work.points)().swap(work.points);
        ws->oversized_work = 0;
      }
    } else {
      ws->oversized_work = 0;
    }
  }
  work.points.assign(in.points.begin(), in.points.end());  // reuses the capacity

  // 1. Point times.
  const std::size_t n = work.size();
  PointTimeMode mode = config.time_mode;
  if (mode == PointTimeMode::kAuto) {
    bool varies = false;
    for (std::size_t i = 1; i < n && !varies; ++i) varies = work[i].time != work[0].time;
    mode = varies ? PointTimeMode::kKeep : PointTimeMode::kFromAzimuth;
  }
  if (mode == PointTimeMode::kFromIndex) {
    for (std::size_t i = 0; i < n; ++i)
      work[i].time = n > 1 ? static_cast<float>(config.scan_period * static_cast<double>(i) /
                                                static_cast<double>(n - 1))
                           : 0.0f;
  } else if (mode == PointTimeMode::kFromAzimuth) {
    const double sign = config.spin_direction == SpinDirection::kCounterClockwise ? 1.0 : -1.0;
    std::vector<double> first_yaw;  // per ring; NaN until its first point
    for (auto& pt : work.points) {
      if (!pt.p.allFinite()) continue;  // dropped in step 2
      const double yaw = std::atan2(static_cast<double>(pt.p.y()), static_cast<double>(pt.p.x()));
      if (pt.ring >= first_yaw.size())
        first_yaw.resize(pt.ring + 1u, std::numeric_limits<double>::quiet_NaN());
      double& y0 = first_yaw[pt.ring];
      if (std::isnan(y0)) y0 = yaw;
      double swept = sign * (yaw - y0);
      swept -= kTwoPi * std::floor(swept / kTwoPi);  // [0, 2π)
      pt.time = static_cast<float>(swept / kTwoPi * config.scan_period);
    }
  }
  // Normalise: earliest finite time becomes 0.
  double t_min = std::numeric_limits<double>::infinity();
  for (const auto& pt : work.points)
    if (std::isfinite(pt.time)) t_min = std::min(t_min, static_cast<double>(pt.time));
  if (std::isfinite(t_min) && t_min != 0.0) {
    for (auto& pt : work.points) pt.time = static_cast<float>(pt.time - t_min);
    work.stamp += t_min;
    stats.time_shift = t_min;
  }

  // 2–4. Filters and correction, in place.
  const double min_sq = config.min_range * config.min_range;
  const double max_sq = config.max_range * config.max_range;
  const double corr = config.kitti_correction_deg * kTwoPi / 360.0;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    LidarPoint pt = work[i];
    if (!pt.isFinite()) {
      ++stats.non_finite;
      continue;
    }
    if (pt.time > config.max_time_offset) {
      ++stats.time_out_of_range;
      continue;
    }
    const double r2 = pt.p.cast<double>().squaredNorm();
    if (r2 < min_sq) {
      ++stats.too_close;
      continue;
    }
    if (r2 > max_sq) {
      ++stats.too_far;
      continue;
    }
    if (config.kitti_vertical_correction) {
      const Eigen::Vector3d p = pt.p.cast<double>();
      const Eigen::Vector3d axis = p.cross(Eigen::Vector3d::UnitZ());
      const double an = axis.norm();
      if (an > 1e-9) pt.p = (Eigen::AngleAxisd(corr, axis / an) * p).cast<float>();
    }
    work[kept++] = pt;
  }
  work.points.resize(kept);

  // 5. Downsampling.
  voxelDownsample(work, config.voxel_size, out, ws);
  if (out->size() < config.min_output_points && config.fallback_voxel_size > 0.0 &&
      config.fallback_voxel_size < config.voxel_size)
    voxelDownsample(work, config.fallback_voxel_size, out, ws);
  stats.downsampled = kept - out->size();
  stats.output = out->size();
  if (stats_out) *stats_out = stats;
  return Status::Ok();
}

}  // namespace lvi
