// KITTI .bin scans (float32 x y z reflectance).
#include "fuzz_util.hpp"
#include "lvi/io/kitti.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  lvi::io::CloudReadStats stats;
  auto r = lvi::io::readKittiBin(lvi::fuzz::writeInput("scan.bin", data, size), 1.0, &stats);
  return 0;
}
