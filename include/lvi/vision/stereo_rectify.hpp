// Stereo rectification of a calibrated camera pair (docs/vision.md §7), own code (no OpenCV):
// both cameras are rotated into one frame `rect` whose x axis points along the baseline (from
// the left camera to the right one) and whose z axis is the left optical axis made orthogonal to
// it; both images are resampled into the same pinhole camera K_rect (no distortion), so that a
// world point falls on the same row of both rectified images and
//   u_left − u_right = d = f_rect b / z_rect                                            (S1)
// Frames: p_left = R_left_rect p_rect, p_right = R_right_rect (p_rect − b e_x) expressed in rect.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/image.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/so3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/vision/camera_model.hpp"
#include "lvi/vision/image_pyramid.hpp"

namespace lvi::vision {

class StereoRectification {
 public:
  // left, right: the two cameras (any distortion model, validated); T_left_right: p_left =
  // T_left_right · p_right. The rectified camera has the left one's size, f = the smaller of its
  // fx, fy, times `focal_scale` (< 1 widens the view), principal point at the image centre.
  // Errors: invalid intrinsics, a baseline < 1 mm, a right camera not to the side (|b_x| of the
  // baseline in the left frame below 0.7 |b|), a rotation between the cameras above 30°.
  static Expected<StereoRectification> create(const CameraIntrinsics& left, const CameraIntrinsics& right,
                                              const SE3d& T_left_right, double focal_scale = 1.0);

  const CameraIntrinsics& rectified() const { return rect_; }  // shared pinhole K_rect
  double baseline() const { return baseline_; }                // [m] > 0
  const SO3d& R_left_rect() const { return R_left_rect_; }     // p_left = R_left_rect · p_rect
  const SO3d& R_right_rect() const { return R_right_rect_; }

  // Resamples a left / right image (of the calibrated size) into K_rect by bilinear
  // interpolation; rectified pixels whose source is outside the image take the nearest border
  // pixel. Error: wrong image size.
  Expected<ImageF> rectifyLeft(const GrayImage& image) const { return remap(image, left_, map_left_); }
  Expected<ImageF> rectifyRight(const GrayImage& image) const { return remap(image, right_, map_right_); }

  // Source pixel (in the original left / right image) of rectified pixel (u, v), NaN when the
  // ray does not project into that camera.
  Eigen::Vector2f leftSource(int u, int v) const { return map_left_[index(u, v)]; }
  Eigen::Vector2f rightSource(int u, int v) const { return map_right_[index(u, v)]; }

 private:
  StereoRectification() = default;
  std::size_t index(int u, int v) const {
    return static_cast<std::size_t>(v) * static_cast<std::size_t>(rect_.width) + static_cast<std::size_t>(u);
  }
  Expected<ImageF> remap(const GrayImage& image, const CameraIntrinsics& cam,
                         const std::vector<Eigen::Vector2f>& map) const;

  CameraIntrinsics left_, right_, rect_;
  double baseline_ = 0.0;
  SO3d R_left_rect_, R_right_rect_;
  std::vector<Eigen::Vector2f> map_left_, map_right_;  // row-major over the rectified image
};

}  // namespace lvi::vision
