// The normal equations of all patches of one image at one pyramid level and one pose (Eq. V2–V5):
// per pixel the residual r_k = I(u_k) − (α Q_k + β) and its Jacobian (Eq. V3); per patch an NCC
// gate; per frame the affine brightness (Eq. V4) profiled out in closed form; per pixel a Huber
// weight (IRLS, recomputed at every linearisation):
//   H = Σ w_k J_kᵀ J_k / σ²,  b = Σ w_k J_kᵀ r_k / σ²,  w_k = min(1, δ_H / |r_k|)          (Eq. V5)
// Used both by the filter's visual measurement (VisualMeasurement) and by two-view alignment
// (alignDirect). Pose columns: [δθ of R_world_imu (right), δp of p_world_imu (additive)].
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/vision/camera_calibration.hpp"
#include "lvi/vision/camera_model.hpp"
#include "lvi/vision/exposure.hpp"
#include "lvi/vision/image_pyramid.hpp"

namespace lvi::vision {

struct PhotometricConfig {
  int patch_size = 8;              // [px] patch edge (size × size residuals per point)
  double sigma = 8.0;              // [grey levels] per-pixel residual standard deviation
  double huber_delta = 12.0;       // [grey levels] Huber threshold (<= 0: plain least squares)
  double min_ncc = 0.0;            // patches whose NCC with the reference is below: dropped
  bool estimate_brightness = true; // profile out (α, β) (Eq. V4); false: the given α, β
  double min_alpha = 0.2;          // plausible gain range of the estimate
  double max_alpha = 5.0;
  Status validate() const;
};

// One map point at one level: the reference values (patch_size² floats, exposure-normalised) and
// the affine warp A (current pixels per reference pixel).
struct PatchTerm {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  const float* reference = nullptr;
  Eigen::Matrix2d A_cur_ref = Eigen::Matrix2d::Identity();
};

// Per patch after buildPhotometricSystem().
enum class PatchStatus : std::uint8_t { kUsed, kOutOfView, kGated };

struct PhotometricSystem {
  Eigen::Matrix<double, 6, 6> H = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
  double chi2 = 0.0;               // Σ w r² / σ²
  double mean_abs_residual = 0.0;  // [grey levels] over used pixels
  int num_residuals = 0;
  int patches_used = 0;
  int patches_out_of_view = 0;
  int patches_gated = 0;
  AffineBrightness brightness;     // the estimate used (or the given one)
  std::vector<PatchStatus> status; // one per term
  std::vector<float> ncc;          // one per term (0 when out of view)
  // buildCalibratedPhotometricSystem only (H, b above are then left zero): the normal equations
  // over [δθ_wi, δp_wi, δv, δθ_ic, δt_ic, δt_d] (camera_calibration.hpp, Eq. V6).
  Eigen::Matrix<double, kCalibratedColumns, kCalibratedColumns> H_calib =
      Eigen::Matrix<double, kCalibratedColumns, kCalibratedColumns>::Zero();
  Eigen::Matrix<double, kCalibratedColumns, 1> b_calib = Eigen::Matrix<double, kCalibratedColumns, 1>::Zero();
};

// Scratch buffers reused across calls (no allocation once grown).
struct PhotometricScratch {
  std::vector<float> value, ref, weight;
  std::vector<Eigen::Vector2d> grad;                 // ∇I per pixel
  std::vector<Eigen::Matrix<double, 2, 6>> J_uv_pose;  // per used patch (its pixels are contiguous)
  std::vector<CalibratedJacobian> J_uv_calib;          // the same, calibrated system
};

// Builds the normal equations at pose T_world_imu for the camera T_imu_cam. `brightness` is the
// starting (α, β) (the previous frame's), replaced by the estimate when enabled and well posed.
void buildPhotometricSystem(const ImageF& image, const CameraIntrinsics& level_intrinsics,
                            const SE3d& T_world_imu, const SE3d& T_imu_cam,
                            const std::vector<PatchTerm>& terms, const PhotometricConfig& config,
                            const AffineBrightness& brightness, PhotometricSystem* out,
                            PhotometricScratch* scratch);

// The same with the camera's pose at the image from `model` (extrinsic and time offset as
// unknowns, Eq. V6): fills out->H_calib / b_calib (16 columns) and the statistics; out->H, b zero.
// anchors (may be null): one per term, the reference patches' anchors (Eq. V7, camera_calibration.hpp)
// instead of the fixed PatchTerm::p_world.
void buildCalibratedPhotometricSystem(const ImageF& image, const CameraIntrinsics& level_intrinsics,
                                      const ImagePoseModel& model, const std::vector<PatchTerm>& terms,
                                      const PhotometricConfig& config, const AffineBrightness& brightness,
                                      PhotometricSystem* out, PhotometricScratch* scratch,
                                      const std::vector<PatchAnchor>* anchors = nullptr);

// Normalised cross-correlation of two n-vectors (0 when either has no variance).
double normalisedCrossCorrelation(const float* a, const float* b, int n);

// Samples a size × size patch centred at uv (level pixels) with offsets A d_k; false when any
// pixel falls outside the image.
bool extractPatch(const ImageF& image, const Eigen::Vector2d& uv, int size,
                  const Eigen::Matrix2d& A, float* out);

}  // namespace lvi::vision
