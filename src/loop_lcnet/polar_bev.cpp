#include "lvi/loop/polar_bev.hpp"

#include <algorithm>
#include <cmath>

namespace lvi::loop {

Status PolarBevConfig::validate() const {
  if (rings <= 0 || sectors <= 0) return Status::InvalidArgument("PolarBevConfig: rings and sectors must be > 0");
  if (!(min_range >= 0.0) || !(max_range > min_range))
    return Status::InvalidArgument("PolarBevConfig: need 0 <= min_range < max_range");
  if (!(z_max > z_min)) return Status::InvalidArgument("PolarBevConfig: need z_min < z_max");
  if (!(density_saturation > 0.0)) return Status::InvalidArgument("PolarBevConfig: density_saturation must be > 0");
  return Status::Ok();
}

Expected<std::vector<float>> projectPolarBev(const PointCloud& cloud, const PolarBevConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  if (cloud.empty()) return Status::InvalidArgument("projectPolarBev: empty cloud");
  const std::size_t cells = static_cast<std::size_t>(config.rings) * config.sectors;
  std::vector<float> zmax(cells, -INFINITY);
  std::vector<int> count(cells, 0);
  const double ring_scale = config.rings / (config.max_range - config.min_range);
  const double sector_scale = config.sectors / (2.0 * M_PI);
  std::size_t inside = 0;
  for (const auto& pt : cloud) {
    if (!pt.p.allFinite()) continue;
    const double x = pt.p.x(), y = pt.p.y();
    const double rho = std::sqrt(x * x + y * y);
    if (rho < config.min_range || rho >= config.max_range) continue;
    const int r = std::min(config.rings - 1, static_cast<int>((rho - config.min_range) * ring_scale));
    const int s = std::clamp(static_cast<int>(std::floor((std::atan2(y, x) + M_PI) * sector_scale)), 0,
                             config.sectors - 1);
    const std::size_t c = static_cast<std::size_t>(r) * config.sectors + s;
    zmax[c] = std::max(zmax[c], pt.p.z());
    ++count[c];
    ++inside;
  }
  if (inside == 0) return Status::InvalidArgument("projectPolarBev: no point inside the grid");
  std::vector<float> out(config.size(), 0.0f);
  const double dz = config.z_max - config.z_min;
  const double dlog = std::log1p(config.density_saturation);
  for (std::size_t c = 0; c < cells; ++c) {
    if (count[c] == 0) continue;
    out[c] = static_cast<float>(std::clamp((zmax[c] - config.z_min) / dz, 0.0, 1.0));
    out[cells + c] = static_cast<float>(std::min(1.0, std::log1p(static_cast<double>(count[c])) / dlog));
  }
  return out;
}

}  // namespace lvi::loop
