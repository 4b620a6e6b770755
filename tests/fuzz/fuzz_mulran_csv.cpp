// MulRan's CSV files: global_pose.csv directly, and data_stamp.csv, xsens_imu.csv and gps.csv
// through openMulran() on a folder holding the input as each of them (events are read to the end).
#include "fuzz_util.hpp"
#include "lvi/io/mulran.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)lvi::io::readMulranGlobalPose(lvi::fuzz::writeInput("mulran/global_pose.csv", data, size));
  lvi::fuzz::writeInput("mulran/sensor_data/data_stamp.csv", data, size);
  lvi::fuzz::writeInput("mulran/sensor_data/xsens_imu.csv", data, size);
  lvi::fuzz::writeInput("mulran/sensor_data/gps.csv", data, size);
  auto src = lvi::io::openMulran(lvi::fuzz::scratchDir() / "mulran");
  if (src.ok()) {
    for (int i = 0; i < 100000; ++i) {
      auto e = (*src)->next();
      if (!e.ok() || !e->has_value()) break;
    }
  }
  return 0;
}
