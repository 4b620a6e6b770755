// Loop consistency: which verified loop constraints may reach the back end.
//
// Geometric verification alone does not make a self-similar place safe: in a tunnel the walls of
// a wrong stretch of gallery register as well as those of the right one. Two tests, after PCM
// (Mangelson et al., ICRA 2018; written from the idea, no reference code):
//
//  1. Odometry test (one loop): the loop's T_match_query against the odometry's
//     T_match_query_odom = T_world_match⁻¹ · T_world_query, within `gate` sigmas of the drift the
//     odometry may have accumulated over the path between the two keyframes.
//  2. Pairwise test (two loops a: qa→ma, b: qb→mb): the cycle
//        E = T_ma_qa · T_qa_qb(odom) · T_qb_mb · T_mb_ma(odom)   (ma ← qa ← qb ← mb ← ma)
//     is the identity for two correct loops; accepted when its rotation and translation are within
//     `gate` sigmas, the sigmas from the odometry legs qa–qb and ma–mb (path lengths L1, L2) and
//     the two loops' own uncertainty.
//  The accepted set is the largest set of loops that pass test 1 and are pairwise consistent (a
//  maximum clique, found by a deterministic greedy heuristic: not guaranteed maximum), less the
//  loops with fewer than `min_support` members of the set that *constrain* them (pair
//  translation sigma ≤ `support_max_sigma`): loops far apart in the route are consistent with
//  anything because the odometry between them is loose, so an isolated loop is only kept when
//  nearby loops confirm it.
//
// Drift model: a random walk per metre of odometry path, rotation σ_r² = q_r·L, translation
// σ_t² = q_t·L + q_r·L³/3 (a rotation error integrated along the path), q = noise².
#pragma once

#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/loop/loop_detector.hpp"

namespace lvi::loop {

struct LoopConsistencyConfig {
  double odom_rotation_noise = 0.002;    // [rad/√m] odometry rotation random walk
  double odom_translation_noise = 0.02;  // [m/√m] odometry translation random walk
  double loop_rotation_sigma = 0.0175;   // [rad] uncertainty of a verified loop's rotation (1°)
  double loop_translation_sigma = 0.1;   // [m] uncertainty of a verified loop's translation
  double gate = 3.0;                     // [σ] each test: |error| ≤ gate · σ (rotation, translation)
  bool odometry_test = true;             // test 1 on each loop
  double support_max_sigma = 2.0;        // [m] a pair whose translation σ is ≤ this constrains
  std::size_t min_support = 0;           // accepted loops need this many constraining set members
                                         // (0: measured best on tunnel_loop, docs/loop_closure.md)
  Status validate() const;
};

// One loop as the checker sees it: T_match_query maps query-LiDAR points into the match LiDAR
// frame (LoopConstraint's convention).
struct LoopMeasurement {
  KeyframeId query_id = 0, match_id = 0;
  SE3d T_match_query;
};

// Errors of one test: rotation [rad] and translation [m], and the sigmas they are gated against.
struct ConsistencyError {
  double rotation = 0, translation = 0;
  double sigma_rotation = 0, sigma_translation = 0;
};

class LoopConsistencyChecker {
 public:
  static Expected<LoopConsistencyChecker> create(const LoopConsistencyConfig& config);

  // Odometry keyframes, in travel order (each id once). Path length accumulates from consecutive
  // odometry positions. InvalidArgument for a repeated id or a non-finite pose.
  Status addKeyframe(KeyframeId id, const SE3d& T_world_lidar_odom);
  // A verified loop between two added keyframes; returns its index (0, 1, ...). Its pairwise tests
  // against all earlier loops are computed here (O(number of loops)). NotFound for an unknown
  // keyframe, InvalidArgument for query == match or a non-finite pose.
  Expected<std::size_t> addLoop(const LoopMeasurement& loop);

  // Indices of the accepted loops (ascending). Deterministic; O(n³/64) worst case.
  std::vector<std::size_t> solve() const;

  ConsistencyError odometryError(std::size_t loop) const;
  ConsistencyError pairError(std::size_t a, std::size_t b) const;
  bool passesOdometry(std::size_t loop) const { return odom_ok_.at(loop); }
  bool consistent(std::size_t a, std::size_t b) const;
  std::size_t numLoops() const { return loops_.size(); }
  const LoopMeasurement& loop(std::size_t i) const { return loops_.at(i); }
  const LoopConsistencyConfig& config() const { return config_; }

 private:
  explicit LoopConsistencyChecker(const LoopConsistencyConfig& c) : config_(c) {}
  struct Node {
    SE3d T_world_lidar;
    double path = 0;  // [m] odometry path length from the first keyframe
  };
  bool passes(const ConsistencyError& e) const;
  const Node& node(KeyframeId id) const { return nodes_.at(id); }

  LoopConsistencyConfig config_;
  std::unordered_map<KeyframeId, Node> nodes_;
  bool have_last_ = false;
  Node last_;
  std::vector<LoopMeasurement> loops_;
  std::vector<bool> odom_ok_;
  // Per loop, a bitset over loops: consistent (pairwise test) and constraining (σ_t ≤ support).
  std::vector<std::vector<std::uint64_t>> consistent_, constrains_;
};

}  // namespace lvi::loop
