// Depth from a calibrated stereo pair for camera-only data (EuRoC; docs/vision.md §7): rectify
// both images (StereoRectification), pick the strongest-gradient pixel of each cell of a grid on
// the rectified left image, match them along the row (matchStereoPoints, Eq. S1) and return the
// points in the ORIGINAL left camera frame (p_left = R_left_rect · p_rect). These seed the visual
// map where the LiDAR sweeps would (lvi_run --euroc feeds them to LioOdometry as a depth sweep).
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/image.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/vision/camera_model.hpp"
#include "lvi/vision/stereo_depth.hpp"
#include "lvi/vision/stereo_rectify.hpp"

namespace lvi::vision {

struct StereoPointsConfig {
  int cell = 16;                // [px] one candidate pixel per cell of the rectified left image
  double min_gradient = 8.0;    // [grey/px] |∇I| (central differences) of a candidate at least
  int border = 8;               // [px] no candidates this close to the rectified image's edge
  double min_depth = 0.3;       // [m] kept points: depth range in the rectified frame
  double max_depth = 20.0;      // [m]
  double focal_scale = 1.0;     // StereoRectification::create's focal_scale
  StereoMatchConfig match;      // ZNCC window, disparity range, consistency tests
  Status validate() const;
};

struct StereoPointsStats {
  int candidates = 0;  // pixels searched
  int matched = 0;     // passed matchStereoPoints
  int kept = 0;        // and the depth range
};

class StereoPointSource {
 public:
  static Expected<StereoPointSource> create(const CameraIntrinsics& left, const CameraIntrinsics& right,
                                            const SE3d& T_left_right, const StereoPointsConfig& config = {});

  // Points in the left camera frame [m]. Errors: image sizes that differ from the calibration.
  Expected<std::vector<Eigen::Vector3d>> points(const GrayImage& left, const GrayImage& right,
                                                StereoPointsStats* stats = nullptr) const;

  const StereoRectification& rectification() const { return rect_; }
  const StereoPointsConfig& config() const { return config_; }

 private:
  StereoPointSource(StereoRectification rect, const StereoPointsConfig& config)
      : rect_(std::move(rect)), config_(config) {}
  StereoRectification rect_;
  StereoPointsConfig config_;
};

}  // namespace lvi::vision
