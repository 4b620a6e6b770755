// MulRan Ouster .bin scans (exactly 64 x 1024 points of float32 x y z intensity). Inputs of the
// wrong size are rejected early; run with -max_len=1048577 to reach the point loop.
#include "fuzz_util.hpp"
#include "lvi/io/mulran.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  lvi::io::CloudReadStats stats;
  (void)lvi::io::readMulranOusterBin(lvi::fuzz::writeInput("scan.bin", data, size), 0.0, &stats);
  return 0;
}
