// VoxelMap: the incremental local map of LiDAR points (in the spirit of iVox and KISS-ICP's voxel
// hash map). A hash table from integer voxel index to a small bucket of points:
//
// - insert(): a point enters its voxel's bucket only while the bucket holds fewer than
//   `max_points_per_voxel` points and no point of the bucket is closer than
//   `min_point_distance` — so dense regions stop growing and the map's density is bounded;
// - removeFar(): voxels whose centre is further than `max_distance` from the sensor are dropped,
//   so memory is bounded by the volume of a ball, whatever the length of the run;
// - knn(): the k nearest map points of a query among its own voxel and the neighbouring ones
//   (`neighbour_layers` = 1: the 3 × 3 × 3 block). The result is exact for every point within
//   `neighbour_layers · voxel_size` of the query (the block always covers that ball); the
//   search radius can be limited further with `max_distance`.
//
// Storage (cache-friendly, no allocation per voxel): an open-addressing hash table (linear
// probing, 16-byte entries, load ≤ 1/2, in-place backward-shift deletion) maps a voxel to a slot
// of a contiguous pool of `max_points_per_voxel` points; a point is stored as its float offset
// from its voxel's minimum corner (exact to ~3e-8 m for 0.5 m voxels at any distance from the
// origin), read back as corner + offset in double [m]. Slots of removed voxels are reused.
// prefetch()/prefetchPoints() let a caller that knows its next queries (the association loop,
// insert()) start their cache misses early; they change no state.
// Deterministic: the result of every call depends only on the sequence of calls.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include "lvi/core/expected.hpp"
#include "lvi/core/status.hpp"

namespace lvi {

struct VoxelMapConfig {
  double voxel_size = 0.5;           // [m] edge of a voxel
  int max_points_per_voxel = 20;     // bucket capacity (1..255)
  double min_point_distance = 0.05;  // [m] a new point closer than this to a bucket point is skipped
  double max_distance = 150.0;       // [m] removeFar() drops voxels further than this
  int neighbour_layers = 1;          // knn() searches (2L+1)³ voxels around the query's
  // > 0: knn() searches only the offsets o of that block with |o_x| + |o_y| + |o_z| ≤ this
  // (with L = 1: 1 is iVox's NEARBY7 (the voxel and its 6 faces), 2 is NEARBY19); fewer
  // voxels, but the result is then exact only within min(r, distance to the skipped voxels).
  // 0: the whole block (exact within L · voxel_size).
  int max_search_l1 = 0;

  Status validate() const;
};

struct VoxelKey {
  std::int32_t x = 0, y = 0, z = 0;
  friend bool operator==(const VoxelKey& a, const VoxelKey& b) {
    return a.x == b.x && a.y == b.y && a.z == b.z;
  }
};

// floor(x) as an integer (the same value as std::floor for |x| < 2³¹, clamped beyond; inline,
// no libm call: the voxel keys of every point go through it).
inline std::int32_t floorToInt32(double x) {
  x = x < -2.1e9 ? -2.1e9 : (x > 2.1e9 ? 2.1e9 : x);
  const auto i = static_cast<std::int32_t>(x);  // truncates towards zero
  return i - static_cast<std::int32_t>(x < static_cast<double>(i));
}

struct VoxelKeyHash {
  std::size_t operator()(const VoxelKey& k) const noexcept {
    // Teschner et al.'s spatial hash (large primes, xor), then a 64-bit finaliser (murmur3's
    // fmix64): the power-of-two table indexes by the low bits, which the bare product leaves
    // correlated between neighbouring voxels (long probe runs in the k-NN's 27 lookups).
    std::uint64_t h = (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x)) * 73856093u) ^
                      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.y)) * 19349669u) ^
                      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.z)) * 83492791u);
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdULL;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ULL;
    h ^= h >> 33;
    return static_cast<std::size_t>(h);
  }
};

class VoxelMap {
 public:
  static Expected<VoxelMap> create(const VoxelMapConfig& config);

  // Adds world points [m]; returns how many were kept (the rest fell in full buckets, were too
  // close to a kept point, or were not finite).
  std::size_t insert(const std::vector<Eigen::Vector3d>& points_world);
  std::size_t insert(const Eigen::Vector3d* points_world, std::size_t n);

  // Drops every voxel whose centre is further than config.max_distance from `origin_world`;
  // returns the number of voxels removed. O(number of voxels): call it once per scan or less.
  std::size_t removeFar(const Eigen::Vector3d& origin_world);

  // The k nearest stored points to `query` within `max_distance` [m] among the searched
  // voxels, sorted by increasing distance: writes up to k points and squared distances [m²] and
  // returns how many. No allocation.
  int knn(const Eigen::Vector3d& query, int k, double max_distance, Eigen::Vector3d* points_out,
          double* sq_distances_out) const;

  void clear();
  std::size_t numVoxels() const { return num_voxels_; }
  std::size_t numPoints() const { return num_points_; }
  std::size_t maxPointsInAnyVoxel() const;
  const VoxelMapConfig& config() const { return config_; }
  VoxelKey keyOf(const Eigen::Vector3d& p_world) const {
    return {floorToInt32(p_world.x() * inv_voxel_size_), floorToInt32(p_world.y() * inv_voxel_size_),
            floorToInt32(p_world.z() * inv_voxel_size_)};
  }

  // Every stored point (for tests, export and visualisation).
  std::vector<Eigen::Vector3d> points() const;

  // Cache hints for a query `p` [m, world] that will come soon: prefetch() touches the table
  // entry of p's voxel; prefetchPoints() (call it a few queries after prefetch()) looks the
  // voxel up and touches its points. Pure hints: no effect on any result.
  void prefetch(const Eigen::Vector3d& p) const;
  void prefetchPoints(const Eigen::Vector3d& p) const;

 private:
  explicit VoxelMap(const VoxelMapConfig& config);

  // One table entry: the voxel and (slot << 8 | count); count 0 marks an empty entry.
  struct Entry {
    VoxelKey key;
    std::uint32_t slot_count = 0;
  };
  static std::uint32_t countOf(const Entry& e) { return e.slot_count & 0xffu; }
  static std::uint32_t slotOf(const Entry& e) { return e.slot_count >> 8; }
  std::size_t homeOf(const VoxelKey& k) const { return VoxelKeyHash{}(k) & mask_; }
  // Index of k's entry, or of the empty entry where it would go.
  std::size_t probe(const VoxelKey& k) const {
    std::size_t i = homeOf(k);
    while (countOf(table_[i]) != 0 && !(table_[i].key == k)) i = (i + 1) & mask_;
    return i;
  }
  void grow();
  void eraseAt(std::size_t i);

  Eigen::Vector3d cornerOf(const VoxelKey& k) const {
    return Eigen::Vector3d(k.x * config_.voxel_size, k.y * config_.voxel_size,
                           k.z * config_.voxel_size);
  }

  VoxelMapConfig config_;
  double inv_voxel_size_ = 2.0;
  double min_point_distance_sq_ = 0.0;
  std::size_t capacity_ = 20;             // max_points_per_voxel
  float max_offset_ = 0.5f;               // [m] largest stored offset (< voxel_size)
  // Neighbour offsets in visiting order for a query in the upper half of its voxel along every
  // axis (nearest first); knn() mirrors them per axis to the query's half.
  std::vector<VoxelKey> search_offsets_;
  std::vector<Entry> table_;              // power-of-two size, at most half full
  std::size_t mask_ = 0;                  // table_.size() − 1
  std::size_t num_voxels_ = 0;
  std::vector<Eigen::Vector3f> pool_;     // offsets from the voxel's corner [m], capacity_ per slot
  std::vector<std::uint32_t> free_slots_; // slots of removed voxels, reused first
  std::size_t num_points_ = 0;
};

}  // namespace lvi
