// KITTI raw timestamps.txt ("2011-09-26 13:02:25.964389445" per line), and the single-stamp parser.
#include <string_view>

#include "fuzz_util.hpp"
#include "lvi/io/kitti_raw.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)lvi::io::parseKittiTimestamp(std::string_view(reinterpret_cast<const char*>(data), size));
  (void)lvi::io::readKittiTimestamps(lvi::fuzz::writeInput("timestamps.txt", data, size));
  return 0;
}
