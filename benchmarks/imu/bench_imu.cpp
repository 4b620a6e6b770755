// IMU hot paths: one preintegration step (deltas, covariance, bias Jacobians) and one IMU factor
// evaluation with Jacobians.
#include <vector>

#include <benchmark/benchmark.h>

#include "lvi/imu/imu_factor.hpp"
#include "lvi/imu/preintegration.hpp"
#include "lvi/imu/propagation.hpp"
#include "preintegration_reference.hpp"  // tests/imu: reference kernels for the speed-up ratio

namespace {

using lvi::imu::ImuParams;
using lvi::imu::PreintegratedImu;
using lvi::imu::PreintegrationCovariance;

std::vector<lvi::ImuSample> makeSamples(int n) {
  std::vector<lvi::ImuSample> s(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double t = 0.005 * k;
    s[k].stamp = t;
    s[k].gyro_imu = Eigen::Vector3d(0.3 * std::sin(t), -0.2 * std::cos(1.3 * t), 0.5);
    s[k].acc_imu = Eigen::Vector3d(0.5 * std::cos(t), 0.2, 9.81 + 0.3 * std::sin(2 * t));
  }
  return s;
}

void integrate(benchmark::State& state, lvi::imu::ImuIntegrationScheme scheme,
               PreintegrationCovariance mode) {
  ImuParams p = ImuParams::adis16448();
  p.scheme = scheme;
  const auto samples = makeSamples(200);  // one keyframe interval of 1 s at 200 Hz
  PreintegratedImu pim(p, lvi::imu::ImuBias(), mode);
  for (auto _ : state) {
    pim.reset();
    for (const auto& s : samples) {
      lvi::Status st = pim.integrate(s);
      benchmark::DoNotOptimize(st);
    }
    benchmark::DoNotOptimize(pim.deltaP());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations() * samples.size()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_Integrate_Midpoint_15x15(benchmark::State& s) {
  integrate(s, lvi::imu::ImuIntegrationScheme::kMidpoint, PreintegrationCovariance::k15x15);
}
void BM_Integrate_Midpoint_9x9(benchmark::State& s) {
  integrate(s, lvi::imu::ImuIntegrationScheme::kMidpoint, PreintegrationCovariance::k9x9);
}
void BM_Integrate_Euler_15x15(benchmark::State& s) {
  integrate(s, lvi::imu::ImuIntegrationScheme::kEuler, PreintegrationCovariance::k15x15);
}
void BM_Integrate_Euler_9x9(benchmark::State& s) {
  integrate(s, lvi::imu::ImuIntegrationScheme::kEuler, PreintegrationCovariance::k9x9);
}
BENCHMARK(BM_Integrate_Midpoint_15x15);
BENCHMARK(BM_Integrate_Midpoint_9x9);
BENCHMARK(BM_Integrate_Euler_15x15);
BENCHMARK(BM_Integrate_Euler_9x9);

// The same 200-sample interval through the reference kernels of tests/imu/
// preintegration_reference.hpp (step only: no input checks, so slightly favourable to them):
// the previous implementation (dense 9×9 i-frame "half" covariance) and the textbook dense 15×15.
template <typename Kernel>
void referenceKernel(benchmark::State& state, lvi::imu::ImuIntegrationScheme scheme,
                     PreintegrationCovariance mode) {
  ImuParams p = ImuParams::adis16448();
  p.scheme = scheme;
  const auto samples = makeSamples(200);
  const bool midpoint = scheme == lvi::imu::ImuIntegrationScheme::kMidpoint;
  for (auto _ : state) {
    Kernel k(p, lvi::imu::ImuBias(), mode);
    for (std::size_t i = 1; i < samples.size(); ++i) {
      const auto& s0 = samples[i - 1];
      const auto& s1 = samples[i];
      if (midpoint) {
        k.step(0.5 * (s0.acc_imu + s1.acc_imu), 0.5 * (s0.gyro_imu + s1.gyro_imu),
               s1.stamp - s0.stamp);
      } else {
        k.step(s0.acc_imu, s0.gyro_imu, s1.stamp - s0.stamp);
      }
    }
    benchmark::DoNotOptimize(k.deltaP());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
  state.counters["ns_per_sample"] = benchmark::Counter(
      static_cast<double>(state.iterations() * samples.size()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

using lvi::imu::test::DenseReferencePreintegration;
using lvi::imu::test::PreviousPreintegrationKernel;
constexpr auto kMid = lvi::imu::ImuIntegrationScheme::kMidpoint;
constexpr auto kEul = lvi::imu::ImuIntegrationScheme::kEuler;
constexpr auto k15 = PreintegrationCovariance::k15x15;
constexpr auto k9 = PreintegrationCovariance::k9x9;
void BM_Previous_Midpoint_15x15(benchmark::State& s) { referenceKernel<PreviousPreintegrationKernel>(s, kMid, k15); }
void BM_Previous_Midpoint_9x9(benchmark::State& s) { referenceKernel<PreviousPreintegrationKernel>(s, kMid, k9); }
void BM_Previous_Euler_15x15(benchmark::State& s) { referenceKernel<PreviousPreintegrationKernel>(s, kEul, k15); }
void BM_Previous_Euler_9x9(benchmark::State& s) { referenceKernel<PreviousPreintegrationKernel>(s, kEul, k9); }
void BM_DenseReference_Midpoint_15x15(benchmark::State& s) { referenceKernel<DenseReferencePreintegration>(s, kMid, k15); }
BENCHMARK(BM_Previous_Midpoint_15x15);
BENCHMARK(BM_Previous_Midpoint_9x9);
BENCHMARK(BM_Previous_Euler_15x15);
BENCHMARK(BM_Previous_Euler_9x9);
BENCHMARK(BM_DenseReference_Midpoint_15x15);

struct FactorSetup {
  lvi::imu::ImuFactor factor;
  lvi::imu::ImuFactorState xi, xj;
};

FactorSetup makeFactor() {
  PreintegratedImu pim(ImuParams::adis16448());
  for (const auto& s : makeSamples(201)) (void)pim.integrate(s);
  auto f = lvi::imu::ImuFactor::create(pim);
  lvi::imu::ImuFactorState xi, xj;
  xi.R_world_imu = lvi::SO3d::exp(Eigen::Vector3d(0.1, 0.2, -0.3));
  xi.v_world_imu = Eigen::Vector3d(1.0, 0.5, 0.0);
  const auto pred = pim.predict({xi.R_world_imu, xi.p_world_imu, xi.v_world_imu}, {});
  xj.R_world_imu = pred.R_world_imu * lvi::SO3d::exp(Eigen::Vector3d(0.01, 0, 0));
  xj.p_world_imu = pred.p_world_imu + Eigen::Vector3d(0.05, 0, 0);
  xj.v_world_imu = pred.v_world_imu;
  return {*f, xi, xj};
}

void BM_ImuFactor_EvaluateTyped(benchmark::State& state) {
  const FactorSetup s = makeFactor();
  lvi::imu::ImuFactor::Residual r;
  lvi::imu::ImuFactor::StateJacobian Ji, Jj;
  for (auto _ : state) {
    s.factor.evaluate(s.xi, s.xj, &r, &Ji, &Jj);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(Ji);
    benchmark::DoNotOptimize(Jj);
  }
}
BENCHMARK(BM_ImuFactor_EvaluateTyped);

void BM_ImuFactor_EvaluateCeresStyleWhitened(benchmark::State& state) {
  const FactorSetup s = makeFactor();
  double pi[7], mi[9] = {1, 0.5, 0, 0, 0, 0, 0, 0, 0}, pj[7], mj[9] = {0};
  s.xi.R_world_imu.quaternion();
  auto fill = [](const lvi::imu::ImuFactorState& x, double* p, double* m) {
    const auto& q = x.R_world_imu.quaternion();
    p[0] = q.x(); p[1] = q.y(); p[2] = q.z(); p[3] = q.w();
    for (int k = 0; k < 3; ++k) { p[4 + k] = x.p_world_imu[k]; m[k] = x.v_world_imu[k]; }
  };
  fill(s.xi, pi, mi);
  fill(s.xj, pj, mj);
  const double* params[4] = {pi, mi, pj, mj};
  double res[15], J0[15 * 7], J1[15 * 9], J2[15 * 7], J3[15 * 9];
  double* jac[4] = {J0, J1, J2, J3};
  for (auto _ : state) {
    bool ok = s.factor.evaluate(params, res, jac);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(res);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_ImuFactor_EvaluateCeresStyleWhitened);

// One filter step: mean, F_x, F_w and the 17x17 covariance.
void BM_Propagate_NavState(benchmark::State& state) {
  const ImuParams p = ImuParams::adis16448();
  lvi::imu::NavState x;
  x.get<lvi::imu::tag::gravity_dir>() = lvi::S2d(Eigen::Vector3d(0, 0, -1));
  Eigen::Matrix<double, 17, 17> P = Eigen::Matrix<double, 17, 17>::Identity() * 1e-4;
  const Eigen::Vector3d acc(0.1, 0.2, 9.8), gyro(0.01, -0.02, 0.3);
  for (auto _ : state) {
    lvi::Status st = lvi::imu::propagate(p, acc, gyro, 0.005, &x, &P);
    benchmark::DoNotOptimize(st);
    benchmark::DoNotOptimize(P);
  }
}
BENCHMARK(BM_Propagate_NavState);

// Deskew: building the sweep trajectory (0.1 s, 20 IMU intervals) and one pose query per point.
void BM_SweepTrajectory_Build(benchmark::State& state) {
  const auto samples = makeSamples(30);
  lvi::imu::ImuAnchorState end;
  for (auto _ : state) {
    auto tr = lvi::imu::ImuSweepTrajectory::fromEnd(samples, 0.02, 0.12, end);
    benchmark::DoNotOptimize(tr);
  }
}
BENCHMARK(BM_SweepTrajectory_Build);

void BM_SweepTrajectory_QueryPerPoint(benchmark::State& state) {
  const auto samples = makeSamples(30);
  lvi::imu::ImuAnchorState end;
  const auto tr = lvi::imu::ImuSweepTrajectory::fromEnd(samples, 0.02, 0.12, end);
  // Points sorted by time, as a spinning LiDAR delivers them: the interval hint is reused.
  const int n = 10000;
  for (auto _ : state) {
    std::size_t k = 0;
    for (int i = 0; i < n; ++i) {
      const double t = 0.02 + 0.1 * i / n;
      while (k + 1 < tr->numIntervals() && t >= tr->intervalStart(k + 1)) ++k;
      const lvi::SE3d T = tr->poseInInterval(k, t);
      benchmark::DoNotOptimize(T);
    }
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_SweepTrajectory_QueryPerPoint);

void BM_SweepTrajectory_QueryWithSearch(benchmark::State& state) {
  const auto samples = makeSamples(30);
  lvi::imu::ImuAnchorState end;
  const auto tr = lvi::imu::ImuSweepTrajectory::fromEnd(samples, 0.02, 0.12, end);
  double t = 0.02;
  for (auto _ : state) {
    const lvi::SE3d T = tr->T_world_imu(t);
    benchmark::DoNotOptimize(T);
    t += 1e-5;
    if (t > 0.12) t = 0.02;
  }
}
BENCHMARK(BM_SweepTrajectory_QueryWithSearch);

}  // namespace

BENCHMARK_MAIN();
