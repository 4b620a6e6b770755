// LC-Net, the paper's learned loop detector (Sec. IV): a siamese network over polar BEV scans
// (lvi/loop/polar_bev.hpp) with an overlap classification head (trained by L_ce) and a relative
// yaw regression head (L_reg). Training and ONNX export: tools/lcnet/ (docs/lcnet.md).
//
// Run time, through OpenCV's DNN module (no Python):
//   addKeyframe: projection → encoder → descriptor {local (C × W, yaw-equivariant), global (G)},
//                both L2-normalised, stored in the database;
//   query:       brute-force cosine search over the global descriptors (retrieval_candidates best),
//                then the head on each (query, candidate) pair: overlap probability = sigmoid(logit)
//                is the score, yaw = atan2(sin, cos) of the yaw head; best first.
// Errors are values: a missing or unreadable model file, a model that does not fit the configured
// projection, an empty cloud → Status, never an exception or a crash.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/status.hpp"
#include "lvi/loop/loop_detector.hpp"
#include "lvi/loop/polar_bev.hpp"

namespace lvi::loop {

// The folder of the shipped models: $LVI_LCNET_MODEL_DIR if set and non-empty, else the source
// tree's tools/lcnet/models (configured by CMake).
std::string defaultLcNetModelDir();

struct LcNetConfig {
  std::string encoder_path;  // "": defaultLcNetModelDir() + "/lcnet_encoder.onnx"
  std::string head_path;     // "": defaultLcNetModelDir() + "/lcnet_head.onnx"
  PolarBevConfig projection;  // must be what the model was trained on (lcnet_spec.json)
  std::size_t retrieval_candidates = 10;  // global-descriptor neighbours re-ranked by the head
  double min_score = 0.0;     // candidates with overlap probability below this are dropped, [0, 1]
  Status validate() const;
};

// One keyframe's descriptor (both parts L2-normalised; local per column).
struct LcNetDescriptor {
  std::vector<float> local;   // C × W, row-major [channel][column]
  std::vector<float> global;  // G
};

struct LcNetPairScore {
  double overlap = 0.0;  // probability in [0, 1]
  double logit = 0.0;
  double yaw = 0.0;      // [rad] rotation about z taking query to candidate coordinates
  double cos_yaw = 1.0, sin_yaw = 0.0;  // the head's raw (cos, sin)
};

class LcNetDetector final : public LoopDetector {
 public:
  static Expected<std::unique_ptr<LcNetDetector>> create(const LcNetConfig& config);
  ~LcNetDetector() override;
  LcNetDetector(const LcNetDetector&) = delete;
  LcNetDetector& operator=(const LcNetDetector&) = delete;

  std::string name() const override { return "lcnet"; }
  Status addKeyframe(const LoopKeyframe& keyframe) override;
  Expected<std::vector<LoopCandidate>> query(const LoopKeyframe& keyframe,
                                             const LoopQueryOptions& options) const override;
  std::size_t size() const override;
  void clear() override;
  Status save(std::vector<std::uint8_t>* blob) const override;
  Status load(const std::vector<std::uint8_t>& blob) override;

  const LcNetConfig& config() const { return config_; }
  std::size_t localChannels() const { return local_channels_; }
  std::size_t localWidth() const { return local_width_; }
  std::size_t globalDim() const { return global_dim_; }

  // The network pieces, for tests and tools. describeImage takes a projection (layout of
  // projectPolarBev); raw = true leaves the outputs unnormalised (as the ONNX graph gives them).
  Expected<LcNetDescriptor> describe(const PointCloud& cloud) const;
  Expected<LcNetDescriptor> describeImage(const std::vector<float>& bev, bool raw = false) const;
  Expected<LcNetPairScore> compare(const LcNetDescriptor& query, const LcNetDescriptor& candidate) const;

 private:
  struct Nets;
  struct Entry {
    KeyframeId id = 0;
    double stamp = 0.0;
    LcNetDescriptor descriptor;
  };
  LcNetDetector(const LcNetConfig& config, std::unique_ptr<Nets> nets);

  LcNetConfig config_;
  std::unique_ptr<Nets> nets_;  // cv::dnn::Net is stateful (forward is non-const): mutable use
  std::size_t local_channels_ = 0, local_width_ = 0, global_dim_ = 0;
  std::vector<Entry> entries_;
};

}  // namespace lvi::loop
