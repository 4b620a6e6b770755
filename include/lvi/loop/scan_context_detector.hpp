// ScanContextDetector: LoopDetector over Scan Context-style descriptors (lvi/loop/scan_context.hpp).
//
// Retrieval in two stages: (1) the `num_ring_key_candidates` keyframes whose rotation-invariant
// ring keys are nearest (L2) to the query's, from a k-d tree (nanoflann) rebuilt in batches every
// `tree_rebuild_period` keyframes — keyframes added since the last rebuild are searched linearly,
// so none is missed; (2) those are re-ranked by the column-shift distance, which also gives the
// yaw guess. score = 1 − distance ∈ [0, 1].
//
// Exclusion of recent keyframes assumes stamps that do not decrease with the ids.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "lvi/loop/loop_detector.hpp"
#include "lvi/loop/scan_context.hpp"

namespace lvi::loop {

struct ScanContextDetectorConfig {
  ScanContextConfig descriptor;
  int num_ring_key_candidates = 10;  // k of the ring-key k-d tree search (stage 1)
  int tree_rebuild_period = 50;      // [keyframes] rebuild the tree after this many additions
  double max_distance = 1.0;         // candidates with column-shift distance above are dropped
                                     // (1: keep all, the verifier decides)
  Status validate() const;
};

class ScanContextDetector final : public LoopDetector {
 public:
  static Expected<ScanContextDetector> create(const ScanContextDetectorConfig& config = {});
  ScanContextDetector(ScanContextDetector&&) noexcept;
  ScanContextDetector& operator=(ScanContextDetector&&) noexcept;
  ~ScanContextDetector() override;

  std::string name() const override { return "scancontext"; }
  Status addKeyframe(const LoopKeyframe& keyframe) override;
  Expected<std::vector<LoopCandidate>> query(const LoopKeyframe& keyframe,
                                             const LoopQueryOptions& options) const override;
  std::size_t size() const override { return ids_.size(); }
  void clear() override;
  // Blob: magic "LSCD", version, the descriptor config and every keyframe's id, stamp and bins.
  Status save(std::vector<std::uint8_t>* blob) const override;
  Status load(const std::vector<std::uint8_t>& blob) override;

  // The same with a precomputed descriptor (of this detector's shape).
  Status addDescriptor(KeyframeId id, double stamp, const ScanContext& descriptor);
  Expected<std::vector<LoopCandidate>> queryDescriptor(KeyframeId id, double stamp,
                                                       const ScanContext& descriptor,
                                                       const LoopQueryOptions& options) const;
  const ScanContext& descriptor(std::size_t index) const { return descriptors_[index]; }
  const ScanContextDetectorConfig& config() const { return config_; }

 private:
  explicit ScanContextDetector(const ScanContextDetectorConfig& c);
  void maybeRebuild();
  struct Tree;

  ScanContextDetectorConfig config_;
  std::vector<KeyframeId> ids_;
  std::vector<double> stamps_;
  std::vector<ScanContext> descriptors_;
  std::vector<float> ring_keys_;  // flat, size() × num_rings
  std::unique_ptr<Tree> tree_;    // over the first tree_size_ keyframes
  std::size_t tree_size_ = 0;
};

}  // namespace lvi::loop
