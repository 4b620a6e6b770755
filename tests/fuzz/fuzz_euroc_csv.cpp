// EuRoC's CSV files: imu0/data.csv, state_groundtruth_estimate0/data.csv, leica0/data.csv and
// cam0/data.csv, all parsed from the same input.
#include "fuzz_util.hpp"
#include "lvi/io/euroc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = lvi::fuzz::writeInput("data.csv", data, size);
  (void)lvi::io::readEurocImu(p);
  (void)lvi::io::readEurocGroundTruth(p);
  (void)lvi::io::readEurocLeica(p);
  (void)lvi::io::readEurocImageList(p);
  return 0;
}
