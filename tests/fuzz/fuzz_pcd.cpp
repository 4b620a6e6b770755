// PCD clouds (ascii, binary, binary_compressed).
#include "fuzz_util.hpp"
#include "lvi/io/pcd.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  lvi::io::CloudReadStats stats;
  (void)lvi::io::readPcd(lvi::fuzz::writeInput("cloud.pcd", data, size), &stats);
  return 0;
}
