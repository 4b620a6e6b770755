// LioOdometry: the paper's LIO subsystem composed from the library's kernels, one sweep at a time.
//
//   per sweep:  preprocess (NaN/range/blind filters, voxel downsampling)
//               → IMU forward propagation of the state and covariance to the sweep's end
//               → deskew: backward IMU propagation gives each point's pose at its own time
//               → iterated Kalman update with point-to-plane residuals (Eq. 1, Eq. 3)
//               → insert the deskewed points into the voxel map, drop far voxels.
//
// Two modes: kLio (IMU + LiDAR, the state is imu::NavState: R, p, v, b_g, b_a, gravity on S2) and
// kLidarOnly (no IMU, e.g. KITTI odometry: a constant-velocity prediction of the pose and a
// constant-velocity deskew). The first sweep initialises the map; in kLio the state is
// initialised from the IMU samples before it (static initialiser when the start is still, the
// averaged specific force otherwise).
//
// Frames: world (gravity-aligned, origin and yaw of the IMU at the first sweep's end), imu, lidar.
// Outputs are T_world_imu at each sweep's END time (stamp + the last point's time offset).
#pragma once

#include <cstddef>
#include <deque>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/imu_sample.hpp"
#include "lvi/core/log.hpp"
#include "lvi/core/manifold_state.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/filter/degeneracy.hpp"
#include "lvi/filter/iterated_kalman_filter.hpp"
#include "lvi/imu/imu_params.hpp"
#include "lvi/imu/nav_state.hpp"
#include "lvi/imu/propagation.hpp"
#include "lvi/lidar/preprocess.hpp"
#include "lvi/lidar/scan_to_map.hpp"
#include "lvi/lidar/voxel_map.hpp"
#include "lvi/vision/visual_update.hpp"

namespace lvi {

namespace lio_tag {
LVI_STATE_TAG(R_world_imu);
LVI_STATE_TAG(p_world_imu);
}  // namespace lio_tag

// The state of the LiDAR-only mode: the IMU (body) pose alone.
using PoseState = ManifoldState<Rot<lio_tag::R_world_imu>, Vec3<lio_tag::p_world_imu>>;

enum class OdometryMode { kLio, kLidarOnly };

struct LioConfig {
  // Defaults measured on the simulator (docs/lio.md): a 0.5 m sweep grid (FAST-LIO's for a
  // VLP-16; campus drift no worse than 0.3 m, ~30 % less time), falling back to 0.3 m for sparse
  // sweeps (< 1500 points at 0.5 m, e.g. the hand-held Avia indoors), and a 0.1 m residual sigma.
  LioConfig() {
    preprocess.voxel_size = 0.5;
    preprocess.min_output_points = 1500;
    preprocess.fallback_voxel_size = 0.3;
    scan_to_map.point_sigma = 0.1;
  }

  OdometryMode mode = OdometryMode::kLio;
  imu::ImuParams imu = imu::ImuParams::adis16448();  // noise densities, gravity, max_dt
  SE3d T_imu_lidar;                                  // p_imu = T_imu_lidar · p_lidar
  bool deskew = true;                                // undistort each sweep (both modes)

  PreprocessConfig preprocess;     // blind zone, max range, voxel downsampling of the sweep
  VoxelMapConfig map;              // the local map
  double map_insert_voxel = 0.0;   // [m] extra downsampling before insertion (0: as preprocessed)
  // Far voxels are dropped (VoxelMap::removeFar, O(voxels)) only once the sensor moved this far
  // since the last removal: the map then spans at most map.max_distance + this [m].
  double map_prune_distance = 1.0;  // [m] (0: every sweep)
  ScanToMapConfig scan_to_map;     // association and residual noise
  IteratedKalmanFilterConfig filter;
  std::size_t min_matched_points = 30;  // fewer associated points: the update is skipped

  // kLio initialisation: IMU window before the first sweep's end used for the static initialiser.
  double init_window = 1.0;  // [s]
  // Initial standard deviations of the parts the initialiser does not fix.
  double init_velocity_std = 0.1;      // [m/s]
  double init_gyro_bias_std = 0.01;    // [rad/s]
  double init_acc_bias_std = 0.1;      // [m/s²]
  double init_gravity_std = 0.02;      // [rad]
  double init_attitude_std = 0.02;     // [rad] roll/pitch (yaw is the gauge, kept small)
  // kLidarOnly: random-walk noise on the constant-velocity prediction, per second.
  double cv_rotation_std = 0.1;  // [rad/√s]
  double cv_position_std = 0.5;  // [m/√s]
  // kLio: when the IMU stream has a gap longer than imu.max_dt, the sweep is refused and the
  // state is carried over the gap with constant velocity, its covariance growing by
  // cv_rotation_std, cv_position_std and this per second (so the next sweep can be processed).
  double imu_gap_velocity_std = 1.0;  // [m/s/√s]

  // Online LiDAR–IMU extrinsic estimation (kLio only, not with visual_update): the filter state
  // becomes imu::NavStateWithExtrinsics (23 DoF: NavState + R_imu_lidar, t_imu_lidar), started at
  // T_imu_lidar with these prior standard deviations; the IMU propagation holds the extrinsic
  // constant, plus an optional random walk per second (0: none). Off: the 17-DoF NavState, results
  // unchanged. The estimate and its σ are reported per LioFrame (docs/lio.md).
  bool estimate_extrinsic = false;
  double extrinsic_rotation_std = 0.05;      // [rad] prior σ per axis of R_imu_lidar
  double extrinsic_translation_std = 0.1;    // [m] prior σ per axis of t_imu_lidar
  double extrinsic_rotation_walk = 0.0;      // [rad/√s]
  double extrinsic_translation_walk = 0.0;   // [m/√s]

  // Per-sweep degeneracy report (Zhang et al. 2016) on the 6 × 6 pose block [δθ; δp] of the
  // measurement information HᵀR⁻¹H: `enabled` turns the analysis on; min_eigenvalue /
  // min_relative_eigenvalue are the thresholds (block_offset/size and project_update are not
  // used here: to hold the state along degenerate directions set filter.degeneracy).
  // Measured (σ = 0.1 m, VLP-16, docs/lio.md): smallest eigenvalue ≥ 7.2e3 on campus, 1.9e3–4.6e3
  // (min–median) in the tunnel; 200 flags only near-total loss of a direction, 6000 the tunnel.
  DegeneracyConfig degeneracy_report = [] {
    DegeneracyConfig d;
    d.enabled = true;
    d.min_eigenvalue = 200.0;
    return d;
  }();

  // Camera (docs/vision.md). lidar_update = false with visual_update = true is VIO-only: sweeps
  // only feed the map (at the filter's pose), the state is corrected by the camera alone.
  bool lidar_update = true;    // point-to-plane update per sweep (LIO, LVIO)
  bool visual_update = false;  // addImage() runs the photometric update (VIO, LVIO)
  vision::VisualUpdateConfig vision;  // intrinsics, T_imu_cam, time offset, patches, levels

  LogSink* log = nullptr;  // where warnings go (null: silent)

  Status validate() const;
};

// What one sweep gave.
struct LioFrame {
  double stamp_end = 0.0;  // [s] the sweep's end, the time of the pose
  SE3d T_world_imu;
  Eigen::Matrix<double, 6, 6> pose_covariance = Eigen::Matrix<double, 6, 6>::Zero();  // [δθ; δp]
  bool initialising = false;  // the first sweep: map seeded, no update
  bool updated = false;       // the filter update ran (enough points matched)
  bool converged = false;
  int iterations = 0;
  int associations = 0;       // neighbour searches of the update (<= iterations)
  PreprocessStats preprocess;
  AssociationStats association;
  std::size_t map_points = 0;
  // Degeneracy of this sweep's update (LioConfig::degeneracy_report): eigenvalues of the pose
  // block of HᵀR⁻¹H, ascending [1/rad², 1/m² mixed], and the unit eigenvector [δθ; δp] of the
  // smallest; zero when no update ran.
  Eigen::Matrix<double, 6, 1> information_eigenvalues = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 1> weakest_direction = Eigen::Matrix<double, 6, 1>::Zero();
  int degenerate_directions = 0;
  bool degenerate = false;
  // The LiDAR–IMU extrinsic used for this sweep (after its update when estimate_extrinsic) and
  // its standard deviations [δθ (rad); δt (m)] (zero when the extrinsic is not estimated).
  SE3d T_imu_lidar;
  Eigen::Matrix<double, 6, 1> extrinsic_std = Eigen::Matrix<double, 6, 1>::Zero();
};

// Counters of everything dropped or refused since creation.
struct LioCounters {
  std::size_t imu_rejected = 0;       // non-finite, non-increasing stamps
  std::size_t sweeps_rejected = 0;    // empty after preprocessing, no IMU coverage, bad stamps
  std::size_t updates_skipped = 0;    // too few matched points
  std::size_t updates_failed = 0;     // numerical failure: the prediction was kept
  std::size_t imu_gaps = 0;           // sweeps refused for a gap in the IMU (state bridged)
  std::size_t degenerate_sweeps = 0;  // updates with at least one degenerate direction
};

class LioOdometry {
 public:
  static Expected<LioOdometry> create(const LioConfig& config);

  // IMU samples in time order (kLio). Non-finite or non-increasing samples are refused (counted).
  Status addImu(const ImuSample& sample);

  // One sweep; point times are offsets from sweep.stamp. In kLio the IMU must cover the sweep's
  // end (samples up to at least end − imu.max_dt). A refused sweep leaves the state unchanged.
  Expected<LioFrame> addLidar(const PointCloud& sweep);

  bool initialized() const { return initialized_; }
  OdometryMode mode() const { return config_.mode; }
  double time() const { return state_time_; }  // [s] time of the current state
  SE3d pose() const;                           // T_world_imu at time()
  const imu::NavState& navState() const { return nav_filter_->state(); }  // kLio only
  // The current LiDAR–IMU extrinsic: LioConfig::T_imu_lidar, or its estimate (estimate_extrinsic).
  const SE3d& extrinsic() const { return T_imu_lidar_; }
  // The 23-DoF state with the extrinsic (estimate_extrinsic, once initialised), else null.
  const IteratedKalmanFilter<imu::NavStateWithExtrinsics>* extrinsicFilter() const {
    return ext_filter_ ? &*ext_filter_ : nullptr;
  }
  const VoxelMap& map() const { return map_; }
  const LioCounters& counters() const { return counters_; }
  const LioConfig& config() const { return config_; }
  // The IMU motion the last deskewed sweep (kLio, deskew on) was undistorted with: T_end_imu(t)
  // maps imu(t) into the IMU frame at that sweep's end (backward propagation from the predicted
  // end state). Null before the first such sweep and in kLidarOnly; check endTime() against the
  // frame's stamp_end (a sweep that was not deskewed leaves the previous one's).
  const imu::ImuSweepTrajectory* lastSweepMotion() const {
    return last_sweep_motion_ ? &*last_sweep_motion_ : nullptr;
  }

  // One camera image (kLio, visual_update): propagates the filter with the IMU to the image's
  // time (stamp − vision.time_offset) and runs the iterated photometric update (coarse to fine,
  // src/lio/lio_visual.cpp). Errors (state unchanged): visual_update off or missing calibration,
  // wrong image size, not initialised, time before the state or not covered by the IMU. Unusable
  // images (black, saturated, textureless, too few map points in view) give a frame with
  // updated = false and skip_reason, the state propagated only.
  Expected<vision::VisualFrame> addImage(const GrayImage& image);
  const vision::VisualMap* visualMap() const { return tracker_ ? &tracker_->map() : nullptr; }

 private:
  LioOdometry(const LioConfig& config, VoxelMap map);

  Status initialiseLio(double t_end);
  Status deskewAndCollect(const PointCloud& cloud, double t_end, const SE3d& T_world_imu_end,
                          const std::optional<Eigen::Matrix<double, 6, 1>>& xi_sweep);
  void insertIntoMap(const SE3d& T_world_imu);
  std::vector<ImuSample> imuWindow(double t_from, double t_to) const;
  void dropImuBefore(double t);
  void bridgeImuGap(double t_end);

  LioConfig config_;
  VoxelMap map_;
  std::deque<ImuSample> imu_;
  std::optional<IteratedKalmanFilter<imu::NavState>> nav_filter_;
  // estimate_extrinsic: the master filter; nav_filter_ then holds its NavState marginal (the first
  // 17 DoF, same layout), kept in sync after every change, for navState() and pose().
  std::optional<IteratedKalmanFilter<imu::NavStateWithExtrinsics>> ext_filter_;
  SE3d T_imu_lidar_;  // the extrinsic in use (config_.T_imu_lidar, or the estimate)
  Status syncNavFromExtrinsic();
  Status runExtrinsicUpdate(LioFrame* frame);
  std::optional<IteratedKalmanFilter<PoseState>> pose_filter_;
  bool initialized_ = false;
  double state_time_ = 0.0;
  // kLidarOnly: the last two sweep-end poses for the constant-velocity model.
  SE3d T_prev_;
  double t_prev_ = 0.0;
  bool have_prev_ = false;
  LioCounters counters_;
  std::optional<vision::VisualTracker> tracker_;  // created by the first addImage()
  // Buffers reused across sweeps (no per-sweep allocation once warm).
  PointCloud filtered_;
  PreprocessWorkspace preprocess_ws_;  // preprocessing scratch (copy and voxel set)
  std::vector<Eigen::Vector3d> points_lidar_end_;  // deskewed, in the LiDAR frame at the end
  std::optional<imu::ImuSweepTrajectory> last_sweep_motion_;  // lastSweepMotion()
  std::vector<Eigen::Vector3d> points_world_;
  Eigen::Vector3d last_prune_origin_ = Eigen::Vector3d::Constant(1e300);  // [m] world
};

}  // namespace lvi
