// Geometric verification (lvi/loop/verification.hpp) per pair, on the pairs a loop evaluation
// verifies: simulator revisits (campus and tunnel_loop, the guess a Scan Context yaw), wrong places
// (the same queries against keyframes > 100 m away: what most top-1 candidates of an evaluation
// are) and, with LVI_DATA_DIR, KITTI 00 consecutive scans (HDL-64E, identity guess).
//
// Counters: pairs per iteration, accepted per iteration, and for the true pairs the mean pose
// error [m, deg] of the accepted constraints against ground truth — so a faster verifier can be
// checked for accuracy in the same run. CPU time per iteration / pairs = time per pair.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "lvi/io/kitti.hpp"
#include "lvi/loop/scan_context.hpp"
#include "lvi/loop/sim_keyframes.hpp"
#include "lvi/loop/verification.hpp"
#include "lvi/sim/scenario.hpp"

namespace {

using namespace lvi;
using namespace lvi::loop;

struct Pair {
  PointCloud query, match;
  LoopCandidate candidate;
  bool has_truth = false;
  SE3d T_match_query_gt;
};

struct PairSets {
  std::vector<Pair> revisits, wrong, kitti;
};

// Up to `n` revisit pairs (nearest older keyframe within 3 m, > 25 keyframes back) and as many
// wrong pairs (the same query against a keyframe > 100 m away), every `stride` keyframes.
void simPairs(const std::string& scenario, double spacing, std::size_t first, std::size_t stride,
              int n, PairSets* out) {
  auto sc = sim::makeScenario(scenario, {});
  if (!sc.ok()) return;
  SimKeyframeOptions o;
  o.spacing = spacing;
  auto src = SimKeyframeSource::create(std::make_shared<sim::Scenario>(*sc), o);
  if (!src.ok()) return;
  const auto& kf = src->keyframes();
  const ScanContextConfig scc;
  int found = 0;
  for (std::size_t i = first; i < kf.size() && found < n; i += stride) {
    std::size_t best = kf.size();
    double bd = 3.0;
    for (std::size_t j = 0; j + 25 < i; ++j) {
      const double d = (kf[j].T_world_lidar.translation() - kf[i].T_world_lidar.translation()).norm();
      if (d < bd) { bd = d; best = j; }
    }
    if (best == kf.size()) continue;
    ++found;
    Pair p;
    p.query = src->cloud(i);
    p.match = src->cloud(best);
    p.candidate.query_id = i;
    p.candidate.match_id = best;
    p.candidate.yaw =
        scanContextDistance(*makeScanContext(p.query, scc), *makeScanContext(p.match, scc), 60).yaw;
    p.has_truth = true;
    p.T_match_query_gt = kf[best].T_world_lidar.inverse() * kf[i].T_world_lidar;
    for (std::size_t j = 0; j < i; j += 17) {
      if ((kf[j].T_world_lidar.translation() - kf[i].T_world_lidar.translation()).norm() < 100) continue;
      Pair w;
      w.query = p.query;
      w.match = src->cloud(j);
      w.candidate = p.candidate;
      w.candidate.match_id = j;
      out->wrong.push_back(std::move(w));
      break;
    }
    out->revisits.push_back(std::move(p));
  }
}

const PairSets& pairs() {
  static const std::unique_ptr<PairSets> sets = [] {
    auto s = std::make_unique<PairSets>();
    simPairs("campus", 4.0, 60, 3, 6, s.get());
    simPairs("tunnel_loop", 4.0, 360, 7, 6, s.get());
    const char* dir = std::getenv("LVI_DATA_DIR");
    if (dir != nullptr) {
      std::vector<PointCloud> scans;
      for (int i = 0; i < 4; ++i) {
        char name[64];
        std::snprintf(name, sizeof(name), "/kitti_00_first6/%06d.bin", i);
        auto c = io::readKittiBin(std::string(dir) + name);
        if (!c.ok()) break;
        scans.push_back(std::move(c).value());
      }
      for (std::size_t i = 0; i + 1 < scans.size(); ++i) {
        Pair p;
        p.query = scans[i + 1];
        p.match = scans[i];
        s->kitti.push_back(std::move(p));
      }
    }
    return s;
  }();
  return *sets;
}

// Arg: 0 simulator revisits, 1 wrong places, 2 KITTI consecutive scans.
void BM_VerifyPairs(benchmark::State& state) {
  const PairSets& sets = pairs();
  const std::vector<Pair>& ps =
      state.range(0) == 0 ? sets.revisits : state.range(0) == 1 ? sets.wrong : sets.kitti;
  if (ps.empty()) {
    state.SkipWithError("no pairs (KITTI needs LVI_DATA_DIR)");
    return;
  }
  auto v = LoopVerifier::create({});
  if (!v.ok()) {
    state.SkipWithError(v.status().toString().c_str());
    return;
  }
  std::size_t accepted = 0, with_truth = 0, iterations = 0;
  double err_t = 0.0, err_r = 0.0;
  for (auto _ : state) {
    accepted = with_truth = iterations = 0;
    err_t = err_r = 0.0;
    for (const Pair& p : ps) {
      auto r = v->verify(p.query, p.match, p.candidate);
      benchmark::DoNotOptimize(r);
      if (r.ok()) iterations += static_cast<std::size_t>(r->iterations);
      if (!r.ok() || !r->accepted) continue;
      ++accepted;
      if (!p.has_truth) continue;
      const SE3d e = p.T_match_query_gt.inverse() * r->T_match_query;
      err_t += e.translation().norm();
      err_r += e.so3().log().norm() * 180.0 / M_PI;
      ++with_truth;
    }
  }
  state.counters["pairs"] = static_cast<double>(ps.size());
  state.counters["accepted"] = static_cast<double>(accepted);
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(ps.size());
  state.counters["per_pair"] = benchmark::Counter(
      static_cast<double>(ps.size()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  if (with_truth > 0) {
    state.counters["err_m"] = err_t / static_cast<double>(with_truth);
    state.counters["err_deg"] = err_r / static_cast<double>(with_truth);
  }
  static const char* kLabels[] = {"sim revisits (campus + tunnel_loop)", "wrong places",
                                  "KITTI 00 consecutive"};
  state.SetLabel(kLabels[state.range(0)]);
}
BENCHMARK(BM_VerifyPairs)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
