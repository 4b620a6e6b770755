// KITTI odometry calib.txt, and KITTI raw's calib_*_to_*.txt / calib_cam_to_cam.txt (same
// "key: values" layout).
#include "fuzz_util.hpp"
#include "lvi/io/kitti.hpp"
#include "lvi/io/kitti_raw.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto p = lvi::fuzz::writeInput("calib.txt", data, size);
  (void)lvi::io::readKittiOdometryCalib(p);
  (void)lvi::io::readKittiRigidCalib(p);
  (void)lvi::io::readKittiCamToCam(p);
  return 0;
}
