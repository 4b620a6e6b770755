// Loop detection hot paths: Scan Context descriptor computation on a simulated VLP-16 sweep, query
// time per keyframe against databases of 1k and 10k keyframes (Scan Context: ring-key k-d tree +
// column-shift re-ranking; distance detector: hash grid), and one geometric verification.
//
// The databases hold descriptors of real simulator sweeps (campus), each reused with a random
// column roll and height noise so that 10k keyframes need not be ray-cast.
#include <memory>
#include <random>

#include <benchmark/benchmark.h>

#include "lvi/loop/distance_detector.hpp"
#include "lvi/loop/scan_context_detector.hpp"
#include "lvi/loop/sim_keyframes.hpp"
#include "lvi/loop/verification.hpp"
#include "lvi/sim/scenario.hpp"

namespace {

using namespace lvi;
using namespace lvi::loop;

const SimKeyframeSource& campus() {
  static std::unique_ptr<SimKeyframeSource> src = [] {
    auto sc = sim::makeScenario("campus", {});
    SimKeyframeOptions o;
    o.spacing = 10.0;
    auto s = SimKeyframeSource::create(std::make_shared<sim::Scenario>(*sc), o);
    return std::make_unique<SimKeyframeSource>(std::move(s).value());
  }();
  return *src;
}

const std::vector<ScanContext>& baseDescriptors() {
  static std::vector<ScanContext> d = [] {
    std::vector<ScanContext> out;
    for (std::size_t i = 0; i < campus().size(); ++i)
      out.push_back(*makeScanContext(campus().cloud(i), ScanContextConfig{}));
    return out;
  }();
  return d;
}

ScanContext perturbed(const ScanContext& base, std::mt19937& rng) {
  ScanContext d = base;
  std::uniform_int_distribution<int> roll(0, d.num_sectors - 1);
  std::normal_distribution<float> n(0.0f, 0.1f);
  const int k = roll(rng);
  for (int s = 0; s < d.num_sectors; ++s)
    for (int r = 0; r < d.num_rings; ++r) {
      const float v = base.bins(r, (s + k) % d.num_sectors);
      d.bins(r, s) = v > 0.0f ? std::max(1e-3f, v + n(rng)) : 0.0f;
    }
  d.ring_key.resize(0);  // recomputed by the detector
  d.sector_key.resize(0);
  return d;
}

void BM_ScanContextDescriptor(benchmark::State& state) {
  const PointCloud c = campus().cloud(5);
  for (auto _ : state) {
    auto d = makeScanContext(c, ScanContextConfig{});
    benchmark::DoNotOptimize(d);
  }
  state.counters["points"] = static_cast<double>(c.size());
}
BENCHMARK(BM_ScanContextDescriptor)->Unit(benchmark::kMicrosecond);

void BM_ScanContextQuery(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto det = ScanContextDetector::create({});
  std::mt19937 rng(3);
  const auto& base = baseDescriptors();
  for (std::size_t i = 0; i < n; ++i) (void)det->addDescriptor(i, static_cast<double>(i), perturbed(base[i % base.size()], rng));
  LoopQueryOptions qo;
  qo.max_candidates = 3;
  std::size_t q = 0;
  for (auto _ : state) {
    const ScanContext& d = det->descriptor((q * 7919) % n);
    auto r = det->queryDescriptor(n + q, static_cast<double>(n + q) + 1e6, d, qo);
    benchmark::DoNotOptimize(r);
    ++q;
  }
  state.counters["database"] = static_cast<double>(n);
}
BENCHMARK(BM_ScanContextQuery)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

void BM_DistanceQuery(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  auto det = DistanceLoopDetector::create({});
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-500.0, 500.0);
  for (std::size_t i = 0; i < n; ++i) {
    LoopKeyframe kf;
    kf.id = i;
    kf.stamp = static_cast<double>(i);
    kf.T_world_lidar.translation() = Eigen::Vector3d(u(rng), u(rng), 0.0);
    (void)det->addKeyframe(kf);
  }
  LoopQueryOptions qo;
  LoopKeyframe q;
  q.id = n;
  q.stamp = 1e9;
  for (auto _ : state) {
    q.T_world_lidar.translation() = Eigen::Vector3d(u(rng), u(rng), 0.0);
    auto r = det->query(q, qo);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_DistanceQuery)->Arg(1000)->Arg(10000)->Unit(benchmark::kMicrosecond);

void BM_Verify(benchmark::State& state) {
  const PointCloud a = campus().cloud(3), b = campus().cloud(4);
  auto v = LoopVerifier::create({});
  for (auto _ : state) {
    auto r = v->verify(b, a, LoopCandidate{});
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_Verify)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
