// lvi_loop_eval: precision–recall of loop detectors on a simulator scenario with ground truth,
// and (with --verify) the loops closed / missed / false after geometric verification (the shape
// of the paper's Table III).
//
//   lvi_loop_eval --scenario campus|tunnel|from_trajectory|... [--trajectory KITTI_POSES]
//                 [--detector distance,scancontext,lcnet] [--spacing M] [--positive-distance M]
//                 [--exclude-keyframes N] [--exclude-seconds S] [--lidar NAME] [--duration S]
//                 [--max-keyframes N] [--odom-drift X] [--verify] [--verify-min-score S] [--verify-top-k K]
//                 [--sc-candidates K] [--min-event-keyframes N] [--max-error-m M]
//                 [--max-error-deg D] [--consistency-support K,...] [--out DIR]
//
// Keyframes every --spacing metres of travel (lvi/loop/sim_keyframes.hpp); each is queried
// against the older ones (recent ones excluded) before it is added; a query's top-1 candidate is
// correct when the ground-truth distance is below --positive-distance (lvi/loop/loop_evaluation.hpp
// for the protocol). Writes <out>/pr_<detector>.csv, <out>/pr.png (all curves) and prints one
// summary line per detector.
//
// Table III (--verify): a loop *event* is a maximal run of consecutive queries that have a true
// match (a stretch of route revisiting an earlier one); runs shorter than --min-event-keyframes
// are not counted. An event is *closed* when at least one of its queries' top-1 candidates is
// accepted by the verifier with a pose within --max-error-m / --max-error-deg of the truth;
// *missed* otherwise (--verify-top-k K: each query's K best candidates are verified, and any of
// them can close the event; the PR curve still scores the top-1). *False* counts accepted constraints between different places (ground truth
// farther than --positive-distance) or with a pose error beyond the bound. Printed as a Markdown
// table shaped like the paper's Table III (success / failure per method, plus false loops).
// With --verify the accepted constraints of the whole run then go through the loop-consistency
// check (lvi/loop/loop_consistency.hpp: odometry test, largest pairwise-consistent set, support),
// once per --consistency-support value, and the table gets a row per value: loops that a back end
// would receive (the final set; a facade solves after each accepted loop, see docs/loop_closure.md).
#include <algorithm>
#include <cmath>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "lvi/loop/detector_factory.hpp"
#include "lvi/loop/loop_consistency.hpp"
#include "lvi/loop/loop_evaluation.hpp"
#include "lvi/loop/sim_keyframes.hpp"
#include "lvi/loop/verification.hpp"
#include "lvi/sim/scenario.hpp"

namespace {

using namespace lvi;
using namespace lvi::loop;

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) if (!item.empty()) out.push_back(item);
  return out;
}

struct Table3 {
  std::size_t events = 0, closed = 0, false_loops = 0, accepted = 0, verified = 0, short_runs = 0;
  std::size_t false_wrong_place = 0;  // false loops between places > --positive-distance apart
  std::size_t false_wrong_pose = 0;   // false loops whose relative pose is off the truth
  double verify_cpu_s = 0.0;  // [s] CPU time inside LoopVerifier::verify
};

// An accepted constraint, kept for the consistency check at the end of the run.
struct AcceptedLoop {
  LoopMeasurement m;
  bool good = false;         // right place and pose within the error bounds
  bool right_place = false;  // ground truth within --positive-distance
  bool pose_ok = false;      // relative pose within the error bounds, wherever the places are
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"lvi_loop_eval: PR curves, F1max and recall@1 of loop detectors on simulator scenarios"};
  std::string scenario_name = "campus", trajectory, detectors = "distance,scancontext", out_dir = "loop_eval";
  std::string lidar;
  double spacing = 2.0, positive = 4.0, exclude_seconds = 30.0, duration = 0.0, drift = 1.0;
  std::size_t exclude_keyframes = 50, max_keyframes = 0;
  bool verify = false;
  double verify_min_score = 0.0;
  std::size_t verify_top_k = 1;
  int sc_candidates = 10;
  std::size_t min_event_keyframes = 3;
  double max_error_m = 0.5, max_error_deg = 2.0;
  std::uint64_t seed = 1;
  std::string consistency_support = "0,1,2,3";
  LoopConsistencyConfig cc;
  app.add_option("--scenario", scenario_name, "campus, tunnel, from_trajectory, ...");
  app.add_option("--trajectory", trajectory,
                 "KITTI pose file for from_trajectory (default $LVI_DATA_DIR/trajectories/kitti_gt/00.txt)");
  app.add_option("--detector", detectors, "comma-separated: distance, scancontext, lcnet");
  app.add_option("--spacing", spacing, "[m] keyframe every this much travel");
  app.add_option("--positive-distance", positive, "[m] ground-truth distance of a true loop");
  app.add_option("--exclude-keyframes", exclude_keyframes, "recent keyframes never matched");
  app.add_option("--exclude-seconds", exclude_seconds, "[s] recent keyframes never matched");
  app.add_option("--lidar", lidar, "LiDAR model override (vlp16, hdl64e, os1_64, ...)");
  app.add_option("--duration", duration, "[s] simulate at most this much (0: all)");
  app.add_option("--max-keyframes", max_keyframes, "stop after this many keyframes (0: all)");
  app.add_option("--odom-drift", drift, "scale of the odometry noise behind the distance detector");
  app.add_option("--seed", seed, "scenario seed");
  app.add_flag("--verify", verify, "verify each query's top-1 candidate (--verify-top-k: the k best) (Table III counts)");
  app.add_option("--verify-min-score", verify_min_score,
                 "verify only top-1 candidates scoring at least this (the rest count as not accepted)");
  app.add_option("--verify-top-k", verify_top_k,
                 "verify each query's k best candidates (PR still scores the top-1; default 1)");
  app.add_option("--sc-candidates", sc_candidates, "scancontext: ring-key k-d tree candidates re-ranked");
  app.add_option("--min-event-keyframes", min_event_keyframes,
                 "Table III: shortest run of true-loop queries counted as a loop event");
  app.add_option("--max-error-m", max_error_m, "[m] Table III: largest translation error of a correct constraint");
  app.add_option("--max-error-deg", max_error_deg, "[deg] Table III: largest rotation error of a correct constraint");
  app.add_option("--out", out_dir, "output folder");
  app.add_option("--consistency-support", consistency_support,
                 "comma-separated min_support values of the loop-consistency rows (--verify)");
  app.add_option("--consistency-gate", cc.gate, "[sigma] loop-consistency gate");
  app.add_option("--consistency-support-sigma", cc.support_max_sigma,
                 "[m] a pair constrains when its translation sigma is at most this");
  CLI11_PARSE(app, argc, argv);

  sim::ScenarioOptions so;
  so.seed = seed;
  so.duration = duration;
  so.lidar = lidar;
  if (scenario_name == "from_trajectory") {
    if (trajectory.empty()) {
      const char* d = std::getenv("LVI_DATA_DIR");
      if (d != nullptr) trajectory = std::string(d) + "/trajectories/kitti_gt/00.txt";
    }
    so.trajectory_path = trajectory;
  }
  auto scenario = sim::makeScenario(scenario_name, so);
  if (!scenario.ok()) {
    std::fprintf(stderr, "lvi_loop_eval: %s\n", scenario.status().toString().c_str());
    return 2;
  }
  SimKeyframeOptions ko;
  ko.spacing = spacing;
  ko.max_keyframes = max_keyframes;
  ko.odom_translation_noise *= drift;
  ko.odom_yaw_noise *= drift;
  auto src = SimKeyframeSource::create(std::make_shared<sim::Scenario>(*scenario), ko);
  if (!src.ok()) {
    std::fprintf(stderr, "lvi_loop_eval: %s\n", src.status().toString().c_str());
    return 2;
  }
  const auto& kfs = src->keyframes();
  std::printf("scenario %s: %zu keyframes every %.1f m, lidar %s, positives within %.1f m\n",
              scenario_name.c_str(), kfs.size(), spacing, scenario->sensors.lidar.name.c_str(), positive);

  std::vector<std::string> names = split(detectors);
  std::vector<std::unique_ptr<LoopDetector>> dets;
  for (const auto& n : names) {
    DetectorOptions dopt;
    dopt.scan_context.num_ring_key_candidates = sc_candidates;
    auto d = makeLoopDetector(n, dopt);
    if (!d.ok()) {
      std::fprintf(stderr, "lvi_loop_eval: detector '%s': %s\n", n.c_str(), d.status().toString().c_str());
      return 2;
    }
    dets.push_back(std::move(d).value());
  }
  auto verifier = LoopVerifier::create({});
  if (!verifier.ok()) return 2;

  LoopQueryOptions qo;
  qo.max_candidates = std::max<std::size_t>(1, verify ? verify_top_k : 1);
  qo.exclude_recent_keyframes = exclude_keyframes;
  qo.exclude_recent_seconds = exclude_seconds;
  std::vector<std::vector<QueryOutcome>> outcomes(dets.size());
  std::vector<Table3> t3(dets.size());
  std::vector<std::vector<AcceptedLoop>> accepted_loops(dets.size());
  std::vector<std::vector<bool>> closed_at(dets.size(), std::vector<bool>(kfs.size(), false));
  std::vector<bool> positive_query(kfs.size(), false);
  auto gtDist = [&](std::size_t a, std::size_t b) {
    return (kfs[a].T_world_lidar.translation() - kfs[b].T_world_lidar.translation()).norm();
  };
  for (std::size_t i = 0; i < kfs.size(); ++i) {
    const PointCloud cloud = src->cloud(i);
    const LoopKeyframe kf = src->loopKeyframe(i, &cloud);
    // Ground truth: any eligible keyframe within the positive distance.
    bool has_true = false;
    for (std::size_t j = 0; j < i && !has_true; ++j) {
      if (i - j <= exclude_keyframes || std::abs(kfs[i].t - kfs[j].t) < exclude_seconds) continue;
      if (gtDist(i, j) < positive) has_true = true;
    }
    positive_query[i] = has_true;
    bool any_eligible = false;
    for (std::size_t j = 0; j < i && !any_eligible; ++j)
      if (i - j > exclude_keyframes && !(std::abs(kfs[i].t - kfs[j].t) < exclude_seconds)) any_eligible = true;
    for (std::size_t d = 0; d < dets.size(); ++d) {
      if (any_eligible) {
        QueryOutcome o;
        o.query_id = i;
        o.has_true_match = has_true;
        auto r = dets[d]->query(kf, qo);
        if (r.ok() && !r->empty()) {
          const LoopCandidate& c = r->front();
          o.has_candidate = true;
          o.score = c.score;
          o.match_id = c.match_id;
          o.match_distance = gtDist(i, c.match_id);
          o.correct = o.match_distance < positive;
          for (std::size_t ci = 0; verify && ci < r->size(); ++ci) {
            const LoopCandidate& cand = (*r)[ci];
            if (!(cand.score >= verify_min_score)) continue;
            const bool cand_correct = gtDist(i, cand.match_id) < positive;
            const PointCloud match_cloud = src->cloud(cand.match_id);
            const std::clock_t c0 = std::clock();
            auto v = verifier->verify(cloud, match_cloud, cand);
            t3[d].verify_cpu_s += static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
            ++t3[d].verified;
            if (v.ok() && v->accepted) {
              ++t3[d].accepted;
              const SE3d gt = kfs[cand.match_id].T_world_lidar.inverse() * kfs[i].T_world_lidar;
              const SE3d err = gt.inverse() * v->T_match_query;
              const bool pose_ok = err.translation().norm() < max_error_m &&
                                   err.so3().log().norm() < max_error_deg * M_PI / 180.0;
              const bool good = cand_correct && pose_ok;
              if (!pose_ok) ++t3[d].false_wrong_pose;
              if (good) closed_at[d][i] = true;
              else ++t3[d].false_loops;
              accepted_loops[d].push_back({{kf.id, cand.match_id, v->T_match_query}, good, cand_correct, pose_ok});
              if (!good && !cand_correct) ++t3[d].false_wrong_place;
            }
          }
        }
        outcomes[d].push_back(o);
      }
      Status s = dets[d]->addKeyframe(kf);
      if (!s.ok()) {
        std::fprintf(stderr, "lvi_loop_eval: %s addKeyframe %zu: %s\n", names[d].c_str(), i, s.toString().c_str());
        return 1;
      }
    }
    if ((i + 1) % 100 == 0) std::fprintf(stderr, "  %zu / %zu keyframes\n", i + 1, kfs.size());
  }

  std::filesystem::create_directories(out_dir);
  std::vector<PrCurve> curves;
  for (std::size_t d = 0; d < dets.size(); ++d) {
    const PrCurve c = computePrCurve(outcomes[d]);
    curves.push_back(c);
    const auto csv = std::filesystem::path(out_dir) / ("pr_" + names[d] + ".csv");
    Status s = writePrCurveCsv(csv, c);
    if (!s.ok()) std::fprintf(stderr, "lvi_loop_eval: %s\n", s.toString().c_str());
    std::printf("%-12s queries %zu, with a true loop %zu: F1max %.3f (P %.3f, R %.3f, threshold %.3f), "
                "recall@1 %.3f, AP %.3f\n",
                names[d].c_str(), c.num_queries, c.num_positive_queries, c.f1_max, c.precision_at_f1,
                c.recall_at_f1, c.f1_threshold, c.recall_at_1, c.average_precision);
    if (verify) {
      // Loop events: maximal runs of consecutive positive queries.
      Table3& t = t3[d];
      for (std::size_t i = 0; i < kfs.size();) {
        if (!positive_query[i]) { ++i; continue; }
        bool closed = false;
        std::size_t j = i;
        for (; j < kfs.size() && positive_query[j]; ++j) closed = closed || closed_at[d][j];
        if (j - i >= min_event_keyframes) {
          ++t.events;
          if (closed) ++t.closed;
        } else {
          ++t.short_runs;
        }
        i = j;
      }
      std::printf("%-12s after verification: loops %zu, closed %zu, missed %zu, false %zu "
                  "(%zu between different places, %zu at the right place but off the truth; "
                  "%zu with a wrong relative pose) "
                  "(%zu candidates verified, %zu accepted, %.1f ms CPU per verification)\n",
                  names[d].c_str(), t.events, t.closed, t.events - t.closed, t.false_loops,
                  t.false_wrong_place, t.false_loops - t.false_wrong_place, t.false_wrong_pose, t.verified,
                  t.accepted, t.verified > 0 ? 1e3 * t.verify_cpu_s / static_cast<double>(t.verified) : 0.0);
    }
  }
  // Loop consistency over each detector's accepted constraints.
  struct ConsRow {
    std::string name;
    std::size_t events = 0, closed = 0, false_loops = 0, kept = 0, wrong_place = 0, wrong_pose = 0;
    double cpu_ms = 0;
  };
  std::vector<ConsRow> cons_rows;
  if (verify) {
    std::vector<std::size_t> supports;
    for (const auto& v : split(consistency_support)) supports.push_back(std::stoul(v));
    for (std::size_t d = 0; d < dets.size(); ++d) {
      for (std::size_t k : supports) {
        LoopConsistencyConfig ck = cc;
        ck.min_support = k;
        auto ch = LoopConsistencyChecker::create(ck);
        if (!ch.ok()) {
          std::fprintf(stderr, "lvi_loop_eval: %s\n", ch.status().toString().c_str());
          return 2;
        }
        for (const auto& kf : kfs) (void)ch->addKeyframe(kf.id, kf.T_world_lidar_odom);
        const std::clock_t c0 = std::clock();
        for (const auto& a : accepted_loops[d]) (void)ch->addLoop(a.m);
        const std::vector<std::size_t> keep = ch->solve();
        ConsRow row;
        row.cpu_ms = 1e3 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
        row.name = names[d] + " + verification + consistency (support " + std::to_string(k) + ")";
        std::vector<bool> closed_q(kfs.size(), false);
        for (std::size_t idx : keep) {
          const AcceptedLoop& a = accepted_loops[d][idx];
          ++row.kept;
          if (a.good) closed_q[a.m.query_id] = true;
          else ++row.false_loops;
          if (!a.right_place) ++row.wrong_place;
          if (!a.pose_ok) ++row.wrong_pose;
        }
        for (std::size_t i = 0; i < kfs.size();) {
          if (!positive_query[i]) { ++i; continue; }
          bool closed = false;
          std::size_t j = i;
          for (; j < kfs.size() && positive_query[j]; ++j) closed = closed || closed_q[j];
          if (j - i >= min_event_keyframes) {
            ++row.events;
            if (closed) ++row.closed;
          }
          i = j;
        }
        std::size_t odo_fail = 0;
        for (std::size_t l = 0; l < ch->numLoops(); ++l) odo_fail += !ch->passesOdometry(l);
        std::printf("%-12s consistency (gate %.1f sigma, support %zu within %.1f m): %zu of %zu accepted kept "
                    "(%zu failed the odometry test); loops %zu, closed %zu, missed %zu, false %zu "
                    "(%zu between different places, %zu with a wrong relative pose); %.1f ms CPU\n",
                    names[d].c_str(), ck.gate, k, ck.support_max_sigma, row.kept, accepted_loops[d].size(),
                    odo_fail, row.events, row.closed, row.events - row.closed, row.false_loops,
                    row.wrong_place, row.wrong_pose, row.cpu_ms);
        cons_rows.push_back(row);
      }
    }
  }
  if (verify) {
    std::printf("\nTable III (%s, %zu keyframes every %.1f m; loop event: >= %zu consecutive queries with a "
                "true match within %.1f m, %zu shorter runs ignored; correct: pose error < %.2f m and < %.1f deg):\n\n",
                scenario_name.c_str(), kfs.size(), spacing, min_event_keyframes, positive,
                t3.empty() ? std::size_t{0} : t3[0].short_runs, max_error_m, max_error_deg);
    std::printf("| Method | Loops | Success (closed) | Failure (missed) | False loops | Verified / accepted |\n");
    std::printf("|---|---|---|---|---|---|\n");
    for (std::size_t d = 0; d < dets.size(); ++d)
      std::printf("| %s + verification | %zu | %zu | %zu | %zu | %zu / %zu |\n", names[d].c_str(), t3[d].events,
                  t3[d].closed, t3[d].events - t3[d].closed, t3[d].false_loops, t3[d].verified, t3[d].accepted);
    for (const ConsRow& r : cons_rows)
      std::printf("| %s | %zu | %zu | %zu | %zu | kept %zu |\n", r.name.c_str(), r.events, r.closed,
                  r.events - r.closed, r.false_loops, r.kept);
    std::printf("\n");
  }
  const auto png = std::filesystem::path(out_dir) / "pr.png";
  Status s = writePrCurvePng(png, curves);
  if (!s.ok()) std::fprintf(stderr, "lvi_loop_eval: %s\n", s.toString().c_str());
  else std::printf("wrote %s and pr_<detector>.csv (curve k in detector order: solid black, dashed grey, dotted, long dash)\n",
                   png.string().c_str());
  return 0;
}
