// TUM trajectories ("stamp tx ty tz qx qy qz qw").
#include <cmath>

#include "fuzz_util.hpp"
#include "lvi/io/trajectory_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  lvi::io::TrajectoryReadStats stats;
  auto r = lvi::io::readTumTrajectory(lvi::fuzz::writeInput("traj.txt", data, size), &stats);
  if (r.ok()) {
    for (std::size_t i = 1; i < r->size(); ++i) {
      if (!((*r)[i].stamp > (*r)[i - 1].stamp)) __builtin_trap();  // documented: increasing
    }
    for (const auto& p : *r) {
      if (!p.T_world_body.isFinite()) __builtin_trap();           // documented: finite
    }
  }
  return 0;
}
