// The camera update of the iterated filter (the paper's Eq. 2 inside Eq. 3; docs/vision.md §5):
//
//   per image:  checks (size, calibration, black/saturated, texture)  → skipped with a reason
//               → pyramid; map points in view at the predicted pose, reference patch with the
//                 nearest viewing angle, affine warp from its plane          (VisualTracker)
//               → iterated update, coarse to fine: the measurement model linearises at the
//                 coarsest level first and moves one level finer when the state's step falls
//                 below level_step_eps or after iterations_per_level linearisations; the last
//                 linearisation (finest level) gives the posterior covariance (VisualMeasurement)
//               → bookkeeping at the updated pose: success/failure per point, new patches when
//                 the view changed, new points from the LiDAR points in empty grid cells.
//
// Library-only: no OpenCV types; images are lvi::GrayImage.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/assert.hpp"
#include "lvi/core/expected.hpp"
#include "lvi/core/image.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/filter/measurement.hpp"
#include "lvi/vision/camera_model.hpp"
#include "lvi/vision/image_pyramid.hpp"
#include "lvi/vision/photometric_system.hpp"
#include "lvi/vision/visual_map.hpp"

namespace lvi::vision {

struct VisualUpdateConfig {
  CameraIntrinsics camera;  // required (width 0: "missing calibration")
  SE3d T_imu_cam;           // p_imu = T_imu_cam · p_cam
  double time_offset = 0.0; // [s] camera stamp − IMU clock (the image's IMU time = stamp − this)

  int pyramid_levels = 3;
  int iterations_per_level = 3;    // linearisations at each coarse level at most
  double level_step_eps = 1e-4;    // [rad, m] a smaller state step moves to the next finer level
  int max_iterations = 10;         // the update's linearisations in all (>= pyramid_levels)
  PhotometricConfig photometric;   // patch size, σ, Huber, NCC gate, brightness estimation
  VisualMapConfig map;

  std::size_t max_points_per_frame = 500;  // map points used in one update
  std::size_t min_points = 15;             // fewer usable patches: the update is skipped
  double border = 4.0;                     // [px] extra margin beyond the patch at level 0
  int grid_cell = 32;                      // [px] one new point per empty cell at most
  double min_patch_gradient = 6.0;         // [grey/px] mean |∇I| of a new point's patch
  double min_depth = 0.3;                  // [m] new points: camera depth range
  double max_depth = 60.0;
  double occlusion_margin = 0.5;           // [m] new point deeper than its cell's nearest + this: occluded
  double success_ncc = 0.6;                // NCC at level 0 after the update: the point is tracked

  // Image checks (skip reasons).
  double min_mean_intensity = 8.0;    // [grey] darker: "black image"
  double max_mean_intensity = 247.0;  // brighter: "saturated image"
  double max_clipped_fraction = 0.85; // fraction of pixels at <= 2 or >= 253
  double min_texture = 1.0;           // [grey/px] mean |∇I| at level 1: below, "textureless"

  Status validate() const;
};

// What one image gave.
struct VisualFrame {
  double stamp = 0.0;          // [s] IMU time of the image (stamp − time_offset)
  bool updated = false;        // the filter took the visual update
  std::string skip_reason;     // why not (empty when updated)
  bool converged = false;
  int iterations = 0;
  int points_in_view = 0;      // map points selected at the predicted pose
  int points_used = 0;         // patches used at the finest level
  int points_tracked = 0;      // NCC above success_ncc after the update
  int points_added = 0;        // new map points
  std::size_t map_points = 0;
  AffineBrightness brightness; // the frame's estimate
  SE3d T_world_imu;            // after the update (or the prediction when skipped)
};

// Everything of the visual front end except the filter: map, per-frame selection, the
// coarse-to-fine linearisation schedule and the bookkeeping.
class VisualTracker {
 public:
  static Expected<VisualTracker> create(const VisualUpdateConfig& config);

  const VisualUpdateConfig& config() const { return config_; }
  const VisualMap& map() const { return map_; }
  VisualMap& map() { return map_; }
  std::uint64_t frameIndex() const { return frame_; }

  // Checks the image and builds its pyramid. A Status error is a caller error (wrong size); a
  // non-empty *skip_reason means the image is unusable (black, saturated, textureless).
  Status prepare(const GrayImage& image, std::string* skip_reason);

  // Selects the map points in view at the predicted pose (reference patch, warp); returns how
  // many. Resets the level schedule.
  int selectPoints(const SE3d& T_world_imu_pred);

  // One linearisation at pose T_world_imu with the level schedule (see the file comment).
  const PhotometricSystem& linearize(const SE3d& T_world_imu);
  int currentLevel() const { return level_; }

  // After the update (or instead of it, with updated = false): bookkeeping at T_world_imu and new
  // points from candidates_world (LiDAR points in the world frame). normal_of (may be empty)
  // gives the unit surface normal of a chosen candidate, false when unknown.
  using NormalFunction = std::function<bool(const Eigen::Vector3d& p_world, Eigen::Vector3d* n_world)>;
  void finishFrame(const SE3d& T_world_imu, bool updated,
                   const std::vector<Eigen::Vector3d>& candidates_world,
                   const NormalFunction& normal_of, VisualFrame* frame);

  const ImagePyramid& pyramid() const { return pyramid_; }
  const AffineBrightness& brightness() const { return brightness_; }

 private:
  explicit VisualTracker(const VisualUpdateConfig& config);

  VisualUpdateConfig config_;
  VisualMap map_;
  std::vector<CameraIntrinsics> level_intr_;
  ImagePyramid pyramid_;
  std::uint64_t frame_ = 0;
  AffineBrightness brightness_;
  // Per-frame selection.
  std::vector<std::size_t> selected_;              // indices into the map
  std::vector<std::vector<PatchTerm>> terms_;      // per level
  // Level schedule.
  int level_ = 0;
  int calls_at_level_ = 0;
  bool have_last_ = false;
  SE3d T_last_;
  PhotometricSystem system_;
  PhotometricScratch scratch_;
};

// The filter's measurement model (NormalEquations form). `pose_of(x)` returns T_world_imu of a
// state; rotation_offset / position_offset are the tangent indices of R_world_imu (right
// perturbation) and p_world_imu (additive). Call tracker.selectPoints() first.
template <typename State, typename PoseOf>
class VisualMeasurement {
 public:
  static constexpr int N = State::kDoF;

  VisualMeasurement(VisualTracker& tracker, PoseOf pose_of, int rotation_offset,
                    int position_offset)
      : tracker_(tracker), pose_of_(std::move(pose_of)), rot_(rotation_offset), pos_(position_offset) {
    LVI_ASSERT(rot_ >= 0 && rot_ + 3 <= N && pos_ >= 0 && pos_ + 3 <= N,
               "VisualMeasurement: pose offsets outside the state");
  }

  Status accumulate(const State& x, NormalEquations<N>& out) {
    const SE3d T_world_imu = pose_of_(x);
    if (!T_world_imu.isFinite()) return Status::NumericalError("VisualMeasurement: non-finite pose");
    const PhotometricSystem& s = tracker_.linearize(T_world_imu);
    last_used_ = s.patches_used;
    const int idx[2] = {rot_, pos_};
    for (int bi = 0; bi < 2; ++bi) {
      out.HtRinvr.template segment<3>(idx[bi]) += s.b.template segment<3>(3 * bi);
      for (int bj = 0; bj < 2; ++bj)
        out.HtRinvH.template block<3, 3>(idx[bi], idx[bj]) += s.H.template block<3, 3>(3 * bi, 3 * bj);
    }
    out.chi2 += s.chi2;
    out.num_residuals += s.num_residuals;
    return Status::Ok();
  }

  int lastPatchesUsed() const { return last_used_; }

 private:
  VisualTracker& tracker_;
  PoseOf pose_of_;
  int rot_, pos_;
  int last_used_ = 0;
};

}  // namespace lvi::vision
