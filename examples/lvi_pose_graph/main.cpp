// lvi_pose_graph: optimise a g2o / TORO pose graph with lvi::backend.
//
//   lvi_pose_graph IN.g2o --out OUT.g2o [--init chordal|odometry|none] [--robust none|huber|cauchy|dcs|gnc]
//                  [--robust-scale S] [--objective geodesic|chordal] [--max-iterations N]
//                  [--solver SOLVER] [--format g2o|toro]
//   lvi_pose_graph --table DIR [--graphs a.g2o,b.g2o]   the Markdown table of docs/backend.md
//   lvi_pose_graph IN --solvers     time the linear solvers on one graph (docs/backend.md)
//   lvi_pose_graph IN --certify     also refine on the SE-Sync objective and run its dual
//                                   certificate (lvi/backend/optimality_certificate.hpp)
//   lvi_pose_graph --certify-table DIR [--graphs ...]   the certificate table of docs/backend.md
//
// SOLVER: snc (SPARSE_NORMAL_CHOLESKY, SuiteSparse), snc-eigen (same, Eigen), sparse-schur, cgnr,
// iterative-schur. Prints the cost before and after (Ceres' ½Σ‖r‖², g2o χ², SE-Sync objective),
// iterations and wall time.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "lvi/backend/graph_io.hpp"
#include "lvi/backend/graph_metrics.hpp"
#include "lvi/backend/optimality_certificate.hpp"
#include "lvi/backend/pose_graph.hpp"

namespace fs = std::filesystem;
using namespace lvi::backend;  // an example binary, not a header

namespace {

struct Args {
  std::string in, out, table_dir;
  std::string init = "chordal", robust = "none", objective = "geodesic", solver = "snc", format = "g2o";
  double robust_scale = -1;
  int max_iterations = 100;
  double tr_radius = -1;  // --tr-radius: PoseGraphOptions::initial_trust_region_radius (default: its default)
  bool solvers = false;
  bool report = false;
  bool no_planar = false;  // 2D files: optimise all 6 DoF of the lifted poses (default: 3, planar)
  bool certify = false;
  std::string certify_dir;
  std::string graphs;  // --table: comma list of file names (default: all)
};

// The tool repairs information matrices that are not positive definite (cubicle.g2o has some)
// and says so; the library's default is to reject them.
GraphReadOptions readOptions() {
  GraphReadOptions o;
  o.repair_information = true;
  return o;
}

int usage() {
  std::fprintf(stderr,
               "usage: lvi_pose_graph IN.g2o [--out OUT.g2o] [--init chordal|odometry|none]\n"
               "         [--robust none|huber|cauchy|dcs|gnc] [--robust-scale S] [--objective geodesic|chordal]\n"
               "         [--max-iterations N] [--solver snc|snc-eigen|sparse-schur|cgnr|iterative-schur]\n"
               "         [--format g2o|toro] [--solvers] [--no-planar]\n"
               "       lvi_pose_graph --table DIR\n");
  return 2;
}

bool setSolver(const std::string& s, PoseGraphOptions* o) {
  o->sparse_library = ceres::SUITE_SPARSE;
  if (s == "snc") o->linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
  else if (s == "snc-eigen") { o->linear_solver = ceres::SPARSE_NORMAL_CHOLESKY; o->sparse_library = ceres::EIGEN_SPARSE; }
  else if (s == "sparse-schur") o->linear_solver = ceres::SPARSE_SCHUR;
  else if (s == "cgnr") o->linear_solver = ceres::CGNR;
  else if (s == "iterative-schur") o->linear_solver = ceres::ITERATIVE_SCHUR;
  else return false;
  return true;
}

bool makeOptions(const Args& a, PoseGraphOptions* o, lvi::backend::Initialization* init) {
  o->max_iterations = a.max_iterations;
  if (a.tr_radius > 0) o->initial_trust_region_radius = a.tr_radius;
  o->full_report = a.report;
  if (!setSolver(a.solver, o)) return false;
  if (a.objective == "chordal") o->objective = Objective::kChordal;
  else if (a.objective != "geodesic") return false;
  if (a.init == "chordal") *init = Initialization::kChordal;
  else if (a.init == "odometry") *init = Initialization::kOdometry;
  else if (a.init == "none") *init = Initialization::kNone;
  else return false;
  if (a.robust == "gnc") o->gnc = true;
  else if (a.robust == "huber") { o->loop_kernel = RobustKernel::kHuber; o->loop_kernel_scale = a.robust_scale > 0 ? a.robust_scale : 3.0; }
  else if (a.robust == "cauchy") { o->loop_kernel = RobustKernel::kCauchy; o->loop_kernel_scale = a.robust_scale > 0 ? a.robust_scale : 3.0; }
  else if (a.robust == "dcs") { o->loop_kernel = RobustKernel::kDcs; o->loop_kernel_scale = a.robust_scale > 0 ? a.robust_scale : 10.0; }
  else if (a.robust != "none") return false;
  if (o->gnc && a.robust_scale > 0) o->gnc_options.inlier_threshold_sq = a.robust_scale;
  return true;
}

struct RunResult {
  GraphCosts before, after;
  double cost_before = 0, cost_after = 0, init_s = 0, solve_s = 0;
  int iterations = 0;
  bool usable = false;
  size_t rejected = 0;
  std::string report;
};

lvi::Expected<RunResult> run(PoseGraphFile* file, const PoseGraphOptions& options, Initialization init) {
  auto pg = buildPoseGraph(*file);
  if (!pg.ok()) return pg.status();
  RunResult r;
  auto before = evaluateGraphCosts(*file, pg->poses());
  if (!before.ok()) return before.status();
  r.before = *before;
  const auto t0 = std::chrono::steady_clock::now();
  LVI_RETURN_IF_ERROR(pg->initialize(init));
  r.init_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto summary = pg->optimize(options);
  if (!summary.ok()) return summary.status();
  r.cost_before = summary->initial_cost;
  r.cost_after = summary->final_cost;
  r.solve_s = summary->time_s;
  r.iterations = summary->iterations;
  r.usable = summary->usable;
  r.rejected = summary->rejected_loops.size();
  r.report = summary->full_report;
  copyEstimates(*pg, file);
  auto after = evaluateGraphCosts(*file, pg->poses());
  if (!after.ok()) return after.status();
  r.after = *after;
  return r;
}

// f* of the SE-Sync paper (Rosen et al., IJRR 2019, Tables 1 and 3), see docs/backend.md.
double referenceOptimum(const std::string& name) {
  static const std::map<std::string, double> kRef = {
      {"sphere2500", 1.687e3}, {"torus3D", 2.423e4},   {"parking-garage", 1.263e0}, {"cubicle", 7.171e2},
      {"CSAIL", 3.170e1},      {"intel", 5.235e1},     {"manhattan", 6.432e3},      {"city10000", 6.386e2},
      {"MIT", 6.115e1},        {"kitti_00", 1.258e2},
  };
  auto it = kRef.find(name);
  return it == kRef.end() ? -1.0 : it->second;
}

int table(const std::string& dir, const std::string& only) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string ext = entry.path().extension().string();
    if (!only.empty() && ("," + only + ",").find("," + entry.path().filename().string() + ",") == std::string::npos) continue;
    if (ext == ".g2o" || ext == ".txt") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::printf("| graph | poses | edges | Ceres cost ½Σ‖r‖² | g2o χ² | SE-Sync f (geodesic opt.) | SE-Sync f (chordal-objective opt.) | SE-Sync f* (paper) | iterations | init [s] | solve [s] | usable |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|:---:|\n");
  for (const fs::path& path : files) {
    auto file = readPoseGraph(path.string(), readOptions());
    if (!file.ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), file.status().toString().c_str());
      continue;
    }
    if (path.filename() == "sphere2500_groundtruth.txt") continue;  // noise-free measurements: cost 0
    PoseGraphOptions options;
    options.planar = file->planar;
    auto r = run(&*file, options, Initialization::kChordal);
    if (!r.ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), r.status().toString().c_str());
      continue;
    }
    // Chordal-objective refinement from the geodesic optimum: the SE-Sync objective's minimum.
    PoseGraphOptions chordal = options;
    chordal.objective = Objective::kChordal;
    PoseGraphFile refined = *file;
    auto rc = run(&refined, chordal, Initialization::kNone);
    const std::string stem = path.stem().string();
    const double ref = referenceOptimum(stem);
    char refbuf[32] = "–";
    if (ref > 0) std::snprintf(refbuf, sizeof refbuf, "%.4g", ref);
    std::printf("| %s%s | %zu | %zu | %.6g | %.6g | %.6g | %.6g | %s | %d | %.3f | %.3f | %s |\n", stem.c_str(),
                file->planar ? " (2D)" : "", file->vertices.size(), file->edges.size(), r->cost_after,
                r->after.g2o_chi2, r->after.sesync_objective, rc.ok() ? rc->after.sesync_objective : -1.0, refbuf,
                r->iterations, r->init_s, r->solve_s, r->usable ? "yes" : "no");
    std::fflush(stdout);
  }
  return 0;
}

// Chordal init + geodesic LM (our pipeline), then LM on the SE-Sync objective, then the
// certificate. CPU seconds of the certificate from std::clock (the machine is shared).
struct CertifyResult {
  RunResult geodesic, chordal;
  OptimalityCertificate cert;
  double cert_cpu_s = 0;
};

lvi::Expected<CertifyResult> certifyRun(const PoseGraphFile& in, bool planar) {
  CertifyResult out;
  PoseGraphFile file = in;
  PoseGraphOptions options;
  options.planar = planar;
  auto r = run(&file, options, Initialization::kChordal);
  if (!r.ok()) return r.status();
  out.geodesic = *r;
  options.objective = Objective::kChordal;
  auto rc = run(&file, options, Initialization::kNone);
  if (!rc.ok()) return rc.status();
  out.chordal = *rc;
  const std::clock_t c0 = std::clock();
  auto cert = certifyOptimality(file, file.vertices);
  out.cert_cpu_s = double(std::clock() - c0) / CLOCKS_PER_SEC;
  if (!cert.ok()) return cert.status();
  out.cert = *cert;
  return out;
}

int certifyTable(const std::string& dir, const std::string& only) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string ext = entry.path().extension().string();
    if (!only.empty() && ("," + only + ",").find("," + entry.path().filename().string() + ",") == std::string::npos) continue;
    if (ext == ".g2o" || ext == ".txt") files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  std::printf("| graph | d | poses | SE-Sync f (geodesic opt.) | f (SE-Sync-objective opt.) | dual bound Σ tr Λ | λ_min(Q − Λ) | certified (η = 1e-5) | f* (paper) | certificate CPU [s] | LDLᵀ count |\n");
  std::printf("|---|---:|---:|---:|---:|---:|---|:---:|---:|---:|---:|\n");
  for (const fs::path& path : files) {
    if (path.filename() == "sphere2500_groundtruth.txt") continue;
    auto file = readPoseGraph(path.string(), readOptions());
    if (!file.ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), file.status().toString().c_str());
      continue;
    }
    auto r = certifyRun(*file, file->planar);
    if (!r.ok()) {
      std::fprintf(stderr, "%s: %s\n", path.c_str(), r.status().toString().c_str());
      continue;
    }
    const auto& c = r->cert;
    const double ref = referenceOptimum(path.stem().string());
    char refbuf[32] = "–";
    if (ref > 0) std::snprintf(refbuf, sizeof refbuf, "%.4g", ref);
    std::printf("| %s | %d | %d | %.7g | %.7g | %.7g | [%.2g, %.2g] | %s | %s | %.3f | %d |\n", path.stem().c_str(),
                c.dimension, c.num_poses, r->geodesic.after.sesync_objective, c.objective, c.dual_bound,
                c.lambda_min_lower, c.lambda_min_upper, c.certified ? "yes" : "no", refbuf, r->cert_cpu_s,
                c.factorizations);
    std::fflush(stdout);
  }
  return 0;
}

int solvers(const std::string& in) {
  auto file = readPoseGraph(in, readOptions());
  if (!file.ok()) {
    std::fprintf(stderr, "%s\n", file.status().toString().c_str());
    return 1;
  }
  std::printf("| solver | final cost | iterations | solve [s] |\n|---|---:|---:|---:|\n");
  for (const char* s : {"snc", "snc-eigen", "sparse-schur", "cgnr", "iterative-schur"}) {
    PoseGraphOptions o;
    setSolver(s, &o);
    PoseGraphFile copy = *file;
    auto r = run(&copy, o, Initialization::kChordal);
    if (!r.ok()) {
      std::printf("| %s | error: %s | | |\n", s, r.status().toString().c_str());
      continue;
    }
    std::printf("| %s | %.8g | %d | %.3f |\n", s, r->cost_after, r->iterations, r->solve_s);
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  for (int k = 1; k < argc; ++k) {
    const std::string s = argv[k];
    auto next = [&]() -> std::string { return k + 1 < argc ? argv[++k] : std::string(); };
    if (s == "--out") a.out = next();
    else if (s == "--init") a.init = next();
    else if (s == "--robust") a.robust = next();
    else if (s == "--robust-scale") a.robust_scale = std::atof(next().c_str());
    else if (s == "--objective") a.objective = next();
    else if (s == "--max-iterations") a.max_iterations = std::atoi(next().c_str());
    else if (s == "--solver") a.solver = next();
    else if (s == "--format") a.format = next();
    else if (s == "--table") a.table_dir = next();
    else if (s == "--solvers") a.solvers = true;
    else if (s == "--report") a.report = true;
    else if (s == "--no-planar") a.no_planar = true;
    else if (s == "--graphs") a.graphs = next();
    else if (s == "--certify") a.certify = true;
    else if (s == "--tr-radius") a.tr_radius = std::atof(next().c_str());
    else if (s == "--certify-table") a.certify_dir = next();
    else if (!s.empty() && s[0] == '-') return usage();
    else a.in = s;
  }
  if (!a.table_dir.empty()) return table(a.table_dir, a.graphs);
  if (!a.certify_dir.empty()) return certifyTable(a.certify_dir, a.graphs);
  if (a.in.empty()) return usage();
  if (a.solvers) return solvers(a.in);
  PoseGraphOptions options;
  Initialization init = Initialization::kChordal;
  if (!makeOptions(a, &options, &init) || a.max_iterations < 1 || (a.format != "g2o" && a.format != "toro")) return usage();
  auto file = readPoseGraph(a.in, readOptions());
  if (!file.ok()) {
    std::fprintf(stderr, "%s\n", file.status().toString().c_str());
    return 1;
  }
  std::printf("%s: %zu poses, %zu edges%s%s\n", a.in.c_str(), file->vertices.size(), file->edges.size(),
              file->planar ? ", 2D lifted to SE(3)" : "", file->had_vertices ? "" : ", initial guess from odometry");
  if (!file->repaired_lines.empty()) {
    std::printf("note: %zu information matrices were not positive definite and were repaired (first at line %d)\n",
                file->repaired_lines.size(), file->repaired_lines.front());
  }
  options.planar = file->planar && !a.no_planar;
  auto r = run(&*file, options, init);
  if (!r.ok()) {
    std::fprintf(stderr, "%s\n", r.status().toString().c_str());
    return 1;
  }
  std::printf("initialisation: %s (%.3f s)\n", a.init.c_str(), r->init_s);
  std::printf("cost before: ceres %.9g  g2o chi2 %.9g  SE-Sync f %.9g   (before initialisation)\n",
              r->before.geodesic_chi2 / 2, r->before.g2o_chi2, r->before.sesync_objective);
  std::printf("cost start : ceres %.9g   (after initialisation)\n", r->cost_before);
  std::printf("cost after : ceres %.9g  g2o chi2 %.9g  SE-Sync f %.9g\n", r->cost_after, r->after.g2o_chi2,
              r->after.sesync_objective);
  std::printf("iterations %d, solve time %.3f s, solution usable: %s", r->iterations, r->solve_s, r->usable ? "yes" : "no");
  if (options.gnc) std::printf(", GNC rejected %zu loops", r->rejected);
  std::printf("\n");
  if (a.report) std::printf("%s\n", r->report.c_str());
  if (a.certify) {
    PoseGraphOptions co = options;
    co.objective = Objective::kChordal;
    co.gnc = false;
    co.loop_kernel = RobustKernel::kNone;
    auto rc = run(&*file, co, Initialization::kNone);
    if (!rc.ok()) {
      std::fprintf(stderr, "%s\n", rc.status().toString().c_str());
      return 1;
    }
    auto c = certifyOptimality(*file, file->vertices);
    if (!c.ok()) {
      std::fprintf(stderr, "%s\n", c.status().toString().c_str());
      return 1;
    }
    std::printf("SE-Sync objective refinement: f %.9g (%d iterations)\n", c->objective, rc->iterations);
    std::printf("certificate (d = %d, S %d x %d): dual bound %.9g, lambda_min(Q - Lambda) in [%.3g, %.3g], "
                "certified: %s, %d LDLT, %.3f s; first-order residual %.3g\n",
                c->dimension, c->matrix_size, c->matrix_size, c->dual_bound, c->lambda_min_lower, c->lambda_min_upper,
                c->certified ? "yes" : "no", c->factorizations, c->time_s, c->gradient_norm);
  }
  if (!a.out.empty()) {
    const auto st = writePoseGraph(a.out, *file, a.format == "toro" ? GraphFormat::kToro : GraphFormat::kG2o);
    if (!st.ok()) {
      std::fprintf(stderr, "%s\n", st.toString().c_str());
      return 1;
    }
    std::printf("wrote %s\n", a.out.c_str());
  }
  return 0;
}
