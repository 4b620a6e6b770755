// Depth for camera-only data (docs/vision.md §7): sparse stereo matching on a rectified pair.
// For each requested left pixel (u, v) the right image is searched along the same row,
// u_r = u − d, d ∈ [min_disparity, max_disparity], by zero-mean normalised cross-correlation (ZNCC)
// of (2h+1)² windows; the best integer d is refined by a parabola through its neighbours' costs,
// checked by a right-to-left search (|d_rl − d| ≤ max_lr_diff) and a uniqueness test, and gives
//   z = f_x b / d,   p_left = z ((u − c_x)/f_x, (v − c_y)/f_y, 1)                          (S1)
// Deterministic, no OpenCV (the library has none); the points feed alignDirect or a visual map.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/status.hpp"
#include "lvi/vision/camera_model.hpp"
#include "lvi/vision/image_pyramid.hpp"

namespace lvi::vision {

struct StereoMatchConfig {
  int half_window = 3;          // [px] h: (2h+1)² ZNCC window
  double min_disparity = 1.0;   // [px] (far limit: z ≤ f_x b / min_disparity)
  double max_disparity = 128.0; // [px] (near limit)
  double min_zncc = 0.8;        // best match's ZNCC at least
  double uniqueness = 0.03;     // best ZNCC must beat every other local maximum by this much
  double max_lr_diff = 1.0;     // [px] left-right consistency
  double min_texture = 2.0;     // [grey levels] window standard deviation at least
  Status validate() const;
};

struct StereoPoint {
  Eigen::Vector2i pixel = Eigen::Vector2i::Zero();    // left image [px]
  double disparity = 0.0;                             // [px] sub-pixel
  double zncc = 0.0;
  Eigen::Vector3d p_left = Eigen::Vector3d::Zero();   // [m] left (rectified) camera frame
};

// Matches `pixels` of the rectified left image in the rectified right image. `rectified` are the
// shared pinhole intrinsics of both (no distortion), `baseline` [m] > 0 the right camera's offset
// along the left camera's +x. Errors: size mismatch, distortion, bad baseline or config. Pixels
// that fail a test are left out (not an error).
Expected<std::vector<StereoPoint>> matchStereoPoints(const ImageF& left, const ImageF& right,
                                                     const CameraIntrinsics& rectified,
                                                     double baseline,
                                                     const std::vector<Eigen::Vector2i>& pixels,
                                                     const StereoMatchConfig& config = {});

}  // namespace lvi::vision
