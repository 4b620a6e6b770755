// PLY clouds (ascii, binary little and big endian headers).
#include "fuzz_util.hpp"
#include "lvi/io/ply.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  lvi::io::CloudReadStats stats;
  (void)lvi::io::readPly(lvi::fuzz::writeInput("cloud.ply", data, size), &stats);
  return 0;
}
