#include "lvi/loop/detector_factory.hpp"

// LC-Net: src/loop_lcnet/CMakeLists.txt links lvi_loop_lcnet into lvi_loop and defines LVI_LOOP_HAVE_LCNET; it includes
// its header here.
#if LVI_LOOP_HAVE_LCNET
#include "lvi/loop/lcnet_detector.hpp"
#endif

namespace lvi::loop {

Expected<std::unique_ptr<LoopDetector>> makeLoopDetector(const std::string& name,
                                                         const DetectorOptions& options) {
  if (name == "distance") {
    auto d = DistanceLoopDetector::create(options.distance);
    if (!d.ok()) return d.status();
    return std::unique_ptr<LoopDetector>(std::make_unique<DistanceLoopDetector>(std::move(d).value()));
  }
  if (name == "scancontext") {
    auto d = ScanContextDetector::create(options.scan_context);
    if (!d.ok()) return d.status();
    return std::unique_ptr<LoopDetector>(std::make_unique<ScanContextDetector>(std::move(d).value()));
  }
  if (name == "lcnet") {
#if LVI_LOOP_HAVE_LCNET
    // lcnet_model_path: "" → the shipped models (defaultLcNetModelDir()); a folder → its
    // lcnet_encoder.onnx and lcnet_head.onnx; a .onnx file → that encoder, the head beside it.
    LcNetConfig cfg;
    const std::string& p = options.lcnet_model_path;
    if (p.size() > 5 && p.compare(p.size() - 5, 5, ".onnx") == 0) {
      cfg.encoder_path = p;
      const auto slash = p.find_last_of('/');
      cfg.head_path = (slash == std::string::npos ? std::string(".") : p.substr(0, slash)) + "/lcnet_head.onnx";
    } else if (!p.empty()) {
      cfg.encoder_path = p + "/lcnet_encoder.onnx";
      cfg.head_path = p + "/lcnet_head.onnx";
    }
    auto d = LcNetDetector::create(cfg);
    if (!d.ok()) return d.status();
    return std::unique_ptr<LoopDetector>(std::move(d).value());
#else
    return Status::NotFound("lcnet detector not built");
#endif
  }
  std::string known;
  for (const auto& n : loopDetectorNames()) known += (known.empty() ? "" : ", ") + n;
  return Status::NotFound("unknown loop detector '" + name + "' (known: " + known + ")");
}

std::vector<std::string> loopDetectorNames() {
  return {"distance", "scancontext", "lcnet"};
}

}  // namespace lvi::loop
