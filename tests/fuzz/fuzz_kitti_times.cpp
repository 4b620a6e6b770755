// KITTI odometry times.txt.
#include "fuzz_util.hpp"
#include "lvi/io/trajectory_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)lvi::io::readTimesFile(lvi::fuzz::writeInput("times.txt", data, size));
  return 0;
}
