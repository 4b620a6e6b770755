#include "lvi_example/summary.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "lvi/eval/ate.hpp"
#include "lvi/eval/kitti_metrics.hpp"

namespace lvi::example {
namespace {

// Pairs (estimate, ground truth) where the ground truth exists.
void pairs(const RunRecord& run, std::vector<SE3d>* gt, std::vector<SE3d>* est) {
  for (std::size_t i = 0; i < run.est.size() && i < run.gt.size(); ++i) {
    if (!run.gt[i]) continue;
    gt->push_back(*run.gt[i]);
    est->push_back(run.est[i].T_world_body);
  }
}

std::string jsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      o += buf;
    } else {
      o += c;
    }
  }
  return o + "\"";
}

std::string jsonNumber(const std::optional<double>& v) {
  if (!v || !std::isfinite(*v)) return "null";
  std::ostringstream s;
  s << std::setprecision(10) << *v;
  return s.str();
}

}  // namespace

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  return v[static_cast<std::size_t>(std::lround(pos))];
}

RunSummary summarize(const RunRecord& run, std::string source, std::string mode) {
  RunSummary s;
  s.source = std::move(source);
  s.mode = std::move(mode);
  s.frames = run.est.size();
  s.ms_median = percentile(run.ms, 0.5);
  s.ms_p95 = percentile(run.ms, 0.95);
  double total = 0.0;
  for (double m : run.ms) total += m;
  s.ms_mean = run.ms.empty() ? 0.0 : total / static_cast<double>(run.ms.size());
  s.hz = total > 0.0 ? 1000.0 * static_cast<double>(run.ms.size()) / total : 0.0;

  std::vector<SE3d> gt, est;
  pairs(run, &gt, &est);
  s.gt_pairs = gt.size();
  for (std::size_t i = 1; i < gt.size(); ++i) s.gt_length_m += (gt[i].translation() - gt[i - 1].translation()).norm();
  if (gt.size() < 3) return s;
  auto ate = eval::computeAte(gt, est, eval::Alignment::kSE3);
  if (ate) {
    s.ate_rmse_m = ate->translation_m.rmse;
    s.ate_max_m = ate->translation_m.max;
    s.ate_rot_rmse_deg = ate->rotation_deg.rmse;
  } else {
    s.notes.push_back("ATE not computed: " + ate.status().toString());
  }
  eval::KittiSegmentOptions opt;
  if (s.gt_length_m < 800.0) {  // short runs: the devkit's method on shorter segments
    opt.lengths_m.clear();
    for (int k = 1; k <= 8; ++k) opt.lengths_m.push_back(s.gt_length_m / 10.0 * k);
    opt.step_frames = 1;
  }
  if (s.gt_length_m > 1.0) {
    auto seg = eval::computeKittiSegmentErrors(gt, est, opt);
    if (seg) {
      s.rel_t_percent = seg->t_err_percent;
      s.rel_r_deg_per_100m = seg->r_err_deg_per_100m;
      s.segments = seg->segment_count;
      s.segment_min_m = opt.lengths_m.front();
      s.segment_max_m = opt.lengths_m.back();
    } else {
      s.notes.push_back("segment errors not computed: " + seg.status().toString());
    }
  }
  return s;
}

void printSummary(std::FILE* out, const RunSummary& s) {
  std::fprintf(out, "\n== summary ==\n");
  std::fprintf(out, "source           %s\n", s.source.c_str());
  std::fprintf(out, "mode             %s\n", s.mode.c_str());
  std::fprintf(out, "frames           %zu\n", s.frames);
  std::fprintf(out, "ms per frame     median %.2f, p95 %.2f, mean %.2f  (%.1f Hz)\n", s.ms_median, s.ms_p95,
               s.ms_mean, s.hz);
  if (s.input_ms_per_frame > 0.0)
    std::fprintf(out, "input ms/frame   %.2f (every input call, camera updates included)\n", s.input_ms_per_frame);
  if (s.vision)
    std::fprintf(out, "camera updates   accepted %zu, skipped %zu, refused %zu (of %zu images)\n", s.image_updates,
                 s.image_skips, s.image_refusals, s.images);
  if (s.ate_rmse_m) {
    std::fprintf(out, "ATE (SE3)        rmse %.4f m, max %.4f m, rotation rmse %.3f deg (%zu poses, %.1f m)\n",
                 *s.ate_rmse_m, *s.ate_max_m, *s.ate_rot_rmse_deg, s.gt_pairs, s.gt_length_m);
  } else {
    std::fprintf(out, "ATE (SE3)        n/a (%s)\n", s.gt_pairs < 3 ? "no ground truth" : "failed");
  }
  if (s.rel_t_percent)
    std::fprintf(out, "relative error   %.3f %%, %.4f deg/100m (KITTI devkit method, segments %.1f-%.1f m, %zu segments)\n",
                 *s.rel_t_percent, *s.rel_r_deg_per_100m, s.segment_min_m, s.segment_max_m, s.segments);
  for (const auto& [k, v] : s.extra) std::fprintf(out, "%-16s %s\n", k.c_str(), v.c_str());
  for (const auto& n : s.notes) std::fprintf(out, "note             %s\n", n.c_str());
}

Status writeSummaryJson(const std::filesystem::path& path, const RunSummary& s) {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  std::ofstream f(path);
  if (!f) return Status::IoError(path.string() + ": cannot write");
  f << "{\n";
  f << "  \"source\": " << jsonString(s.source) << ",\n";
  f << "  \"mode\": " << jsonString(s.mode) << ",\n";
  f << "  \"frames\": " << s.frames << ",\n";
  f << "  \"ms_median\": " << jsonNumber(s.ms_median) << ",\n";
  f << "  \"ms_p95\": " << jsonNumber(s.ms_p95) << ",\n";
  f << "  \"ms_mean\": " << jsonNumber(s.ms_mean) << ",\n";
  f << "  \"hz\": " << jsonNumber(s.hz) << ",\n";
  f << "  \"gt_pairs\": " << s.gt_pairs << ",\n";
  f << "  \"gt_length_m\": " << jsonNumber(s.gt_length_m) << ",\n";
  f << "  \"ate_rmse_m\": " << jsonNumber(s.ate_rmse_m) << ",\n";
  f << "  \"ate_max_m\": " << jsonNumber(s.ate_max_m) << ",\n";
  f << "  \"ate_rot_rmse_deg\": " << jsonNumber(s.ate_rot_rmse_deg) << ",\n";
  f << "  \"rel_t_percent\": " << jsonNumber(s.rel_t_percent) << ",\n";
  f << "  \"rel_r_deg_per_100m\": " << jsonNumber(s.rel_r_deg_per_100m) << ",\n";
  f << "  \"segments\": " << s.segments << ",\n";
  f << "  \"input_ms_per_frame\": " << jsonNumber(s.input_ms_per_frame) << ",\n";
  f << "  \"vision\": " << (s.vision ? "true" : "false") << ",\n";
  f << "  \"images\": " << s.images << ",\n";
  f << "  \"image_updates\": " << s.image_updates << ",\n";
  f << "  \"image_skips\": " << s.image_skips << ",\n";
  f << "  \"image_refusals\": " << s.image_refusals << ",\n";
  f << "  \"extra\": {";
  for (std::size_t i = 0; i < s.extra.size(); ++i)
    f << (i ? ", " : "") << jsonString(s.extra[i].first) << ": " << jsonString(s.extra[i].second);
  f << "},\n  \"notes\": [";
  for (std::size_t i = 0; i < s.notes.size(); ++i) f << (i ? ", " : "") << jsonString(s.notes[i]);
  f << "]\n}\n";
  if (!f) return Status::IoError(path.string() + ": write error");
  return Status::Ok();
}

void GroundTruthTrack::add(double stamp, const SE3d& T_world_body) {
  if (!std::isfinite(stamp) || (!stamps_.empty() && stamp <= stamps_.back())) return;
  stamps_.push_back(stamp);
  poses_.push_back(T_world_body);
}

std::optional<SE3d> GroundTruthTrack::at(double stamp, double max_gap, double max_extrapolation) const {
  if (stamps_.empty() || !std::isfinite(stamp)) return std::nullopt;
  if (stamp <= stamps_.front())
    return stamps_.front() - stamp <= max_extrapolation ? std::optional<SE3d>(poses_.front()) : std::nullopt;
  if (stamp >= stamps_.back())
    return stamp - stamps_.back() <= max_extrapolation ? std::optional<SE3d>(poses_.back()) : std::nullopt;
  const auto it = std::upper_bound(stamps_.begin(), stamps_.end(), stamp);
  const std::size_t j = static_cast<std::size_t>(it - stamps_.begin());
  const std::size_t i = j - 1;
  const double dt = stamps_[j] - stamps_[i];
  if (dt > max_gap) return std::nullopt;
  return SE3d::interpolate(poses_[i], poses_[j], (stamp - stamps_[i]) / dt);
}

std::vector<SE3d> alignedEstimate(const RunRecord& run) {
  std::vector<SE3d> all;
  for (const auto& p : run.est) all.push_back(p.T_world_body);
  std::vector<SE3d> gt, est;
  pairs(run, &gt, &est);
  if (gt.size() < 3) return all;
  auto a = eval::computeAlignment(gt, est, eval::Alignment::kSE3);
  if (!a) return all;
  return eval::applyAlignment(*a, all);
}

Status writeTrajectories(const std::filesystem::path& dir, const RunRecord& run) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) return Status::IoError(dir.string() + ": cannot create: " + ec.message());
  std::vector<SE3d> poses;
  for (const auto& p : run.est) poses.push_back(p.T_world_body);
  LVI_RETURN_IF_ERROR(io::writeKittiPoses(dir / "trajectory_kitti.txt", poses));
  LVI_RETURN_IF_ERROR(io::writeTumTrajectory(dir / "trajectory_tum.txt", run.est));
  const bool all_gt = !run.gt.empty() && run.gt.size() == run.est.size() &&
                      std::all_of(run.gt.begin(), run.gt.end(), [](const auto& g) { return g.has_value(); });
  if (all_gt) {
    std::vector<SE3d> gt;
    std::vector<io::StampedPose> gt_stamped;
    for (std::size_t i = 0; i < run.gt.size(); ++i) {
      gt.push_back(*run.gt[i]);
      gt_stamped.push_back({run.est[i].stamp, *run.gt[i]});
    }
    LVI_RETURN_IF_ERROR(io::writeKittiPoses(dir / "groundtruth_kitti.txt", gt));
    LVI_RETURN_IF_ERROR(io::writeTumTrajectory(dir / "groundtruth_tum.txt", gt_stamped));
  }
  return Status::Ok();
}

}  // namespace lvi::example
