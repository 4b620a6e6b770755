// KITTI raw oxts/data/NNNNNNNNNN.txt (30 values per line).
#include "fuzz_util.hpp"
#include "lvi/io/kitti_raw.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)lvi::io::readOxtsFile(lvi::fuzz::writeInput("oxts.txt", data, size));
  return 0;
}
