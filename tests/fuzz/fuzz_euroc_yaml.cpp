// EuRoC's sensor.yaml (cam0/imu0/leica0).
#include "fuzz_util.hpp"
#include "lvi/io/euroc.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  (void)lvi::io::readEurocSensorYaml(lvi::fuzz::writeInput("sensor.yaml", data, size));
  return 0;
}
