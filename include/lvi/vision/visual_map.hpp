// The visual map (docs/vision.md §3): 3-D points taken from the LiDAR map, each keeping the patches
// of the frames that saw it (all pyramid levels, exposure-normalised) with the viewing direction
// and camera pose of each. At a new image the reference patch of a point is the observation whose
// viewing direction is nearest to the current one (the paper: "the nearest viewing angle"), and
// the affine warp A from that reference to the current view is induced by the point's local plane
// (its LiDAR normal, or a plane facing the reference camera when no normal is known).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/vision/camera_model.hpp"

namespace lvi::vision {

struct PatchObservation {
  std::vector<float> patches;  // num_levels × size², level-major, exposure-normalised
  Eigen::Vector3d view_dir_world = Eigen::Vector3d::UnitZ();  // unit, point → camera centre
  SE3d T_world_cam;            // the camera that took it
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // [px] level-0 position of the patch centre
  std::uint64_t frame = 0;
  // The calibration and IMU motion it was cut with (online calibration's anchors, Eq. V7).
  SE3d T_imu_cam;
  double t_d = 0.0;                                         // [s]
  Eigen::Vector3d omega_imu = Eigen::Vector3d::Zero();      // [rad/s] bias-corrected
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();        // [m/s]
};

struct VisualPoint {
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_world = Eigen::Vector3d::Zero();  // unit plane normal, or zero if unknown
  std::vector<PatchObservation> observations;         // oldest first
  std::uint64_t last_seen = 0;  // frame of the last successful alignment
  int failures = 0;             // consecutive frames in view but rejected
};

struct VisualMapConfig {
  std::size_t max_points = 2000;     // oldest-seen points are dropped beyond this
  int max_observations = 8;          // per point; the oldest is dropped beyond this
  double new_observation_angle = 0.087;  // [rad] a new patch is kept when the view differs more
  int max_failures = 3;              // consecutive rejections before a point is removed
  Status validate() const;
};

class VisualMap {
 public:
  explicit VisualMap(const VisualMapConfig& config = {}) : config_(config) {}

  const VisualMapConfig& config() const { return config_; }
  std::size_t size() const { return points_.size(); }
  bool empty() const { return points_.empty(); }
  const std::vector<VisualPoint>& points() const { return points_; }
  std::vector<VisualPoint>& points() { return points_; }

  void addPoint(VisualPoint point) { points_.push_back(std::move(point)); }

  // Adds an observation when its viewing direction differs from every stored one by more than
  // new_observation_angle (returns whether it was added); keeps at most max_observations.
  bool addObservation(std::size_t index, PatchObservation obs);

  // The observation with the nearest viewing angle to a camera at cam_centre_world (-1 if none).
  static int referenceIndex(const VisualPoint& point, const Eigen::Vector3d& cam_centre_world);

  // Removes points with failures >= max_failures, then the least recently seen ones beyond
  // max_points. Returns how many were removed.
  std::size_t prune();

  void clear() { points_.clear(); }

 private:
  VisualMapConfig config_;
  std::vector<VisualPoint> points_;
};

// The affine warp A_cur_ref (2 × 2, level-0 pixels per level-0 pixel) that maps offsets around
// the reference pixel uv_ref to offsets around the point's projection in the current camera,
// through the plane at p_world with normal n_world (zero: the plane facing the reference camera).
// False when the plane is seen edge-on or the warp is degenerate (|det| outside [0.1, 10]).
bool affineWarp(const CameraIntrinsics& intr, const SE3d& T_world_cam_ref,
                const Eigen::Vector2d& uv_ref, const SE3d& T_world_cam_cur,
                const Eigen::Vector3d& p_world, const Eigen::Vector3d& n_world,
                Eigen::Matrix2d* A_cur_ref);

}  // namespace lvi::vision
