// LviSlam: the thin facade a firmware project drives from its sensor callbacks.
//
//   lvi::LviSlamConfig config;                       // documented defaults, units below
//   config.lio.T_imu_lidar = ...;  config.lio.imu = ...;
//   auto slam = lvi::LviSlam::create(config, std::move(detector));   // detector may be null
//   if (!slam) { report slam.status(); }
//   (*slam)->addImu(sample);  (*slam)->addLidar(sweep);  (*slam)->addImage(image);
//   lvi::SlamState s = (*slam)->currentState();       // IMU rate, corrected by the back end
//   (*slam)->flush();  auto traj = (*slam)->trajectory();
//
// Pipeline. Input goes into a reorder buffer (lvi/slam/reorder_buffer.hpp), sorted by the time
// the measurement is complete on the IMU clock (IMU: stamp; LiDAR: the sweep's END; image:
// stamp; each after its per-sensor offset). Buffered input is released in time order once it is
// older than the newest input minus `reorder_window`; input older than that release horizon is
// dropped and counted as late. Released IMU samples and sweeps go to the front end
// (lvi::LioOdometry) ON THE CALLER'S THREAD. A keyframe selector (lvi/slam/keyframe_selector.hpp)
// picks keyframes by distance, angle and time; each keyframe goes to the back end (pose graph
// with odometry and loop factors, Ceres) and loop detection, which run on ONE worker thread
// (threaded = true) or inline on the caller's thread (threaded = false: bit-for-bit
// deterministic). The back end never feeds back into the filter: it publishes a correction
// T_world_odom, applied to every output.
//
// Frames: odom = the front end's world (gravity-aligned, origin at the first sweep's end);
// world = the pose graph's frame (equal to odom until a loop closes; after loadMap() and a
// relocalisation, the saved map's frame). All output poses are T_world_imu.
//
// Threading: every add*/flush/shutdown/setCallbacks/loadMap call must come from ONE caller
// thread at a time (the "caller thread"). The const outputs (currentState, keyframes, trajectory,
// globalMap, counters, saveMap) may be called from any thread at any time. See docs/facade.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lvi/backend/pose_graph.hpp"
#include "lvi/core/expected.hpp"
#include "lvi/core/image.hpp"
#include "lvi/core/imu_sample.hpp"
#include "lvi/core/log.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/io/trajectory_io.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi/loop/loop_detector.hpp"

// TODO(lead): drop the guard once lvi/loop/verification.hpp (the loop engineer's) has landed;
// until then the facade builds without geometric verification (every candidate is rejected with
// the reason "no loop verifier built").
#if __has_include("lvi/loop/verification.hpp")
#include "lvi/loop/loop_consistency.hpp"
#include "lvi/loop/verification.hpp"
#define LVI_SLAM_HAS_LOOP_VERIFIER 1
#else
#define LVI_SLAM_HAS_LOOP_VERIFIER 0
#endif

namespace lvi {

using KeyframeId = loop::KeyframeId;

// Health of the estimate (in SlamState).
enum class Health {
  kInitialising,  // no sweep has initialised the front end yet
  kOk,            // LiDAR (or visual) updates arrive
  kDegraded,      // no successful LiDAR/visual update for > HealthConfig::degraded_after while the IMU
                  // carries on (blackout, covered sensor, too few matches), or repeated refusals
  kLost,          // no successful update for > HealthConfig::lost_after, or the state is not finite
};
const char* toString(Health health);

// Keyframe selection: a new keyframe when the IMU moved / turned / waited this much since the last.
struct KeyframeSelectionConfig {
  double distance = 1.0;      // [m]
  double angle = 0.2;         // [rad]
  double max_interval = 5.0;  // [s] also while standing still
  double cloud_voxel = 0.25;  // [m] voxel of the stored keyframe cloud (loop verification, map)
  // Deskew the stored cloud with the front end's IMU motion of the sweep (kLio:
  // LioOdometry::lastSweepMotion(), as its own deskew); false, or kLidarOnly: constant velocity
  // between the previous and this sweep's end poses.
  bool deskew_with_imu = true;
  // Resource bound (issue #10): at most this many of this run's keyframe clouds are held in
  // memory (positions only, 12 B a point); beyond it the oldest cloud is dropped (its pose, graph
  // factors and trajectory stay). A loop candidate whose match cloud was dropped is skipped
  // (SlamCounters::loops_skipped_evicted); globalMap() and saveMap() hold only the clouds in
  // memory. Loaded (loadMap) clouds are not counted or dropped. 0: no bound. ~2000 keyframes ≈
  // 400 s at 5 keyframes/s ≈ 100 MB at ~4000 points a keyframe.
  std::size_t max_clouds_in_memory = 2000;
  Status validate() const;
};

// Synchronisation of the sensor streams.
struct SyncConfig {
  // [s] Input is held this long (on the IMU clock, measured by the newest input) so that
  // out-of-order input within the window is sorted. 0: no reordering, anything out of order is
  // late. The front end lags the newest input by this much.
  double reorder_window = 0.05;
  // Per-sensor offsets: t_imu_clock = t_sensor + offset [s] (applied to IMU stamps, sweep stamps,
  // image stamps before buffering).
  double imu_time_offset = 0.0;
  double lidar_time_offset = 0.0;
  double camera_time_offset = 0.0;
  // Input ahead of the newest input by more than this is refused (InvalidArgument, counted as
  // invalid): a clock jump forward would otherwise declare everything before it late. [s]
  double max_future_jump = 10.0;
  Status validate() const;
};

struct HealthConfig {
  double degraded_after = 0.5;  // [s] without a successful LiDAR update (IMU time)
  double lost_after = 5.0;      // [s]
  Status validate() const;
};

// Divergence detection and reset (issue #10, docs/reliability.md). Per sweep (kLio, front end
// initialised): the LiDAR update's correction of the IMU prediction, δ = [Log(R_predᵀ R); p − p_pred]
// (rotation right-perturbed, position in odom), against the prediction's pose covariance P_pred:
// NEES = δᵀ P_pred⁻¹ δ (χ² with 6 DoF when the covariance is right); and the fraction of the
// sweep's points that found a map plane. `consecutive_sweeps` sweeps in a row with NEES >
// max_nees or a match ratio < min_match_ratio declare a divergence: the front end is re-created
// (it re-initialises from the IMU at the next sweep), health is kLost until its first update, and
// its new frame is joined to the old odom frame at the IMU-propagated pose (position and yaw); the
// first keyframe after it gets a weak odometry factor (a loop can re-place the new segment).
struct DivergenceConfig {
  bool enabled = true;
  double max_nees = 1000.0;          // χ²₆(0.9999) = 27.9, widened: P_pred is approximate
  double min_match_ratio = 0.25;     // matched / associated points of a sweep (one sweep below: diverged)
  std::size_t consecutive_sweeps = 1;  // sweeps in a row over max_nees or under min_match_ratio
  // Slow divergence: a match ratio under sustained_match_ratio for sustained_sweeps in a row.
  double sustained_match_ratio = 0.7;
  std::size_t sustained_sweeps = 10;
  // No test for this many sweeps after an initialisation, a reset or an IMU gap (the prediction's
  // covariance is not meaningful then).
  std::size_t grace_sweeps = 20;
  double reinit_velocity_std = 5.0;  // [m/s] initial velocity σ of the re-created front end
  Status validate() const;
};

struct LoopClosureConfig {
  loop::LoopQueryOptions query;  // candidates per query, recent keyframes excluded
  // Candidates whose match is fewer than this many keyframes before the query are ignored (on
  // top of query.exclude_recent_keyframes, which the detector applies).
  std::size_t min_keyframe_gap = 20;
#if LVI_SLAM_HAS_LOOP_VERIFIER
  loop::VerificationConfig verification;  // geometric verification (lvi/loop/verification.hpp)
  // Loop consistency (issue #7, lvi/loop/loop_consistency.hpp): a verified loop between two of
  // this run's keyframes enters the graph only when it is in the checker's largest consistent set
  // (odometry test against the front end's poses, pairwise cycle test, max clique) at the time it
  // is verified; a loop already in the graph that later falls out of the set has its factor
  // removed. Loops to a loaded (saved-map) keyframe are not checked (no odometry path to them).
  // Held-back loops: SlamCounters::loops_inconsistent, LoopEvent reason "inconsistent: ...".
  // Off by default: on, it held back every true loop of a bounded-graph Scan Context run
  // (docs/facade.md, "Loop consistency").
  bool enable_consistency = false;
  loop::LoopConsistencyConfig consistency;
#endif
  // Information of an accepted loop = the verifier's information × this (1: as given).
  double information_scale = 1.0;
  // After loadMap(): verified loops from this run to the saved map's (fixed) keyframes, once
  // relocalised, enter the graph without the loop kernel (config.backend's DCS would down-weight
  // them against a drifting odometry chain; the saved map is trusted). false: kernel as for loops.
  bool trust_saved_map = true;
  Status validate() const;
};

// Output history (issue #10: flat memory over long runs; docs/facade.md "Streaming outputs").
// Default (stream = false): trajectory() and keyframes() hold the whole run (one 72-B record a
// sweep, ~200 B a keyframe: ~6 MB an hour at 10 Hz and 5 keyframes/s).
// stream = true: each sweep's pose and each keyframe record is handed to
// LviSlamCallbacks::on_final_pose / on_final_keyframe once it is FINAL (cannot change any more):
// a keyframe when it leaves the pose graph (frozen by max_graph_keyframes) or at once without the
// back end; a sweep with its keyframe. Records are emitted in order, exactly once; the rest are
// emitted by shutdown() (or the destructor). In memory stay only the records not final yet, the
// newest `recent_frames` final sweeps and `recent_keyframes` final keyframe records (plus the
// keyframe records whose cloud is in memory or that a sweep in memory refers to): trajectory(),
// keyframes(), globalMap() and saveMap() see only those. Loaded (loadMap) keyframes are never
// streamed or dropped. Needs max_graph_keyframes > 0 when the back end is on (else nothing would
// be final before shutdown).
struct OutputHistoryConfig {
  bool stream = false;
  std::size_t recent_frames = 600;     // [sweeps] final sweep records kept (600 ≈ 60 s at 10 Hz)
  std::size_t recent_keyframes = 100;  // [keyframes] final keyframe records kept
};

struct LviSlamConfig {
  LviSlamConfig();  // sets the back end's loop kernel to DCS (Φ = 10), see docs/backend.md

  LioConfig lio;  // the front end: mode kLio (IMU + LiDAR) or kLidarOnly, extrinsics, noise

  // Module switches (the paper's Table I ablation). They set lio.lidar_update / lio.visual_update.
  bool enable_lidar_update = true;  // false (VIO-only, needs enable_vision): sweeps only feed the map
  bool enable_vision = false;       // images to LioOdometry::addImage (needs lio.vision calibrated);
                                    // false: images are counted as disabled ("vision disabled")
  bool enable_backend = true;       // pose graph over keyframes
  bool enable_loop_closure = true;  // needs enable_backend and a detector to do anything

  // true: back end + loop detection on one worker thread; false: inline on the caller's thread,
  // bit-for-bit deterministic.
  bool threaded = true;

  KeyframeSelectionConfig keyframes;
  SyncConfig sync;
  HealthConfig health;
  DivergenceConfig divergence;
  LoopClosureConfig loop;
  backend::PoseGraphOptions backend;
  // Floors on the odometry factors' standard deviations (the LIO covariance difference between
  // consecutive keyframes can be tiny or singular).
  double min_odometry_sigma_rot = 1e-3;  // [rad]
  double min_odometry_sigma_pos = 1e-2;  // [m]

  // Resource bound of the pose graph (issue #10): at most this many of this run's keyframes are
  // *active* poses of the back end's graph (0: no bound). Beyond it the oldest is *frozen*: its
  // pose and every factor on it leave the graph (the factors are dropped, not summarised), and the
  // new oldest active pose is held fixed (it carries the removed part's optimum and the gauge).
  // Its last optimised pose stays in keyframes()/trajectory() (one record per keyframe). A loop
  // accepted to a frozen keyframe (its cloud still in memory: keyframes.max_clouds_in_memory)
  // re-adds it as a fixed pose (an anchor; at most this many anchors, oldest removed first).
  // Loaded (loadMap) keyframes are not counted. 2000 ≈ 400 s at 5 keyframes/s.
  std::size_t max_graph_keyframes = 2000;

  OutputHistoryConfig history;  // in-memory history (default) or streaming of final records

  LogSink* log = nullptr;  // warnings (null: silent); called from the caller and worker threads

  Status validate() const;
};

// The estimate at the latest IMU sample (kLio) or sweep (kLidarOnly), in world (corrected).
struct SlamState {
  double stamp = 0.0;  // [s] IMU clock
  SE3d T_world_imu;
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();     // [m/s] (zero in kLidarOnly before 2 sweeps)
  Eigen::Vector3d bias_gyro = Eigen::Vector3d::Zero();   // [rad/s] (kLio)
  Eigen::Vector3d bias_acc = Eigen::Vector3d::Zero();    // [m/s²] (kLio)
  // Over [δθ (rad, right perturbation of R_world_imu); δp (m, world)], in the odom frame: the
  // filter's at the last sweep, grown by IMU propagation since (an approximation: the filter's
  // cross terms with velocity and biases are not exported).
  Eigen::Matrix<double, 6, 6> pose_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  Health health = Health::kInitialising;
  SE3d T_world_odom;          // the back end's correction applied
  double last_lidar_update = 0.0;  // [s] time of the last LiDAR (or visual) update of the filter
  bool relocalised = false;   // after loadMap(): the run has been placed in the saved map
};

// One processed sweep.
struct FrameInfo {
  std::size_t index = 0;  // processed-sweep count, from 0
  double stamp = 0.0;     // [s] the sweep's end (IMU clock)
  SE3d T_odom_imu;        // front end
  SE3d T_world_imu;       // with the correction known when the sweep was processed
  Eigen::Matrix<double, 6, 6> pose_covariance = Eigen::Matrix<double, 6, 6>::Zero();
  bool updated = false;   // the LiDAR update ran
  bool keyframe = false;
  KeyframeId keyframe_id = 0;  // valid when keyframe
  // Divergence statistics of this sweep (DivergenceConfig): NEES of the update's correction of
  // the IMU prediction (0 when not tested or no update) and matched / associated points (1 when
  // not tested).
  double innovation_nees = 0.0;
  double match_ratio = 1.0;
  bool diverged = false;  // this sweep declared a divergence (the front end was reset after it)
};

struct KeyframeInfo {
  KeyframeId id = 0;
  double stamp = 0.0;  // [s] sweep end
  SE3d T_odom_imu;     // front-end estimate (for loaded keyframes: the saved pose)
  SE3d T_world_imu;    // optimised (equal to T_world_odom · T_odom_imu before any optimisation)
  bool loaded = false; // from loadMap()
  bool cloud_in_memory = false;  // false once dropped by keyframes.max_clouds_in_memory
};

struct LoopEvent {
  KeyframeId query_id = 0;
  KeyframeId match_id = 0;
  double score = 0.0;        // detector's
  bool accepted = false;
  std::string reason;        // why rejected (or "accepted")
  double fitness = 0.0;      // verifier's (meaning per lvi/loop/verification.hpp)
  double inlier_ratio = 0.0;
  SE3d T_match_query_imu;    // query IMU frame → match IMU frame (when verified)
  bool relocalisation = false;  // the match is a loaded keyframe and this placed the run
};

struct BackendEvent {
  std::size_t run = 0;             // back-end optimisation count, from 1
  std::size_t keyframes = 0;
  std::size_t loops = 0;           // loop factors in the graph
  bool usable = false;
  double initial_cost = 0.0, final_cost = 0.0;
  int iterations = 0;
  double time_s = 0.0;             // [s] wall time of the solve
  SE3d T_world_odom;               // the correction published
};

struct SensorCounters {
  std::size_t received = 0;   // calls
  std::size_t processed = 0;  // reached the front end and were accepted
  std::size_t late = 0;       // older than the release horizon: dropped
  std::size_t invalid = 0;    // refused on arrival: non-finite, empty, bad size, clock jump
  std::size_t rejected = 0;   // refused by the front end when released (duplicate stamp, no IMU
                              // coverage, nothing left after preprocessing, ...)
  std::size_t disabled = 0;   // dropped because their module is off ("vision disabled")
};

struct SlamCounters {
  SensorCounters imu, lidar, image;
  std::size_t sweeps = 0;          // processed sweeps (frames)
  std::size_t sweeps_updated = 0;  // with a LiDAR update
  std::size_t images_updated = 0;  // processed images whose visual update the filter took (the
                                   // rest of image.processed were skipped with a reason)
  std::size_t keyframes = 0;       // created in this run (loaded ones not counted)
  std::size_t loops_proposed = 0;  // candidates from the detector (after the gap filter)
  std::size_t loops_accepted = 0;
  std::size_t loops_rejected = 0;
  std::size_t backend_runs = 0;
  std::size_t backend_failures = 0;
  std::size_t relocalisations = 0;
  std::size_t divergences = 0;     // front-end resets by the divergence detector
  std::size_t worker_queue_max = 0;  // high-water mark of keyframes waiting for the worker
  // Keyframe cloud storage (KeyframeSelectionConfig::max_clouds_in_memory), for the outputs
  // (globalMap, saveMap); the worker's copy for loop verification follows the same bound.
  std::size_t keyframe_clouds_in_memory = 0;        // this run's + loaded
  std::size_t keyframe_cloud_points_in_memory = 0;  // their points
  std::size_t keyframe_clouds_evicted = 0;          // this run's clouds dropped by the bound
  std::size_t loops_skipped_evicted = 0;  // candidates skipped: the match's cloud was dropped
  // Pose-graph bound (LviSlamConfig::max_graph_keyframes), after the worker's last keyframe.
  std::size_t graph_poses = 0;        // poses in the graph (active + anchors + loaded)
  std::size_t graph_factors = 0;      // factors in the graph
  std::size_t keyframes_frozen = 0;   // this run's keyframes removed from the graph
  std::size_t loops_to_frozen = 0;    // accepted loops that re-added a frozen keyframe as anchor
  // Output history (LviSlamConfig::history): records held for trajectory()/keyframes(), and
  // records handed to on_final_pose / on_final_keyframe (stream mode).
  std::size_t frames_in_memory = 0;            // sweep records
  std::size_t keyframe_records_in_memory = 0;  // keyframe records (this run's + loaded)
  std::size_t frames_streamed = 0;
  std::size_t keyframes_streamed = 0;
  // Loop consistency (LoopClosureConfig::consistency): verified loops it held back from the graph.
  std::size_t loops_inconsistent = 0;
  std::size_t loops_retracted = 0;  // loop factors removed when their loop fell out of the set
};

// Callbacks. on_state, on_frame, on_keyframe: on the caller's thread, inside addImu/addLidar/
// addImage/flush. on_loop, on_backend: on the worker thread (threaded) or the caller's (inline).
// No facade lock is held while a callback runs: callbacks may call the const outputs, but must not
// call add*/flush/shutdown/setCallbacks/loadMap. Keep them short (they delay the thread).
struct LviSlamCallbacks {
  std::function<void(const SlamState&)> on_state;       // every released IMU sample / sweep
  std::function<void(const FrameInfo&)> on_frame;       // every processed sweep
  std::function<void(const KeyframeInfo&)> on_keyframe; // every new keyframe
  std::function<void(const LoopEvent&)> on_loop;        // every verified candidate
  std::function<void(const BackendEvent&)> on_backend;  // every optimisation
  // Stream mode (LviSlamConfig::history.stream): every final sweep pose (T_world_imu at the
  // sweep's end, as trajectory() would give it from then on) and keyframe record, in order, once
  // each. On the worker thread (threaded, back end on), else the caller's; at shutdown() on the
  // caller's. Unused without stream mode.
  std::function<void(const io::StampedPose&)> on_final_pose;
  std::function<void(const KeyframeInfo&)> on_final_keyframe;
};

class LviSlam {
 public:
  // Validates the config. `detector` (optional) proposes loop candidates; with none, loop closure
  // does nothing (no built-in fallback), and relocalisation after loadMap() is not possible.
  static Expected<std::unique_ptr<LviSlam>> create(const LviSlamConfig& config,
                                                   std::unique_ptr<loop::LoopDetector> detector = nullptr,
                                                   LviSlamCallbacks callbacks = {});
  ~LviSlam();  // shutdown()
  LviSlam(const LviSlam&) = delete;
  LviSlam& operator=(const LviSlam&) = delete;

  // Input (caller thread). OK: accepted into the buffer (and anything released processed; the
  // front end's refusals of released input are counted, logged and seen in on_frame/counters,
  // not returned). InvalidArgument: non-finite values, empty cloud, bad image size, a clock jump
  // beyond sync.max_future_jump. OutOfRange: late (older than the release horizon).
  // FailedPrecondition: after shutdown(). Every refusal is counted in counters().
  Status addImu(const ImuSample& sample);
  Status addLidar(const PointCloud& sweep);  // point times: offsets from sweep.stamp
  Status addImage(const GrayImage& image);

  // Processes everything buffered (the release horizon moves to the newest input), then waits
  // until the worker is idle. Input older than the newest released input is late afterwards.
  Status flush();
  // Stops the worker (pending keyframes are finished first unless `discard_pending`); idempotent,
  // safe while the worker is busy; the destructor calls it. Outputs stay readable afterwards.
  void shutdown(bool discard_pending = false);

  void setCallbacks(LviSlamCallbacks callbacks);  // caller thread

  // Outputs (any thread).
  SlamState currentState() const;
  // The keyframe records in memory, in id order (stream mode: see OutputHistoryConfig).
  std::vector<KeyframeInfo> keyframes() const;
  // Every processed sweep (T_world_imu at its end), corrected with the current optimised
  // keyframes: a sweep's pose is re-expressed relative to the keyframe at or before it. Stream
  // mode (OutputHistoryConfig): only the sweeps in memory, the newest `recent_frames` final ones
  // and those not final yet; the others went to on_final_pose.
  std::vector<io::StampedPose> trajectory() const;
  // Keyframe clouds in world with the optimised poses, voxel-downsampled (voxel_size [m] > 0; 0:
  // no downsampling). InvalidArgument for a negative or non-finite size.
  Expected<std::vector<Eigen::Vector3f>> globalMap(double voxel_size) const;
  SlamCounters counters() const;
  const LviSlamConfig& config() const;

  // The keyframes (optimised poses, clouds in their IMU frames) and the detector's database, in
  // the map file of lvi/io/map_file.hpp (atomic write). Waits for nothing: what the back end has
  // processed so far is saved (call flush() first for everything).
  Status saveMap(const std::filesystem::path& path) const;
  // Loads a saved map (before the first input, caller thread): its keyframes become fixed poses
  // of the graph, its database the detector's (the detector's name must match). New keyframes are
  // queried against it; the first verified match places the run in the saved map's frame
  // (SlamState::relocalised). Without a detector the keyframes are loaded (map, outputs) but the
  // run cannot relocalise. FailedPrecondition after input was added; the file's errors as read.
  Status loadMap(const std::filesystem::path& path);

 private:
  struct Impl;
  explicit LviSlam(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace lvi
