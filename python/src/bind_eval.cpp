// lvi_slam.eval: ATE (with SE(3)/Sim(3)/origin alignment), RPE, KITTI segment errors, time
// association. Poses are (N, 4, 4) arrays of T_world_body.
#include "common.hpp"
#include "lvi/eval/association.hpp"
#include "lvi/eval/ate.hpp"
#include "lvi/eval/kitti_metrics.hpp"
#include "lvi/eval/rpe.hpp"

namespace lvi::python {
namespace {

py::dict statsDict(const eval::ErrorStatistics& s) {
  py::dict d;
  d["count"] = s.count;
  d["rmse"] = s.rmse;
  d["mean"] = s.mean;
  d["median"] = s.median;
  d["std"] = s.std;
  d["min"] = s.min;
  d["max"] = s.max;
  d["sse"] = s.sse;
  return d;
}

eval::Alignment parseAlignment(const std::string& a) {
  if (a == "none") return eval::Alignment::kNone;
  if (a == "origin") return eval::Alignment::kOrigin;
  if (a == "se3") return eval::Alignment::kSE3;
  if (a == "sim3") return eval::Alignment::kSim3;
  invalid("alignment must be 'none', 'origin', 'se3' or 'sim3', not '" + a + "'");
  return eval::Alignment::kNone;
}

}  // namespace

void bindEval(py::module_& m) {
  m.def(
      "ate",
      [](const ArrayD& gt, const ArrayD& est, const std::string& alignment) {
        const auto r = unwrap(eval::computeAte(posesFromArray(gt, "gt"), posesFromArray(est, "est"), parseAlignment(alignment)));
        py::dict d;
        d["translation_m"] = statsDict(r.translation_m);
        d["rotation_deg"] = statsDict(r.rotation_deg);
        d["translation_errors_m"] = py::array_t<double>(static_cast<py::ssize_t>(r.translation_errors_m.size()),
                                                        r.translation_errors_m.data());
        d["R_gt_est"] = Eigen::Matrix3d(r.alignment.R_gt_est);
        d["t_gt_est"] = Eigen::Vector3d(r.alignment.t_gt_est);
        d["scale"] = r.alignment.scale;
        return d;
      },
      py::arg("gt"), py::arg("est"), py::arg("alignment") = "se3",
      "Absolute trajectory error of associated pose lists (N,4,4): dict(translation_m=stats, rotation_deg=stats, "
      "...). alignment: none | origin | se3 | sim3.");
  m.def(
      "rpe",
      [](const ArrayD& gt, const ArrayD& est, double delta, const std::string& unit, bool all_pairs) {
        eval::RpeOptions o;
        o.delta = delta;
        if (unit == "frames") o.unit = eval::DeltaUnit::kFrames;
        else if (unit == "m" || unit == "meters") o.unit = eval::DeltaUnit::kMeters;
        else invalid("unit must be 'frames' or 'm', not '" + unit + "'");
        o.all_pairs = all_pairs;
        const auto r = unwrap(eval::computeRpe(posesFromArray(gt, "gt"), posesFromArray(est, "est"), o));
        py::dict d;
        d["translation_m"] = statsDict(r.translation_m);
        d["rotation_deg"] = statsDict(r.rotation_deg);
        d["pairs"] = r.pairs;
        return d;
      },
      py::arg("gt"), py::arg("est"), py::arg("delta") = 1.0, py::arg("unit") = "frames", py::arg("all_pairs") = false,
      "Relative pose error over pairs Δ frames or Δ metres apart (evo_rpe's definitions).");
  m.def(
      "kitti_segment_errors",
      [](const ArrayD& gt, const ArrayD& est, std::size_t step_frames) {
        eval::KittiSegmentOptions o;
        o.step_frames = step_frames;
        const auto r = unwrap(eval::computeKittiSegmentErrors(posesFromArray(gt, "gt"), posesFromArray(est, "est"), o));
        py::dict d;
        d["segment_count"] = r.segment_count;
        d["t_err_percent"] = r.t_err_percent;
        d["r_err_deg_per_100m"] = r.r_err_deg_per_100m;
        py::list per;
        for (const auto& l : r.per_length) {
          py::dict e;
          e["length_m"] = l.length_m;
          e["count"] = l.count;
          e["t_err_percent"] = l.t_err_percent;
          e["r_err_deg_per_100m"] = l.r_err_deg_per_100m;
          per.append(e);
        }
        d["per_length"] = per;
        return d;
      },
      py::arg("gt"), py::arg("est"), py::arg("step_frames") = 10,
      "The KITTI odometry devkit's segment errors (100..800 m): t_err %, r_err deg/100 m.");
  m.def(
      "associate_by_time",
      [](const ArrayD& gt_stamps, const ArrayD& gt, const ArrayD& est_stamps, const ArrayD& est, double max_dt,
         double offset) {
        const auto gs = vectorFromArray(gt_stamps, "gt_stamps");
        const auto es = vectorFromArray(est_stamps, "est_stamps");
        const auto gp = posesFromArray(gt, "gt");
        const auto ep = posesFromArray(est, "est");
        if (gs.size() != gp.size() || es.size() != ep.size()) invalid("stamps and poses differ in length");
        std::vector<io::StampedPose> g(gs.size()), e(es.size());
        for (std::size_t i = 0; i < gs.size(); ++i) g[i] = {gs[i], gp[i]};
        for (std::size_t i = 0; i < es.size(); ++i) e[i] = {es[i], ep[i]};
        eval::TimeAssociationOptions o;
        o.max_dt = max_dt;
        o.est_time_offset = offset;
        const auto a = unwrap(eval::associateByTime(g, e, o));
        return py::make_tuple(posesToArray(a.gt), posesToArray(a.est),
                              py::array_t<double>(static_cast<py::ssize_t>(a.stamps.size()), a.stamps.data()));
      },
      py::arg("gt_stamps"), py::arg("gt"), py::arg("est_stamps"), py::arg("est"), py::arg("max_dt") = 0.01,
      py::arg("est_time_offset") = 0.0,
      "Pairs two stamped trajectories by nearest time (evo's rule): (gt (M,4,4), est (M,4,4), stamps (M,)).");
}

}  // namespace lvi::python
