// Fixed-work driver for instruction counts of one preintegration step (no timing, no Google
// Benchmark): integrates `reps` keyframe intervals of the 200 samples of bench_imu and prints a
// checksum. Ir per sample = (Ir(reps = N) − Ir(reps = 0)) / (200 N), e.g.
//   valgrind --tool=callgrind --callgrind-out-file=/dev/null imu_step_driver new midpoint 15 50
// kernel: new = PreintegratedImu::integrate(ImuSample) (with its input checks); prev / dense =
// the reference kernels of tests/imu/preintegration_reference.hpp (step only).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "lvi/imu/preintegration.hpp"
#include "preintegration_reference.hpp"

namespace {

template <typename Kernel>
double runReference(const lvi::imu::ImuParams& p, lvi::imu::PreintegrationCovariance mode,
                    const std::vector<lvi::ImuSample>& samples, int reps) {
  const bool midpoint = p.scheme == lvi::imu::ImuIntegrationScheme::kMidpoint;
  double checksum = 0.0;
  for (int r = 0; r < reps; ++r) {
    Kernel k(p, lvi::imu::ImuBias(), mode);
    for (std::size_t i = 1; i < samples.size(); ++i) {
      const auto& s0 = samples[i - 1];
      const auto& s1 = samples[i];
      const double dt = s1.stamp - s0.stamp;
      if (midpoint) {
        k.step(0.5 * (s0.acc_imu + s1.acc_imu), 0.5 * (s0.gyro_imu + s1.gyro_imu), dt);
      } else {
        k.step(s0.acc_imu, s0.gyro_imu, dt);
      }
    }
    checksum += k.deltaP().sum() + k.covariance().trace();
  }
  return checksum;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 5) {
    std::fprintf(stderr, "usage: %s new|prev|dense euler|midpoint 9|15 reps\n", argv[0]);
    return 2;
  }
  lvi::imu::ImuParams p = lvi::imu::ImuParams::adis16448();
  p.scheme = std::strcmp(argv[2], "euler") == 0 ? lvi::imu::ImuIntegrationScheme::kEuler
                                                : lvi::imu::ImuIntegrationScheme::kMidpoint;
  const auto mode = std::atoi(argv[3]) == 9 ? lvi::imu::PreintegrationCovariance::k9x9
                                            : lvi::imu::PreintegrationCovariance::k15x15;
  const int reps = std::atoi(argv[4]);
  std::vector<lvi::ImuSample> samples(200);
  for (int k = 0; k < 200; ++k) {  // the samples of bench_imu
    const double t = 0.005 * k;
    samples[k].stamp = t;
    samples[k].gyro_imu = Eigen::Vector3d(0.3 * std::sin(t), -0.2 * std::cos(1.3 * t), 0.5);
    samples[k].acc_imu = Eigen::Vector3d(0.5 * std::cos(t), 0.2, 9.81 + 0.3 * std::sin(2 * t));
  }
  double checksum = 0.0;
  if (std::strcmp(argv[1], "prev") == 0) {
    checksum = runReference<lvi::imu::test::PreviousPreintegrationKernel>(p, mode, samples, reps);
  } else if (std::strcmp(argv[1], "dense") == 0) {
    checksum = runReference<lvi::imu::test::DenseReferencePreintegration>(p, mode, samples, reps);
  } else {
    lvi::imu::PreintegratedImu pim(p, lvi::imu::ImuBias(), mode);
    for (int r = 0; r < reps; ++r) {
      pim.reset();
      for (const auto& s : samples) (void)pim.integrate(s);
      checksum += pim.deltaP().sum() + pim.covariance().trace();
    }
  }
  std::printf("checksum %.17g\n", checksum);
  return 0;
}
