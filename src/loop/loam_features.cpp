#include "lvi/loop/loam_features.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace lvi::loop {

Status LoamFeatureConfig::validate() const {
  if (neighbours < 2 || neighbours % 2 != 0 || neighbours > 64)
    return Status::InvalidArgument("LoamFeatureConfig: neighbours must be even, in [2, 64]");
  if (!(beta > 0.0)) return Status::InvalidArgument("LoamFeatureConfig: beta must be > 0");
  if (!(max_neighbour_gap > 0.0))
    return Status::InvalidArgument("LoamFeatureConfig: max_neighbour_gap must be > 0 [m]");
  if (!(min_range >= 0.0)) return Status::InvalidArgument("LoamFeatureConfig: min_range must be >= 0 [m]");
  if (max_edges_per_ring < 0)
    return Status::InvalidArgument("LoamFeatureConfig: max_edges_per_ring must be >= 0");
  if (plane_stride < 1) return Status::InvalidArgument("LoamFeatureConfig: plane_stride must be >= 1");
  return Status::Ok();
}

namespace {
// Rings as lists of point indices in storage order.
std::vector<std::vector<std::uint32_t>> splitRings(const PointCloud& c) {
  std::vector<std::vector<std::uint32_t>> rings;
  bool multi = false;
  for (const auto& p : c.points)
    if (p.ring != c.points.front().ring) { multi = true; break; }
  if (multi) {
    std::uint16_t max_ring = 0;
    for (const auto& p : c.points) max_ring = std::max(max_ring, p.ring);
    rings.resize(max_ring + 1u);
    for (std::uint32_t i = 0; i < c.size(); ++i) rings[c[i].ring].push_back(i);
    return rings;
  }
  // Azimuth wrap: the azimuth goes round once per ring; a jump of more than π backwards against
  // the running direction (or forwards) starts a new ring.
  rings.emplace_back();
  double prev = 0.0;
  bool have_prev = false;
  for (std::uint32_t i = 0; i < c.size(); ++i) {
    const auto& p = c[i].p;
    if (!p.allFinite()) continue;
    const double a = std::atan2(static_cast<double>(p.y()), static_cast<double>(p.x()));
    if (have_prev && std::abs(a - prev) > 3.14159265358979 && rings.back().size() > 16)
      rings.emplace_back();
    rings.back().push_back(i);
    prev = a;
    have_prev = true;
  }
  return rings;
}
}  // namespace

Status computeRoughness(const PointCloud& cloud, const LoamFeatureConfig& cfg,
                        std::vector<double>* roughness, std::size_t* num_rings) {
  LVI_RETURN_IF_ERROR(cfg.validate());
  if (roughness == nullptr) return Status::InvalidArgument("computeRoughness: null output");
  roughness->assign(cloud.size(), std::numeric_limits<double>::quiet_NaN());
  if (cloud.empty()) {
    if (num_rings) *num_rings = 0;
    return Status::Ok();
  }
  const auto rings = splitRings(cloud);
  if (num_rings) *num_rings = rings.size();
  const int h = cfg.neighbours / 2;
  for (const auto& ring : rings) {
    const int m = static_cast<int>(ring.size());
    for (int k = h; k + h < m; ++k) {
      const Eigen::Vector3d qi = cloud[ring[k]].p.cast<double>();
      const double range = qi.norm();
      if (!qi.allFinite() || range < cfg.min_range) continue;
      // Window continuity: consecutive points closer than a range-scaled gap.
      bool ok = true;
      for (int j = k - h; j < k + h && ok; ++j) {
        const Eigen::Vector3d a = cloud[ring[j]].p.cast<double>(), b = cloud[ring[j + 1]].p.cast<double>();
        if (!a.allFinite() || !b.allFinite() || (a - b).norm() > cfg.max_neighbour_gap * std::max(1.0, 0.1 * range))
          ok = false;
      }
      if (!ok) continue;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int j = k - h; j <= k + h; ++j)
        if (j != k) sum += qi - cloud[ring[j]].p.cast<double>();
      (*roughness)[ring[k]] = sum.norm() / (cfg.neighbours * range);  // Eq. 9
    }
  }
  return Status::Ok();
}

Status extractLoamFeatures(const PointCloud& cloud, const LoamFeatureConfig& cfg, LoamFeatures* out) {
  if (out == nullptr) return Status::InvalidArgument("extractLoamFeatures: null output");
  *out = LoamFeatures{};
  std::vector<double> R;
  std::size_t nr = 0;
  LVI_RETURN_IF_ERROR(computeRoughness(cloud, cfg, &R, &nr));
  out->rings = nr;
  if (cloud.empty()) return Status::Ok();
  const auto rings = splitRings(cloud);
  for (const auto& ring : rings) {
    std::vector<std::pair<double, std::uint32_t>> edges;
    int plane_count = 0;
    for (std::uint32_t i : ring) {
      const double r = R[i];
      if (!std::isfinite(r)) continue;
      if (r > cfg.beta) edges.emplace_back(r, i);  // Eq. 10
      else if (plane_count++ % cfg.plane_stride == 0) out->planes.push_back(cloud[i].p.cast<double>());
    }
    std::sort(edges.begin(), edges.end(), [](const auto& a, const auto& b) {
      return a.first > b.first || (a.first == b.first && a.second < b.second);
    });
    if (cfg.max_edges_per_ring > 0 && edges.size() > static_cast<std::size_t>(cfg.max_edges_per_ring))
      edges.resize(cfg.max_edges_per_ring);
    for (const auto& [r, i] : edges) {
      out->edges.push_back(cloud[i].p.cast<double>());
      out->edge_roughness.push_back(r);
    }
  }
  return Status::Ok();
}

}  // namespace lvi::loop
