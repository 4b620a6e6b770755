#include "lvi/loop/scan_context.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace lvi::loop {

namespace {
constexpr double kTwoPi = 6.283185307179586476925;
}

Status ScanContextConfig::validate() const {
  if (num_rings < 1 || num_rings > 1024)
    return Status::InvalidArgument("ScanContextConfig: num_rings must be in [1, 1024]");
  if (num_sectors < 4 || num_sectors > 4096)
    return Status::InvalidArgument("ScanContextConfig: num_sectors must be in [4, 4096]");
  if (!(max_radius > 0.0) || !std::isfinite(max_radius))
    return Status::InvalidArgument("ScanContextConfig: max_radius must be > 0 [m]");
  if (!(min_radius >= 0.0) || !(min_radius < max_radius))
    return Status::InvalidArgument("ScanContextConfig: need 0 <= min_radius < max_radius [m]");
  if (!std::isfinite(height_offset))
    return Status::InvalidArgument("ScanContextConfig: height_offset must be finite [m]");
  if (search_window < 0)
    return Status::InvalidArgument("ScanContextConfig: search_window must be >= 0 [sectors]");
  return Status::Ok();
}

Expected<ScanContext> makeScanContext(const PointCloud& cloud, const ScanContextConfig& c) {
  LVI_RETURN_IF_ERROR(c.validate());
  if (cloud.empty()) return Status::InvalidArgument("makeScanContext: empty cloud");
  ScanContext sc;
  sc.num_rings = c.num_rings;
  sc.num_sectors = c.num_sectors;
  sc.bins = Eigen::MatrixXf::Zero(c.num_rings, c.num_sectors);
  const double ring_width = c.max_radius / c.num_rings;
  const double sector_width = kTwoPi / c.num_sectors;
  std::size_t used = 0;
  for (const LidarPoint& pt : cloud.points) {
    if (!pt.p.allFinite()) continue;
    const double x = pt.p.x(), y = pt.p.y();
    const double r = std::hypot(x, y);
    if (r < c.min_radius || r >= c.max_radius) continue;
    double a = std::atan2(y, x);
    if (a < 0.0) a += kTwoPi;
    const int ri = std::min(c.num_rings - 1, static_cast<int>(r / ring_width));
    const int si = std::min(c.num_sectors - 1, static_cast<int>(a / sector_width));
    // Heights below −offset clamp to a tiny positive value: the bin is still "occupied".
    const float h = std::max(1e-3f, static_cast<float>(pt.p.z() + c.height_offset));
    float& b = sc.bins(ri, si);
    if (h > b) b = h;
    ++used;
  }
  if (used == 0)
    return Status::InvalidArgument("makeScanContext: no point within [min_radius, max_radius]");
  sc.ring_key.resize(c.num_rings);
  for (int r = 0; r < c.num_rings; ++r)
    sc.ring_key[r] = static_cast<float>((sc.bins.row(r).array() > 0.0f).count()) /
                     static_cast<float>(c.num_sectors);
  sc.sector_key = sc.bins.colwise().mean().transpose();
  return sc;
}

ScanContextMatch scanContextDistance(const ScanContext& q, const ScanContext& m, int search_window) {
  ScanContextMatch best;
  if (q.empty() || m.empty() || q.num_rings != m.num_rings || q.num_sectors != m.num_sectors)
    return best;
  const int S = q.num_sectors;
  // Column norms once.
  Eigen::VectorXf nq(S), nm(S);
  for (int s = 0; s < S; ++s) {
    nq[s] = q.bins.col(s).norm();
    nm[s] = m.bins.col(s).norm();
  }
  // Pre-alignment by the sector keys (L1 over all shifts, cheap: S² on vectors).
  std::vector<int> shifts;
  if (2 * search_window >= S) {
    for (int k = 0; k < S; ++k) shifts.push_back(k);
  } else {
    int k0 = 0;
    float e0 = std::numeric_limits<float>::max();
    for (int k = 0; k < S; ++k) {
      float e = 0.0f;
      for (int s = 0; s < S; ++s) e += std::abs(q.sector_key[s] - m.sector_key[(s + k) % S]);
      if (e < e0) { e0 = e; k0 = k; }
    }
    for (int d = -search_window; d <= search_window; ++d) shifts.push_back(((k0 + d) % S + S) % S);
  }
  best.distance = 1.0;
  bool found = false;
  for (int k : shifts) {
    double sum = 0.0;
    int valid = 0;
    for (int s = 0; s < S; ++s) {
      const int t = (s + k) % S;
      if (nq[s] <= 0.0f || nm[t] <= 0.0f) continue;
      sum += 1.0 - q.bins.col(s).dot(m.bins.col(t)) / (static_cast<double>(nq[s]) * nm[t]);
      ++valid;
    }
    if (valid == 0) continue;
    const double d = sum / valid;
    if (!found || d < best.distance) {
      found = true;
      best.distance = d;
      best.shift = k;
    }
  }
  if (!found) return ScanContextMatch{};
  // Shift k ↦ yaw k·Δ wrapped to (−π, π].
  int k = best.shift;
  if (k > S / 2) k -= S;
  best.yaw = k * kTwoPi / S;
  best.distance = std::clamp(best.distance, 0.0, 1.0);
  return best;
}

}  // namespace lvi::loop
