#include "lvi/loop/distance_detector.hpp"

#include <algorithm>
#include <cmath>

#include "blob.hpp"

namespace lvi::loop {

namespace {
constexpr char kMagic[4] = {'L', 'D', 'S', 'T'};
constexpr std::uint32_t kVersion = 1;

// True when `e` is too recent to be a loop for a query (index n_before = entries older than it).
bool tooRecent(std::size_t entry_index, std::size_t num_entries, double entry_stamp,
               double query_stamp, const LoopQueryOptions& o) {
  if (num_entries - entry_index <= o.exclude_recent_keyframes) return true;
  return std::abs(query_stamp - entry_stamp) < o.exclude_recent_seconds;
}
}  // namespace

Status DistanceDetectorConfig::validate() const {
  if (!(search_radius > 0.0) || !std::isfinite(search_radius))
    return Status::InvalidArgument("DistanceDetectorConfig: search_radius must be > 0 [m]");
  return Status::Ok();
}

Expected<DistanceLoopDetector> DistanceLoopDetector::create(const DistanceDetectorConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  return DistanceLoopDetector(config);
}

std::int64_t DistanceLoopDetector::cellKey(const Eigen::Vector3d& p, int dx, int dy, int dz) const {
  const double s = config_.search_radius;
  const std::int64_t ix = static_cast<std::int64_t>(std::floor(p.x() / s)) + dx;
  const std::int64_t iy = static_cast<std::int64_t>(std::floor(p.y() / s)) + dy;
  const std::int64_t iz =
      config_.planar ? 0 : static_cast<std::int64_t>(std::floor(p.z() / s)) + dz;
  return (ix * 73856093LL) ^ (iy * 19349669LL) ^ (iz * 83492791LL);
}

void DistanceLoopDetector::index(std::size_t i) {
  grid_[cellKey(entries_[i].T_world_lidar.translation(), 0, 0, 0)].push_back(
      static_cast<std::uint32_t>(i));
}

Status DistanceLoopDetector::addKeyframe(const LoopKeyframe& kf) {
  if (!kf.T_world_lidar.isFinite())
    return Status::InvalidArgument("DistanceLoopDetector: keyframe pose is not finite");
  if (!entries_.empty() && kf.id <= entries_.back().id)
    return Status::InvalidArgument("DistanceLoopDetector: keyframe ids must increase (got " +
                                   std::to_string(kf.id) + " after " +
                                   std::to_string(entries_.back().id) + ")");
  entries_.push_back({kf.id, kf.stamp, kf.T_world_lidar});
  index(entries_.size() - 1);
  return Status::Ok();
}

Expected<std::vector<LoopCandidate>> DistanceLoopDetector::query(
    const LoopKeyframe& kf, const LoopQueryOptions& options) const {
  LVI_RETURN_IF_ERROR(options.validate());
  if (!kf.T_world_lidar.isFinite())
    return Status::InvalidArgument("DistanceLoopDetector: query pose is not finite");
  const Eigen::Vector3d q = kf.T_world_lidar.translation();
  std::vector<std::pair<double, std::uint32_t>> hits;
  const int dz_range = config_.planar ? 0 : 1;
  std::vector<std::int64_t> seen;
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -dz_range; dz <= dz_range; ++dz) {
        const std::int64_t key = cellKey(q, dx, dy, dz);
        if (std::find(seen.begin(), seen.end(), key) != seen.end()) continue;  // hash collision
        seen.push_back(key);
        auto it = grid_.find(key);
        if (it == grid_.end()) continue;
        for (std::uint32_t i : it->second) {
          const Entry& e = entries_[i];
          if (tooRecent(i, entries_.size(), e.stamp, kf.stamp, options)) continue;
          Eigen::Vector3d d = e.T_world_lidar.translation() - q;
          if (config_.planar) d.z() = 0.0;
          const double dist = d.norm();
          if (dist <= config_.search_radius) hits.emplace_back(dist, i);
        }
      }
  std::sort(hits.begin(), hits.end());
  hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
  std::vector<LoopCandidate> out;
  for (const auto& [dist, i] : hits) {
    if (out.size() >= options.max_candidates) break;
    const Entry& e = entries_[i];
    LoopCandidate c;
    c.query_id = kf.id;
    c.match_id = e.id;
    c.score = 1.0 - dist / config_.search_radius;
    const SE3d T_match_query = e.T_world_lidar.inverse() * kf.T_world_lidar;
    const Eigen::Matrix3d R = T_match_query.rotationMatrix();
    c.yaw = std::atan2(R(1, 0), R(0, 0));
    c.T_match_query = T_match_query;
    out.push_back(c);
  }
  return out;
}

void DistanceLoopDetector::clear() {
  entries_.clear();
  grid_.clear();
}

Status DistanceLoopDetector::save(std::vector<std::uint8_t>* blob) const {
  if (blob == nullptr) return Status::InvalidArgument("DistanceLoopDetector::save: null blob");
  detail::BlobWriter w(blob);
  detail::putHeader(w, kMagic, kVersion);
  w.put(config_.search_radius);
  w.put(static_cast<std::uint8_t>(config_.planar));
  w.put(static_cast<std::uint64_t>(entries_.size()));
  for (const Entry& e : entries_) {
    w.put(e.id);
    w.put(e.stamp);
    const Eigen::Quaterniond q = e.T_world_lidar.so3().quaternion();
    const double v[7] = {q.x(), q.y(), q.z(), q.w(), e.T_world_lidar.translation().x(),
                         e.T_world_lidar.translation().y(), e.T_world_lidar.translation().z()};
    w.putArray(v, 7);
  }
  return Status::Ok();
}

Status DistanceLoopDetector::load(const std::vector<std::uint8_t>& blob) {
  detail::BlobReader r(blob, "DistanceLoopDetector::load");
  LVI_RETURN_IF_ERROR(detail::checkHeader(r, kMagic, kVersion));
  DistanceDetectorConfig cfg;
  std::uint8_t planar = 0;
  std::uint64_t n = 0;
  LVI_RETURN_IF_ERROR(r.get(&cfg.search_radius));
  LVI_RETURN_IF_ERROR(r.get(&planar));
  cfg.planar = planar != 0;
  LVI_RETURN_IF_ERROR(cfg.validate());
  LVI_RETURN_IF_ERROR(r.get(&n));
  constexpr std::size_t kEntryBytes = 8 + 8 + 7 * 8;
  if (n > r.remaining() / kEntryBytes)
    return Status::DataLoss("DistanceLoopDetector::load: blob claims " + std::to_string(n) +
                            " keyframes but holds fewer");
  std::vector<Entry> entries(n);
  for (Entry& e : entries) {
    double v[7];
    LVI_RETURN_IF_ERROR(r.get(&e.id));
    LVI_RETURN_IF_ERROR(r.get(&e.stamp));
    LVI_RETURN_IF_ERROR(r.getArray(v, 7));
    const Eigen::Quaterniond q(v[3], v[0], v[1], v[2]);
    if (!std::isfinite(q.norm()) || std::abs(q.norm() - 1.0) > 1e-6)
      return Status::DataLoss("DistanceLoopDetector::load: corrupt pose in the blob");
    e.T_world_lidar = SE3d(q, Eigen::Vector3d(v[4], v[5], v[6]));
    if (!e.T_world_lidar.isFinite())
      return Status::DataLoss("DistanceLoopDetector::load: corrupt pose in the blob");
  }
  if (r.remaining() != 0)
    return Status::DataLoss("DistanceLoopDetector::load: trailing bytes after the database");
  config_ = cfg;
  entries_ = std::move(entries);
  grid_.clear();
  for (std::size_t i = 0; i < entries_.size(); ++i) index(i);
  return Status::Ok();
}

}  // namespace lvi::loop
