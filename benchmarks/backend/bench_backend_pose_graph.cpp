// Side-by-side: lvi::backend's PoseGraph against the formulation of Ceres' pose_graph_3d example
// (ceres_example_formulation.hpp) on the benchmark graphs, with the same solver options
// (Levenberg–Marquardt, SPARSE_NORMAL_CHOLESKY with SuiteSparse, at most 200 iterations, Ceres'
// default tolerances, one thread). Variants:
//   CeresExample/<graph>   the example's formulation from the file's initial guess;
//   LviSameInit/<graph>    ours from the same initial guess;
//   LviChordal/<graph>     ours with chordal initialisation (its time included);
//   LviPlanar*/<graph>     2D graphs only: the same two with PoseGraphOptions::planar (3 unknowns
//                          per pose, z/roll/pitch held by the parametrisation), as lvi_pose_graph
//                          solves 2D files by default.
// Counters: cost = ½ Σ ‖U Log(T̃⁻¹ X_i⁻¹ X_j)‖² evaluated on each final solution with the same
// code, sesync_f = the SE-Sync objective, g2o_chi2, iterations.
//
// Graphs: LVI_DATA_DIR/pose_graphs; LVI_BENCH_GRAPHS=all (or a comma list of file names) selects
// them; by default only the small ones run (fast smoke runs).
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "ceres_example_formulation.hpp"
#include "lvi/backend/graph_metrics.hpp"
#include "lvi/backend/pose_graph.hpp"

namespace {

namespace fs = std::filesystem;
using lvi::backend::PoseGraphFile;

ceres::Solver::Options sharedOptions() {
  ceres::Solver::Options o;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  o.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  o.max_num_iterations = 200;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  // LVI_BENCH_TR_RADIUS: the first LM trust-region radius, the same for every formulation
  // (default Ceres' 1e4).
  if (const char* r = std::getenv("LVI_BENCH_TR_RADIUS")) o.initial_trust_region_radius = std::atof(r);
  return o;
}

lvi::backend::PoseGraphOptions lviOptions() {
  const ceres::Solver::Options c = sharedOptions();
  lvi::backend::PoseGraphOptions o;
  o.max_iterations = c.max_num_iterations;
  o.function_tolerance = c.function_tolerance;
  o.gradient_tolerance = c.gradient_tolerance;
  o.parameter_tolerance = c.parameter_tolerance;
  o.initial_trust_region_radius = c.initial_trust_region_radius;
  o.linear_solver = c.linear_solver_type;
  o.sparse_library = c.sparse_linear_algebra_library_type;
  o.num_threads = 1;
  return o;
}

void report(benchmark::State& state, const PoseGraphFile& graph, const std::map<lvi::backend::PoseId, lvi::SE3d>& poses,
            int iterations) {
  auto costs = lvi::backend::evaluateGraphCosts(graph, poses);
  if (!costs.ok()) {
    state.SkipWithError(costs.status().toString().c_str());
    return;
  }
  state.counters["cost"] = costs->geodesic_chi2 / 2;
  state.counters["sesync_f"] = costs->sesync_objective;
  state.counters["g2o_chi2"] = costs->g2o_chi2;
  state.counters["iterations"] = iterations;
}

void BM_CeresExample(benchmark::State& state, const PoseGraphFile& graph) {
  for (auto _ : state) {
    lvi::bench::CeresExampleState s;
    const auto summary = lvi::bench::solveCeresExample(graph, sharedOptions(), &s);
    state.PauseTiming();
    std::map<lvi::backend::PoseId, lvi::SE3d> poses;
    for (const auto& [id, p] : s.p) poses[id] = lvi::SE3d(s.q[id], p);
    report(state, graph, poses, static_cast<int>(summary.iterations.size()) - 1);
    state.ResumeTiming();
  }
}

void BM_Lvi(benchmark::State& state, const PoseGraphFile& graph, bool chordal, bool planar) {
  for (auto _ : state) {
    auto pg = lvi::backend::buildPoseGraph(graph);
    if (!pg.ok()) {
      state.SkipWithError(pg.status().toString().c_str());
      return;
    }
    if (chordal) {
      const auto st = pg->initialize(lvi::backend::Initialization::kChordal);
      if (!st.ok()) {
        state.SkipWithError(st.toString().c_str());
        return;
      }
    }
    lvi::backend::PoseGraphOptions options = lviOptions();
    options.planar = planar;
    auto summary = pg->optimize(options);
    if (!summary.ok()) {
      state.SkipWithError(summary.status().toString().c_str());
      return;
    }
    state.PauseTiming();
    report(state, graph, pg->poses(), summary->iterations);
    state.ResumeTiming();
  }
}

std::vector<std::string> selectedGraphs(const fs::path& dir) {
  const char* env = std::getenv("LVI_BENCH_GRAPHS");
  const std::string sel = env ? env : "";
  std::vector<std::string> names;
  if (sel == "all") {
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string name = e.path().filename().string();
      if (name == "sphere2500_groundtruth.txt") continue;
      if (e.path().extension() == ".g2o" || e.path().extension() == ".txt") names.push_back(name);
    }
    std::sort(names.begin(), names.end());
  } else if (!sel.empty()) {
    std::stringstream ss(sel);
    std::string n;
    while (std::getline(ss, n, ',')) names.push_back(n);
  } else {
    names = {"tinyGrid3D.g2o", "smallGrid3D.g2o", "pose3example.txt", "noisyToyGraph.txt"};
  }
  return names;
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  const char* data = std::getenv("LVI_DATA_DIR");
  std::vector<std::unique_ptr<PoseGraphFile>> graphs;  // outlive the benchmarks
  if (data != nullptr) {
    const fs::path dir = fs::path(data) / "pose_graphs";
    for (const std::string& name : selectedGraphs(dir)) {
      lvi::backend::GraphReadOptions ro;
      ro.repair_information = true;  // cubicle.g2o has indefinite information matrices
      auto g = lvi::backend::readPoseGraph((dir / name).string(), ro);
      if (!g.ok()) continue;
      graphs.push_back(std::make_unique<PoseGraphFile>(std::move(*g)));
      const PoseGraphFile& graph = *graphs.back();
      const std::string stem = fs::path(name).stem().string();
      benchmark::RegisterBenchmark(("CeresExample/" + stem).c_str(), BM_CeresExample, std::cref(graph))
          ->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("LviSameInit/" + stem).c_str(), BM_Lvi, std::cref(graph), false, false)
          ->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("LviChordal/" + stem).c_str(), BM_Lvi, std::cref(graph), true, false)
          ->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
      if (graph.planar) {
        benchmark::RegisterBenchmark(("LviPlanarSameInit/" + stem).c_str(), BM_Lvi, std::cref(graph), false, true)
            ->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
        benchmark::RegisterBenchmark(("LviPlanarChordal/" + stem).c_str(), BM_Lvi, std::cref(graph), true, true)
            ->Iterations(1)->UseRealTime()->Unit(benchmark::kMillisecond);
      }
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
