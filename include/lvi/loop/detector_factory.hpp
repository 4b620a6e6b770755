// makeLoopDetector(): a LoopDetector by name, for tools and the facade's configuration.
//
//   "distance"     DistanceLoopDetector (odometry poses)         lvi/loop/distance_detector.hpp
//   "scancontext"  ScanContextDetector (polar height descriptor) lvi/loop/scan_context_detector.hpp
//   "lcnet"        the learned LC-Net detector (lvi/loop/lcnet_detector.hpp); until it is built
//                  in, NotFound("lcnet detector not built")
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/loop/distance_detector.hpp"
#include "lvi/loop/loop_detector.hpp"
#include "lvi/loop/scan_context_detector.hpp"

namespace lvi::loop {

struct DetectorOptions {
  DistanceDetectorConfig distance;
  ScanContextDetectorConfig scan_context;
  // LC-Net: the ONNX model file (lcnet options may grow here; see lcnet_detector.hpp).
  std::string lcnet_model_path;
};

Expected<std::unique_ptr<LoopDetector>> makeLoopDetector(const std::string& name,
                                                         const DetectorOptions& options = {});

// The names makeLoopDetector() knows in this build.
std::vector<std::string> loopDetectorNames();

}  // namespace lvi::loop
