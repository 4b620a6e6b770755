// Two-view sparse direct alignment (docs/vision.md §6): points with depth in a reference image,
// their patches taken from it, and the relative pose T_ref_cur that minimises the photometric
// error (Eq. V2) in the current image, by Levenberg–Marquardt-damped Gauss–Newton, coarse to fine,
// with the same residuals, Jacobians and brightness compensation as the filter's update (the
// reference camera plays the world, the current camera the IMU, T_imu_cam = identity).
// Used to check the photometric machinery on real images (tests/vision) and as a building block.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/vision/camera_model.hpp"
#include "lvi/vision/image_pyramid.hpp"
#include "lvi/vision/photometric_system.hpp"

namespace lvi::vision {

struct DirectAlignConfig {
  int max_iterations_per_level = 30;
  double step_eps = 1e-7;        // [rad, m] stop a level when the step is smaller
  double initial_lambda = 1e-4;  // LM damping (relative to the diagonal)
  bool warp_from_plane = true;   // affine warp from a plane facing the reference camera
  PhotometricConfig photometric;
  Status validate() const;
};

struct DirectAlignResult {
  SE3d T_ref_cur;
  int iterations = 0;
  int patches_used = 0;           // at the finest level, last iteration (both directions)
  double mean_abs_residual = 0.0; // [grey levels] same
  AffineBrightness brightness;
  bool converged = false;
};

// The pixel of largest |∇I| in every cell × cell block of the image whose |∇I| exceeds
// min_gradient [grey/px], `border` px away from the edges.
std::vector<Eigen::Vector2i> selectGradientPixels(const ImageF& image, int cell,
                                                  double min_gradient, int border);

// Aligns `cur` to `ref`: points_ref [m] are in the reference camera frame; both pyramids share
// `intrinsics` (level 0) and have the same number of levels. Errors: no points, mismatched
// pyramids, invalid config, fewer than 6 patches usable at the start.
Expected<DirectAlignResult> alignDirect(const ImagePyramid& ref, const ImagePyramid& cur,
                                        const CameraIntrinsics& intrinsics,
                                        const std::vector<Eigen::Vector3d>& points_ref,
                                        const SE3d& T_ref_cur_initial,
                                        const DirectAlignConfig& config = {});

// Both images' depth: the points of `ref` (points_ref, reference camera frame) aligned in `cur`
// and the points of `cur` (points_cur, current camera frame) aligned in `ref` at T_ref_cur⁻¹, one
// cost over both sets (each direction with its own brightness). More patches in view after
// large rotations, and an occlusion or a depth error in one frame does not bias both sets alike.
// Errors as alignDirect, also when points_cur is empty or has fewer than 6 full patches.
Expected<DirectAlignResult> alignDirectSymmetric(const ImagePyramid& ref, const ImagePyramid& cur,
                                                 const CameraIntrinsics& intrinsics,
                                                 const std::vector<Eigen::Vector3d>& points_ref,
                                                 const std::vector<Eigen::Vector3d>& points_cur,
                                                 const SE3d& T_ref_cur_initial,
                                                 const DirectAlignConfig& config = {});

}  // namespace lvi::vision
