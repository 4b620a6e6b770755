#include "lvi/lidar/voxel_map.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

namespace lvi {

namespace {
constexpr std::size_t kInitialTableSize = 1024;  // entries (power of two)
constexpr std::uint32_t kMaxSlots = 1u << 24;    // slot index field of an entry

inline void prefetchLine(const void* p) {
#if defined(__GNUC__) || defined(__clang__)
  __builtin_prefetch(p, 0, 3);
#else
  (void)p;
#endif
}
}  // namespace

Status VoxelMapConfig::validate() const {
  if (!(voxel_size > 0.0) || !std::isfinite(voxel_size))
    return Status::InvalidArgument("VoxelMapConfig: voxel_size must be > 0 [m], got " +
                                   std::to_string(voxel_size));
  if (max_points_per_voxel < 1 || max_points_per_voxel > 255)
    return Status::InvalidArgument("VoxelMapConfig: max_points_per_voxel must be in 1..255, got " +
                                   std::to_string(max_points_per_voxel));
  if (!(min_point_distance >= 0.0) || !(min_point_distance < voxel_size))
    return Status::InvalidArgument(
        "VoxelMapConfig: min_point_distance must be in [0, voxel_size) [m], got " +
        std::to_string(min_point_distance));
  if (!(max_distance > 0.0))
    return Status::InvalidArgument("VoxelMapConfig: max_distance must be > 0 [m]");
  if (neighbour_layers < 0 || neighbour_layers > 3)
    return Status::InvalidArgument("VoxelMapConfig: neighbour_layers must be in 0..3, got " +
                                   std::to_string(neighbour_layers));
  if (max_search_l1 < 0)
    return Status::InvalidArgument("VoxelMapConfig: max_search_l1 must be >= 0, got " +
                                   std::to_string(max_search_l1));
  // Voxel indices are int32: |coordinate| / voxel_size must stay well inside that range.
  if (max_distance / voxel_size > 1e8)
    return Status::InvalidArgument("VoxelMapConfig: max_distance / voxel_size is too large");
  return Status::Ok();
}

Expected<VoxelMap> VoxelMap::create(const VoxelMapConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  return VoxelMap(config);
}

VoxelMap::VoxelMap(const VoxelMapConfig& config)
    : config_(config),
      inv_voxel_size_(1.0 / config.voxel_size),
      min_point_distance_sq_(config.min_point_distance * config.min_point_distance),
      capacity_(static_cast<std::size_t>(config.max_points_per_voxel)),
      table_(kInitialTableSize),
      mask_(kInitialTableSize - 1) {
  // Search order for a query in the upper half of its voxel along every axis (knn() mirrors it
  // per axis): by the smallest possible gap to the voxel — the query's voxel, then the near
  // faces, edges and corner, then the far ones — so that the k-th distance shrinks early and
  // the box test prunes most of the rest. Ties keep the (dx, dy, dz) loop order.
  const int L = config.neighbour_layers;
  for (int dx = -L; dx <= L; ++dx)
    for (int dy = -L; dy <= L; ++dy)
      for (int dz = -L; dz <= L; ++dz)
        if (config.max_search_l1 <= 0 ||
            std::abs(dx) + std::abs(dy) + std::abs(dz) <= config.max_search_l1)
          search_offsets_.push_back({dx, dy, dz});
  // Gap along one axis [voxels] between the slab at offset o and a query at 0.75 of its voxel:
  // 0 for o = 0, o − 0.75 above, |o| − 0.25 below.
  auto gap = [](int o) { return o == 0 ? 0.0 : (o > 0 ? o - 0.75 : -o - 0.25); };
  auto gap2 = [&](const VoxelKey& o) {
    return gap(o.x) * gap(o.x) + gap(o.y) * gap(o.y) + gap(o.z) * gap(o.z);
  };
  std::stable_sort(search_offsets_.begin(), search_offsets_.end(),
                   [&](const VoxelKey& a, const VoxelKey& b) { return gap2(a) < gap2(b); });
  // The largest float offset that stays inside the voxel once read back in double.
  max_offset_ = static_cast<float>(config.voxel_size);
  while (static_cast<double>(max_offset_) >= config.voxel_size)
    max_offset_ = std::nextafter(max_offset_, 0.0f);
}

std::size_t VoxelMap::insert(const std::vector<Eigen::Vector3d>& points_world) {
  return insert(points_world.data(), points_world.size());
}

void VoxelMap::clear() {
  std::fill(table_.begin(), table_.end(), Entry{});
  num_voxels_ = 0;
  pool_.clear();
  free_slots_.clear();
  num_points_ = 0;
}

void VoxelMap::grow() {
  std::vector<Entry> old(2 * table_.size());
  old.swap(table_);
  mask_ = table_.size() - 1;
  for (const Entry& e : old)
    if (countOf(e) != 0) table_[probe(e.key)] = e;
}

// Backward-shift deletion (linear probing, no tombstones): the entries after i that are not at
// their home between i and themselves move back into the hole.
void VoxelMap::eraseAt(std::size_t i) {
  std::size_t j = i;
  for (;;) {
    j = (j + 1) & mask_;
    if (countOf(table_[j]) == 0) break;
    const std::size_t home = homeOf(table_[j].key);
    // Entry j may stay iff its home lies cyclically in (i, j].
    const bool stays = i <= j ? (i < home && home <= j) : (i < home || home <= j);
    if (!stays) {
      table_[i] = table_[j];
      i = j;
    }
  }
  table_[i] = Entry{};
  --num_voxels_;
}

void VoxelMap::prefetch(const Eigen::Vector3d& p) const {
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e9 * config_.voxel_size) return;
  prefetchLine(&table_[homeOf(keyOf(p))]);
}

void VoxelMap::prefetchPoints(const Eigen::Vector3d& p) const {
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > 1e9 * config_.voxel_size) return;
  const Entry& e = table_[probe(keyOf(p))];
  const std::uint32_t n = countOf(e);
  if (n == 0) return;
  const char* first = reinterpret_cast<const char*>(&pool_[slotOf(e) * capacity_]);
  const char* last = reinterpret_cast<const char*>(&pool_[slotOf(e) * capacity_ + n - 1]);
  for (const char* c = first; c <= last + sizeof(Eigen::Vector3f) - 1; c += 64) prefetchLine(c);
}

std::size_t VoxelMap::insert(const Eigen::Vector3d* pts, std::size_t n) {
  std::size_t kept = 0;
  // Coordinates beyond this would overflow the int32 voxel index.
  const double coord_limit = 1e9 * config_.voxel_size;
  constexpr std::size_t kAhead = 8;  // points between a prefetch and its use
  for (std::size_t i = 0; i < n; ++i) {
    if (i + kAhead < n) prefetch(pts[i + kAhead]);
    const Eigen::Vector3d& p = pts[i];
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > coord_limit) continue;
    const VoxelKey key = keyOf(p);
    std::size_t idx = probe(key);
    const std::uint32_t count = countOf(table_[idx]);
    // Full voxels are skipped before any arithmetic (the common case once the map is built).
    if (count >= capacity_) continue;
    const Eigen::Vector3f off =
        (p - cornerOf(key)).cast<float>().cwiseMax(0.0f).cwiseMin(max_offset_);
    if (count == 0) {
      std::uint32_t slot;
      if (!free_slots_.empty()) {
        slot = free_slots_.back();
        free_slots_.pop_back();
      } else {
        if (pool_.size() / capacity_ >= kMaxSlots) continue;  // table full: point not kept
        slot = static_cast<std::uint32_t>(pool_.size() / capacity_);
        pool_.resize(pool_.size() + capacity_);
      }
      pool_[slot * capacity_] = off;
      if (2 * (num_voxels_ + 1) > table_.size()) {
        grow();
        idx = probe(key);
      }
      table_[idx].key = key;
      table_[idx].slot_count = (slot << 8) | 1u;
      ++num_voxels_;
      ++kept;
      continue;
    }
    Entry& e = table_[idx];
    Eigen::Vector3f* bucket = &pool_[slotOf(e) * capacity_];
    const Eigen::Vector3d off_d = off.cast<double>();
    bool too_close = false;
    for (std::uint32_t j = 0; j < count; ++j) {
      if ((bucket[j].cast<double>() - off_d).squaredNorm() < min_point_distance_sq_) {
        too_close = true;
        break;
      }
    }
    if (too_close) continue;
    bucket[count] = off;
    ++e.slot_count;
    ++kept;
  }
  num_points_ += kept;
  return kept;
}

std::size_t VoxelMap::removeFar(const Eigen::Vector3d& origin) {
  const double max_sq = config_.max_distance * config_.max_distance;
  const Eigen::Vector3d half = Eigen::Vector3d::Constant(0.5 * config_.voxel_size);
  if (num_voxels_ == 0) return 0;
  // Start right after an empty entry: no probe run crosses the start, so every entry moved back
  // by eraseAt() lands on the current or a later position and is visited exactly once more.
  std::size_t start = 0;
  while (countOf(table_[start]) != 0) ++start;
  std::size_t removed = 0;
  for (std::size_t step = 1; step <= table_.size();) {
    const std::size_t i = (start + step) & mask_;
    const Entry& e = table_[i];
    if (countOf(e) != 0 && (cornerOf(e.key) + half - origin).squaredNorm() > max_sq) {
      num_points_ -= countOf(e);
      free_slots_.push_back(slotOf(e));
      eraseAt(i);
      ++removed;
      continue;  // re-examine position i (an entry may have moved into it)
    }
    ++step;
  }
  return removed;
}

int VoxelMap::knn(const Eigen::Vector3d& query, int k, double max_distance,
                  Eigen::Vector3d* points_out, double* sq_out) const {
  if (k <= 0 || !query.allFinite() || !(max_distance > 0.0)) return 0;
  if (query.cwiseAbs().maxCoeff() > 1e9 * config_.voxel_size) return 0;  // beyond int32 keys
  const VoxelKey c = keyOf(query);
  const int L = config_.neighbour_layers;
  const double s = config_.voxel_size;
  // Squared gap [m²] along each axis between the query and the slab of voxels c + o, o ∈ [−L, L]
  // (a voxel's box distance² is the sum over the axes), and the side of its voxel the query is
  // on (+1: upper half), to mirror the visiting order.
  double g2[3][7];
  int side[3];
  const int ci[3] = {c.x, c.y, c.z};
  for (int a = 0; a < 3; ++a) {
    const double q = query[a];
    for (int o = -L; o <= L; ++o) {
      const double lo = static_cast<double>(ci[a] + o) * s;
      const double g = std::max(std::max(lo - q, q - (lo + s)), 0.0);
      g2[a][o + L] = g * g;
    }
    side[a] = q - static_cast<double>(ci[a]) * s >= 0.5 * s ? 1 : -1;
  }
  double worst = max_distance * max_distance;  // admission bound: k-th distance once full
  int found = 0;
  for (const VoxelKey& o0 : search_offsets_) {
    const int ox = side[0] * o0.x, oy = side[1] * o0.y, oz = side[2] * o0.z;
    // Skip voxels whose box is further than the current bound.
    if (g2[0][ox + L] + g2[1][oy + L] + g2[2][oz + L] > worst) continue;
    const VoxelKey key{c.x + ox, c.y + oy, c.z + oz};
    const Entry& e = table_[probe(key)];
    const std::uint32_t n = countOf(e);
    if (n == 0) continue;
    const Eigen::Vector3d lo = cornerOf(key);
    const Eigen::Vector3f* bucket = &pool_[slotOf(e) * capacity_];
    for (std::uint32_t j = 0; j < n; ++j) {
      const Eigen::Vector3d p = lo + bucket[j].cast<double>();
      const double d2 = (p - query).squaredNorm();
      if (d2 > worst || (found == k && d2 >= worst)) continue;
      // Insertion into the sorted output (k is small: 5 for plane fitting).
      int pos = found < k ? found : k - 1;
      while (pos > 0 && sq_out[pos - 1] > d2) {
        sq_out[pos] = sq_out[pos - 1];
        points_out[pos] = points_out[pos - 1];
        --pos;
      }
      sq_out[pos] = d2;
      points_out[pos] = p;
      if (found < k) ++found;
      if (found == k) worst = sq_out[k - 1];
    }
  }
  return found;
}

std::size_t VoxelMap::maxPointsInAnyVoxel() const {
  std::size_t m = 0;
  for (const Entry& e : table_) m = std::max<std::size_t>(m, countOf(e));
  return m;
}

std::vector<Eigen::Vector3d> VoxelMap::points() const {
  std::vector<Eigen::Vector3d> out;
  out.reserve(num_points_);
  for (const Entry& e : table_) {
    const std::uint32_t n = countOf(e);
    if (n == 0) continue;
    const Eigen::Vector3d lo = cornerOf(e.key);
    const Eigen::Vector3f* bucket = &pool_[slotOf(e) * capacity_];
    for (std::uint32_t j = 0; j < n; ++j) out.push_back(lo + bucket[j].cast<double>());
  }
  return out;
}

}  // namespace lvi
