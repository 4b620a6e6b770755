// What a run of the examples produced, its summary (frames, ms per frame, Hz, ATE after SE(3)
// alignment, KITTI devkit segment errors), and its outputs: the summary as text and as JSON, the
// trajectory in KITTI and TUM formats, a top-view plot against the ground truth.
#pragma once

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/io/sensor_event.hpp"
#include "lvi/io/trajectory_io.hpp"

namespace lvi::example {

struct RunRecord {
  std::vector<io::StampedPose> est;  // T_world_body at each frame's time (body: the IMU frame)
  std::vector<double> ms;            // processing time per frame [ms]
  // Ground truth per estimate (same length as est, std::nullopt where none covers the stamp).
  std::vector<std::optional<SE3d>> gt;
};

struct RunSummary {
  std::string source;  // "sim parking", "kitti /data/00", ...
  std::string mode;    // "LIO (IMU + LiDAR)", ...
  std::size_t frames = 0;
  double ms_median = 0.0, ms_p95 = 0.0, ms_mean = 0.0;  // [ms]
  double hz = 0.0;                                      // frames per second of processing
  double gt_length_m = 0.0;                             // ground-truth path length [m]
  std::size_t gt_pairs = 0;                             // frames with ground truth
  std::optional<double> ate_rmse_m, ate_max_m, ate_rot_rmse_deg;
  std::optional<double> rel_t_percent, rel_r_deg_per_100m;  // KITTI devkit method
  std::size_t segments = 0;
  double segment_min_m = 0.0, segment_max_m = 0.0;
  // The camera (runs with the visual update): images received, visual updates the filter took,
  // images skipped with a reason, images refused (errors, late, before initialisation).
  bool vision = false;
  std::size_t images = 0, image_updates = 0, image_skips = 0, image_refusals = 0;
  // Wall time of every input call (IMU, sweeps, images, flush) per frame [ms]: includes the
  // camera updates, which ms_* (the sweep's own processing) do not.
  double input_ms_per_frame = 0.0;
  std::vector<std::pair<std::string, std::string>> extra;  // more lines, printed as "key  value"
  std::vector<std::string> notes;                          // printed at the end
};

// q-quantile by nearest rank on a sorted copy (0 for an empty input).
double percentile(std::vector<double> v, double q);

// The summary of a run. Segment lengths: the devkit's 100..800 m when the ground truth is at least
// 800 m long, else 8 lengths of 1/10..8/10 of the path with first frames every frame.
RunSummary summarize(const RunRecord& run, std::string source, std::string mode);

void printSummary(std::FILE* out, const RunSummary& s);
Status writeSummaryJson(const std::filesystem::path& path, const RunSummary& s);

// Ground-truth poses by time, interpolated (SE(3) geodesic) between the two nearest samples. A
// stamp outside the samples' span by more than `max_extrapolation` [s], or inside a gap longer
// than `max_gap` [s], has no ground truth.
class GroundTruthTrack {
 public:
  void add(double stamp, const SE3d& T_world_body);  // in time order; others are ignored
  std::optional<SE3d> at(double stamp, double max_gap = 0.25, double max_extrapolation = 0.02) const;
  std::size_t size() const { return stamps_.size(); }

 private:
  std::vector<double> stamps_;
  std::vector<SE3d> poses_;
};

// Top view (x-y of the ground-truth world) of the estimate, SE(3)-aligned to the ground truth when
// there is one (at least 3 pairs), against the ground truth: equal axes, a scale bar, a legend.
// Unsupported when the build has no OpenCV.
struct PlotOptions {
  int width = 1000;   // [px]
  int height = 800;   // [px]
  std::string title;
};
Status writeTrajectoryPlot(const std::filesystem::path& png, const RunRecord& run,
                           const PlotOptions& options = {});

// The estimate SE(3)-aligned to the ground truth (the pairs that have one); the estimate itself
// when fewer than 3 pairs exist.
std::vector<SE3d> alignedEstimate(const RunRecord& run);

// Writes trajectory_kitti.txt and trajectory_tum.txt (and groundtruth_*.txt where the ground
// truth covers every frame) into `dir` (created).
Status writeTrajectories(const std::filesystem::path& dir, const RunRecord& run);

}  // namespace lvi::example
