// makeLoopDetector("lcnet"): the factory builds LC-Net from the shipped models, a folder or an
// encoder file, and reports a bad model path as an error.
#include <gtest/gtest.h>

#include "lvi/loop/detector_factory.hpp"
#include "lvi/loop/lcnet_detector.hpp"

namespace lvi::loop {
namespace {

TEST(LcNetFactory, BuildsFromDefaultFolderOrFileAndRejectsBadPaths) {
  auto d = makeLoopDetector("lcnet");
  ASSERT_TRUE(d.ok()) << d.status().toString();
  EXPECT_EQ((*d)->name(), "lcnet");
  EXPECT_EQ((*d)->size(), 0u);
  DetectorOptions o;
  o.lcnet_model_path = defaultLcNetModelDir();
  EXPECT_TRUE(makeLoopDetector("lcnet", o).ok());
  o.lcnet_model_path = defaultLcNetModelDir() + "/lcnet_encoder.onnx";
  EXPECT_TRUE(makeLoopDetector("lcnet", o).ok());
  o.lcnet_model_path = "/nonexistent/models";
  auto bad = makeLoopDetector("lcnet", o);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.status().code(), StatusCode::kIoError);
}

}  // namespace
}  // namespace lvi::loop
