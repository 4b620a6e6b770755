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

#include <cmath>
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
#include "lvi/vision/camera_calibration.hpp"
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

  // Online camera calibration (docs/vision.md §8; off by default: results unchanged). The
  // camera update then runs on NavStateWithCamera (24 DoF: NavState + R_imu_cam, t_imu_cam, t_d),
  // started at T_imu_cam and t_d = 0 (the image's IMU time = stamp − time_offset + t_d) with
  // these prior σ; between images an optional random walk per second (0: none).
  bool estimate_extrinsic = false;         // estimate T_imu_cam
  bool estimate_time_offset = false;       // estimate t_d
  double extrinsic_rotation_std = 0.05;    // [rad] prior σ per axis of R_imu_cam
  double extrinsic_translation_std = 0.1;  // [m] prior σ per axis of t_imu_cam
  double time_offset_std = 0.03;           // [s] prior σ of t_d
  double extrinsic_rotation_walk = 0.0;    // [rad/√s]
  double extrinsic_translation_walk = 0.0; // [m/√s]
  double time_offset_walk = 0.0;           // [s/√s]
  double max_time_offset = 0.2;            // [s] |t_d| is clamped to this (a bound on the model)
  // Reference patches anchored to the calibration they were cut with (Eq. V7, camera_calibration.hpp):
  // without it a patch cut at a pixel predicted with a wrong calibration keeps that calibration
  // self-consistent (the estimate then diverges).
  bool calibration_anchored_patches = true;
  // The calibrated update's information (H, b, χ²) times this (<= 1): a patch's 64 pixels are not
  // independent, and the calibration carries over from image to image without its cross-covariance.
  double calibration_information_scale = 1.0;
  bool estimateCalibration() const { return estimate_extrinsic || estimate_time_offset; }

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
  SE3d T_world_imu;            // after the update (or the prediction when skipped), at `stamp`
  // The calibration after this image: T_imu_cam, the effective time offset (camera stamp − IMU
  // time, i.e. config time_offset − t_d) and σ [δθ (rad) ×3; δt (m) ×3; t_d (s)] (zero when the
  // component is not estimated).
  SE3d T_imu_cam;
  double time_offset = 0.0;    // [s]
  Eigen::Matrix<double, 7, 1> calibration_std = Eigen::Matrix<double, 7, 1>::Zero();
};

// The online calibration's estimate (VisualUpdateConfig::estimate_*): mean and covariance over
// [δθ_ic, δt_ic, t_d]; cross-covariances with the NavState are not kept between images.
struct CameraCalibrationEstimate {
  SE3d T_imu_cam;
  double t_d = 0.0;  // [s] correction on top of VisualUpdateConfig::time_offset
  Eigen::Matrix<double, 7, 7> covariance = Eigen::Matrix<double, 7, 7>::Zero();
  double last_stamp = 0.0;  // [s] IMU time of the last image (random walk)
  bool have_stamp = false;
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
  // The same with the extrinsic and time offset as unknowns (PhotometricSystem::H_calib, Eq. V6).
  const PhotometricSystem& linearizeCalibrated(const ImagePoseModel& model);

  // The camera extrinsic used by selection, linearize() and finishFrame(): the configuration's,
  // or the online estimate (setExtrinsic).
  const SE3d& extrinsic() const { return T_imu_cam_; }
  void setExtrinsic(const SE3d& T_imu_cam) { T_imu_cam_ = T_imu_cam; }
  // The online calibration (initialised from the configuration).
  const CameraCalibrationEstimate& calibration() const { return calibration_; }
  CameraCalibrationEstimate& calibration() { return calibration_; }
  // The IMU motion at the current image (bias-corrected ω, world v): stored with its new patches
  // (the anchors of Eq. V7). Set before finishFrame() when the calibration is estimated.
  void setCaptureMotion(const Eigen::Vector3d& omega_imu, const Eigen::Vector3d& v_world) {
    capture_omega_ = omega_imu;
    capture_v_ = v_world;
  }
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
  SE3d T_imu_cam_;  // the extrinsic in use
  CameraCalibrationEstimate calibration_;
  VisualMap map_;
  std::vector<CameraIntrinsics> level_intr_;
  ImagePyramid pyramid_;
  std::uint64_t frame_ = 0;
  AffineBrightness brightness_;
  // Per-frame selection.
  std::vector<std::size_t> selected_;              // indices into the map
  std::vector<std::vector<PatchTerm>> terms_;      // per level
  std::vector<PatchAnchor> anchors_;               // per selected point (calibration_anchored_patches)
  Eigen::Vector3d capture_omega_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d capture_v_ = Eigen::Vector3d::Zero();
  // Level schedule.
  int level_ = 0;
  int calls_at_level_ = 0;
  bool have_last_ = false;
  SE3d T_last_;
  SE3d T_ic_last_;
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

// The calibrated camera update's measurement model on a state with the NavState's R_world_imu,
// p_world_imu, v_world_imu and tag::R_imu_cam, t_imu_cam, time_offset (NavStateWithCamera).
// omega_imu: the bias-corrected angular rate at the propagation time; t_d_prop: the t_d the state
// was propagated with (Δ = t_d − t_d_prop). Columns of components not estimated are dropped (their
// state entries then stay at the prior). Call tracker.selectPoints() first.
template <typename State>
class CalibratedVisualMeasurement {
 public:
  static constexpr int N = State::kDoF;

  // information_scale: H, b, χ² times it (the per-pixel σ divided by its square root).
  CalibratedVisualMeasurement(VisualTracker& tracker, const Eigen::Vector3d& omega_imu, double t_d_prop,
                              bool estimate_extrinsic, bool estimate_time_offset,
                              double information_scale = 1.0)
      : tracker_(tracker),
        omega_(omega_imu),
        t_d_prop_(t_d_prop),
        extrinsic_(estimate_extrinsic),
        time_offset_(estimate_time_offset),
        scale_(information_scale) {}

  ImagePoseModel modelOf(const State& x) const {
    ImagePoseModel m;
    m.R_world_imu = x.template get<imu::tag::R_world_imu>();
    m.p_world_imu = x.template get<imu::tag::p_world_imu>();
    m.v_world_imu = x.template get<imu::tag::v_world_imu>();
    m.omega_imu = omega_;
    m.R_imu_cam = x.template get<tag::R_imu_cam>();
    m.t_imu_cam = x.template get<tag::t_imu_cam>();
    m.dt = time_offset_ ? x.template get<tag::time_offset>()(0) - t_d_prop_ : 0.0;
    m.t_d_base = t_d_prop_;
    return m;
  }

  Status accumulate(const State& x, NormalEquations<N>& out) {
    const ImagePoseModel m = modelOf(x);
    if (!m.T_world_imu_at_image().isFinite() || !m.T_imu_cam().isFinite() || !std::isfinite(m.dt))
      return Status::NumericalError("CalibratedVisualMeasurement: non-finite state");
    const PhotometricSystem& s = tracker_.linearizeCalibrated(m);
    last_used_ = s.patches_used;
    // Blocks of the 16 columns: [θ_wi, p_wi, v, θ_ic, t_ic] (3 each) and t_d (1).
    const int off[6] = {State::template offset<imu::tag::R_world_imu>(),
                        State::template offset<imu::tag::p_world_imu>(),
                        State::template offset<imu::tag::v_world_imu>(),
                        State::template offset<tag::R_imu_cam>(),
                        State::template offset<tag::t_imu_cam>(),
                        State::template offset<tag::time_offset>()};
    const int col[6] = {0, 3, 6, 9, 12, 15};
    const int dim[6] = {3, 3, 3, 3, 3, 1};
    const bool use[6] = {true, true, time_offset_, extrinsic_, extrinsic_, time_offset_};
    for (int bi = 0; bi < 6; ++bi) {
      if (!use[bi]) continue;
      out.HtRinvr.segment(off[bi], dim[bi]) += scale_ * s.b_calib.segment(col[bi], dim[bi]);
      for (int bj = 0; bj < 6; ++bj)
        if (use[bj])
          out.HtRinvH.block(off[bi], off[bj], dim[bi], dim[bj]) +=
              scale_ * s.H_calib.block(col[bi], col[bj], dim[bi], dim[bj]);
    }
    out.chi2 += scale_ * s.chi2;
    out.num_residuals += s.num_residuals;
    return Status::Ok();
  }

  int lastPatchesUsed() const { return last_used_; }

 private:
  VisualTracker& tracker_;
  Eigen::Vector3d omega_;
  double t_d_prop_;
  bool extrinsic_, time_offset_;
  double scale_ = 1.0;
  int last_used_ = 0;
};

}  // namespace lvi::vision
