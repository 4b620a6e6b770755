// KITTI poses (12 or 13 values per line).
#include "fuzz_util.hpp"
#include "lvi/io/trajectory_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::vector<std::size_t> idx;
  auto r = lvi::io::readKittiPoses(lvi::fuzz::writeInput("poses.txt", data, size), &idx);
  if (r.ok() && r->size() != idx.size()) __builtin_trap();  // one index per pose, always
  return 0;
}
