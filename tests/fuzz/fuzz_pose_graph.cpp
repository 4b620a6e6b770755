// g2o and TORO pose graphs, from memory (both the strict and the repairing reader).
#include <string>

#include "lvi/backend/graph_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)lvi::backend::parsePoseGraph(text, "fuzz");
  lvi::backend::GraphReadOptions opt;
  opt.repair_information = true;
  auto r = lvi::backend::parsePoseGraph(text, "fuzz", opt);
  if (r.ok()) (void)lvi::backend::formatPoseGraph(*r, r->format);
  return 0;
}
