// LoopDetector: the pluggable place-recognition interface (the paper's LC-Net is one implementation,
// the Scan Context-style descriptor and the distance-based detector are others; users bring their
// own). A detector keeps a database of keyframes; query() proposes candidates for a new keyframe
// without adding it; geometric verification (lvi/loop/verification.hpp) decides which are loops.
//
// Frames: each keyframe's cloud is in its LiDAR frame (deskewed); T_world_lidar is the odometry
// estimate at the keyframe (it drifts: only the distance-based detector trusts it).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"

namespace lvi::loop {

using KeyframeId = std::uint64_t;

struct LoopKeyframe {
  KeyframeId id = 0;
  double stamp = 0.0;                 // [s]
  SE3d T_world_lidar;                 // odometry pose of the LiDAR at the keyframe
  const PointCloud* cloud = nullptr;  // LiDAR frame; not owned, read only during the call
};

struct LoopCandidate {
  KeyframeId query_id = 0;
  KeyframeId match_id = 0;
  double score = 0.0;  // higher is more likely a loop; in [0, 1] where the detector can say so
  double yaw = 0.0;    // [rad] rotation about the LiDAR z axis taking query to match coordinates
  std::optional<SE3d> T_match_query;  // a full initial guess, where the detector has one
};

struct LoopQueryOptions {
  std::size_t max_candidates = 3;
  // Keyframes too recent to be a loop: excluded when within either bound of the query.
  std::size_t exclude_recent_keyframes = 50;
  double exclude_recent_seconds = 30.0;  // [s]
  Status validate() const {
    if (max_candidates == 0) return Status::InvalidArgument("LoopQueryOptions: max_candidates must be > 0");
    if (!(exclude_recent_seconds >= 0.0))
      return Status::InvalidArgument("LoopQueryOptions: exclude_recent_seconds must be >= 0");
    return Status::Ok();
  }
};

class LoopDetector {
 public:
  virtual ~LoopDetector() = default;

  virtual std::string name() const = 0;
  // Adds a keyframe to the database. Ids must increase; an empty or missing cloud is refused
  // (detectors that need no cloud, such as the distance-based one, may accept it).
  virtual Status addKeyframe(const LoopKeyframe& keyframe) = 0;
  // Candidates for `keyframe` (not added), best first, at most options.max_candidates.
  virtual Expected<std::vector<LoopCandidate>> query(const LoopKeyframe& keyframe,
                                                     const LoopQueryOptions& options) const = 0;
  virtual std::size_t size() const = 0;
  virtual void clear() = 0;
  // The database as an opaque, versioned byte blob (stored in the map file) and back.
  virtual Status save(std::vector<std::uint8_t>* blob) const = 0;
  virtual Status load(const std::vector<std::uint8_t>& blob) = 0;
};

}  // namespace lvi::loop
