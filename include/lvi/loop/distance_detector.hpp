// DistanceLoopDetector: proposes loops from the odometry poses alone — the older keyframes whose
// LiDAR position lies within `search_radius` of the query's. Good when odometry drift over a loop
// is smaller than the radius; blind otherwise (no cloud is used). The candidate's initial guess is
// T_match_query = T_world_match⁻¹ · T_world_query from the odometry poses.
//
// Search: a uniform 2-D/3-D hash grid of cell `search_radius` over the keyframe positions, so a
// query touches 27 cells at most whatever the database size.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

#include "lvi/loop/loop_detector.hpp"

namespace lvi::loop {

struct DistanceDetectorConfig {
  double search_radius = 10.0;  // [m] keyframes within this distance of the query are candidates
  bool planar = false;          // true: distance in the world x–y plane only (ignores z drift)
  Status validate() const;
};

class DistanceLoopDetector final : public LoopDetector {
 public:
  static Expected<DistanceLoopDetector> create(const DistanceDetectorConfig& config = {});

  std::string name() const override { return "distance"; }
  // Clouds are not needed (may be null or empty); the pose must be finite.
  Status addKeyframe(const LoopKeyframe& keyframe) override;
  // Candidates sorted by increasing distance; score = 1 − d / search_radius ∈ (0, 1].
  Expected<std::vector<LoopCandidate>> query(const LoopKeyframe& keyframe,
                                             const LoopQueryOptions& options) const override;
  std::size_t size() const override { return entries_.size(); }
  void clear() override;
  Status save(std::vector<std::uint8_t>* blob) const override;
  Status load(const std::vector<std::uint8_t>& blob) override;

  const DistanceDetectorConfig& config() const { return config_; }

 private:
  explicit DistanceLoopDetector(const DistanceDetectorConfig& c) : config_(c) {}
  struct Entry {
    KeyframeId id = 0;
    double stamp = 0.0;
    SE3d T_world_lidar;
  };
  std::int64_t cellKey(const Eigen::Vector3d& p, int dx, int dy, int dz) const;
  void index(std::size_t i);

  DistanceDetectorConfig config_;
  std::vector<Entry> entries_;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid_;
};

}  // namespace lvi::loop
