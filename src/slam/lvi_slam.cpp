// The LviSlam facade: reorder buffer → LioOdometry (caller thread) → keyframes → pose graph and
// loop closure (worker thread or inline). Threading and locks: docs/facade.md.
#include "lvi/lvi_slam.hpp"

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <exception>
#include <iterator>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <utility>

#include "lvi/io/map_file.hpp"
#include "lvi/lidar/preprocess.hpp"
#include "lvi/slam/imu_state_propagator.hpp"
#include "lvi/slam/keyframe_cloud.hpp"
#include "lvi/slam/keyframe_selector.hpp"
#include "lvi/slam/odometry_information.hpp"
#include "lvi/slam/reorder_buffer.hpp"

#if LVI_SLAM_HAS_LOOP_VERIFIER && defined(LVI_SLAM_LINK_LOOP)
#define LVI_SLAM_VERIFY 1
#else
#define LVI_SLAM_VERIFY 0
#endif

namespace lvi {

namespace {

std::string num(double v) { return std::to_string(v); }
bool finitePositive(double v) { return std::isfinite(v) && v > 0.0; }

}  // namespace

const char* toString(Health health) {
  switch (health) {
    case Health::kInitialising: return "initialising";
    case Health::kOk: return "ok";
    case Health::kDegraded: return "degraded";
    case Health::kLost: return "lost";
  }
  return "unknown";
}

// ---------------------------------------------------------------- configuration

Status KeyframeSelectionConfig::validate() const {
  if (!finitePositive(distance))
    return Status::InvalidArgument("KeyframeSelectionConfig: distance must be > 0 m, got " + num(distance));
  if (!finitePositive(angle))
    return Status::InvalidArgument("KeyframeSelectionConfig: angle must be > 0 rad, got " + num(angle));
  if (!finitePositive(max_interval))
    return Status::InvalidArgument("KeyframeSelectionConfig: max_interval must be > 0 s, got " +
                                   num(max_interval));
  if (!(std::isfinite(cloud_voxel) && cloud_voxel >= 0.0))
    return Status::InvalidArgument("KeyframeSelectionConfig: cloud_voxel must be >= 0 m, got " +
                                   num(cloud_voxel));
  // max_clouds_in_memory: any value (0: no bound).
  return Status::Ok();
}

Status SyncConfig::validate() const {
  if (!(std::isfinite(reorder_window) && reorder_window >= 0.0))
    return Status::InvalidArgument("SyncConfig: reorder_window must be >= 0 s, got " + num(reorder_window));
  if (!std::isfinite(imu_time_offset) || !std::isfinite(lidar_time_offset) ||
      !std::isfinite(camera_time_offset))
    return Status::InvalidArgument("SyncConfig: time offsets must be finite");
  if (!finitePositive(max_future_jump))
    return Status::InvalidArgument("SyncConfig: max_future_jump must be > 0 s, got " + num(max_future_jump));
  return Status::Ok();
}

Status HealthConfig::validate() const {
  if (!finitePositive(degraded_after))
    return Status::InvalidArgument("HealthConfig: degraded_after must be > 0 s, got " + num(degraded_after));
  if (!(finitePositive(lost_after) && lost_after >= degraded_after))
    return Status::InvalidArgument("HealthConfig: lost_after must be >= degraded_after, got " +
                                   num(lost_after));
  return Status::Ok();
}

Status DivergenceConfig::validate() const {
  if (!finitePositive(max_nees))
    return Status::InvalidArgument("DivergenceConfig: max_nees must be > 0, got " + num(max_nees));
  if (!(std::isfinite(min_match_ratio) && min_match_ratio >= 0.0 && min_match_ratio < 1.0))
    return Status::InvalidArgument("DivergenceConfig: min_match_ratio must be in [0, 1), got " + num(min_match_ratio));
  if (consecutive_sweeps == 0 || sustained_sweeps == 0)
    return Status::InvalidArgument("DivergenceConfig: consecutive_sweeps and sustained_sweeps must be >= 1");
  if (!(std::isfinite(sustained_match_ratio) && sustained_match_ratio >= 0.0 && sustained_match_ratio <= 1.0))
    return Status::InvalidArgument("DivergenceConfig: sustained_match_ratio must be in [0, 1], got " +
                                   num(sustained_match_ratio));
  if (!finitePositive(reinit_velocity_std))
    return Status::InvalidArgument("DivergenceConfig: reinit_velocity_std must be > 0 m/s, got " +
                                   num(reinit_velocity_std));
  return Status::Ok();
}

Status LoopClosureConfig::validate() const {
  LVI_RETURN_IF_ERROR(query.validate().withContext("LoopClosureConfig.query"));
#if LVI_SLAM_VERIFY
  LVI_RETURN_IF_ERROR(verification.validate().withContext("LoopClosureConfig.verification"));
  LVI_RETURN_IF_ERROR(consistency.validate().withContext("LoopClosureConfig.consistency"));
#endif
  if (!finitePositive(information_scale))
    return Status::InvalidArgument("LoopClosureConfig: information_scale must be > 0, got " +
                                   num(information_scale));
  return Status::Ok();
}

LviSlamConfig::LviSlamConfig() {
  // docs/backend.md: DCS with Φ = 10 keeps the graph within 0.1 m / 0.01 rad with 10 % false loops.
  backend.loop_kernel = backend::RobustKernel::kDcs;
  backend.loop_kernel_scale = 10.0;
}

// The front end's config with the facade's module switches applied.
static LioConfig effectiveLio(const LviSlamConfig& c) {
  LioConfig l = c.lio;
  l.lidar_update = c.enable_lidar_update;
  l.visual_update = c.enable_vision;
  return l;
}

Status LviSlamConfig::validate() const {
  LVI_RETURN_IF_ERROR(effectiveLio(*this).validate().withContext("LviSlamConfig.lio"));
  if (!enable_lidar_update && !enable_vision)
    return Status::InvalidArgument(
        "LviSlamConfig: enable_lidar_update and enable_vision are both off: nothing would update the "
        "state");
  if (!enable_lidar_update && lio.mode == OdometryMode::kLidarOnly)
    return Status::InvalidArgument("LviSlamConfig: kLidarOnly needs enable_lidar_update");
  LVI_RETURN_IF_ERROR(keyframes.validate().withContext("LviSlamConfig.keyframes"));
  LVI_RETURN_IF_ERROR(sync.validate().withContext("LviSlamConfig.sync"));
  LVI_RETURN_IF_ERROR(health.validate().withContext("LviSlamConfig.health"));
  LVI_RETURN_IF_ERROR(divergence.validate().withContext("LviSlamConfig.divergence"));
  LVI_RETURN_IF_ERROR(loop.validate().withContext("LviSlamConfig.loop"));
  LVI_RETURN_IF_ERROR(backend.validate().withContext("LviSlamConfig.backend"));
  if (!finitePositive(min_odometry_sigma_rot) || !finitePositive(min_odometry_sigma_pos))
    return Status::InvalidArgument("LviSlamConfig: min_odometry_sigma_rot/pos must be > 0");
  // max_graph_keyframes: any value (0: no bound).
  if (history.stream && enable_backend && max_graph_keyframes == 0)
    return Status::InvalidArgument(
        "LviSlamConfig: history.stream needs max_graph_keyframes > 0 with the back end on (keyframes "
        "become final when they leave the graph)");
  return Status::Ok();
}

// ---------------------------------------------------------------- implementation

struct LviSlam::Impl {
  using Matrix6d = Eigen::Matrix<double, 6, 6>;

  struct Job {
    KeyframeId id = 0;
    double stamp = 0.0;
    SE3d T_odom_imu;
    Matrix6d cov_se3 = Matrix6d::Zero();
    std::shared_ptr<const PointCloud> cloud;  // LiDAR frame, deskewed to the sweep's end
    std::shared_ptr<const slam::CompactCloud> stored;  // its positions, the form kept in memory
    bool chain_break = false;  // first keyframe after a front-end reset: weak odometry factor
  };
  struct KfRecord {
    KeyframeInfo info;
    std::shared_ptr<const slam::CompactCloud> cloud;  // LiDAR frame; null once evicted
  };
  struct FrameRecord {
    double stamp = 0.0;
    KeyframeId kf_id = 0;     // the keyframe at or before the frame (a key of kfs)
    SE3d T_kf_frame;          // odometry-relative pose
  };

  Impl(const LviSlamConfig& c, LioOdometry o, std::unique_ptr<loop::LoopDetector> d, LviSlamCallbacks cb)
      : config(c),
        odo(std::move(o)),
        buffer(c.sync.reorder_window),
        selector(slam::KeyframeThresholds{c.keyframes.distance, c.keyframes.angle, c.keyframes.max_interval}),
        detector(std::move(d)),
        callbacks(std::move(cb)) {
    slam::PropagatorNoise n;
    n.velocity_std = c.lio.init_velocity_std;
    n.gyro_bias_std = c.lio.init_gyro_bias_std;
    n.acc_bias_std = c.lio.init_acc_bias_std;
    n.gravity_std = c.lio.init_gravity_std;
    propagator.emplace(c.lio.imu, n);
  }

  // ---- shared
  const LviSlamConfig config;
  std::mutex log_mutex;
  void say(LogLevel level, const std::string& m) {
    if (config.log == nullptr) return;
    std::lock_guard<std::mutex> lock(log_mutex);
    config.log->write(level, m);
  }

  // Drops the oldest of this run's output clouds beyond keyframes.max_clouds_in_memory (out_mutex
  // held). Poses and trajectory records stay.
  void evictOutputCloudsLocked() {
    const std::size_t cap = config.keyframes.max_clouds_in_memory;
    while (cap > 0 && cloud_ids.size() > cap) {
      auto it = kfs.find(cloud_ids.front());
      cloud_ids.pop_front();
      if (it == kfs.end() || !it->second.cloud) continue;
      KfRecord& old = it->second;
      --counters.keyframe_clouds_in_memory;
      counters.keyframe_cloud_points_in_memory -= old.cloud->size();
      ++counters.keyframe_clouds_evicted;
      old.cloud.reset();
      old.info.cloud_in_memory = false;
    }
  }

  // ---- caller thread only
  LioOdometry odo;
  slam::ReorderBuffer buffer;
  slam::KeyframeSelector selector;
  std::optional<slam::ImuStatePropagator> propagator;
  std::deque<ImuSample> recent_imu;  // released samples since the last sweep's end (re-anchoring)
  std::optional<slam::PreviousPose> prev_sweep;
  bool any_input = false;
  bool shut = false;
  KeyframeId next_kf_id = 0;
  double last_released = -std::numeric_limits<double>::infinity();
  KeyframeId current_kf_id = 0;
  bool have_kf = false;
  SE3d T_odom_current_kf;
  Matrix6d last_cov_se3 = Matrix6d::Zero();
  // kLidarOnly velocity.
  std::optional<std::pair<double, SE3d>> prev_frame_pose;
  // Divergence detection and reset (DivergenceConfig).
  SE3d T_odom_front;              // the current front end's world → the facade's odom frame
  bool awaiting_segment = false;  // reset done, T_odom_front set at the new front end's first sweep
  bool chain_break = false;       // the next keyframe starts a new segment
  std::size_t bad_streak = 0, weak_streak = 0;
  std::size_t grace_left = 0;          // sweeps before the divergence test runs again
  std::size_t seen_imu_gaps = 0;       // the front end's imu_gaps at the last sweep
  bool imu_step_refused = false;       // the propagator refused a step since the last sweep
  std::deque<ImuSample> imu_history;  // released samples of the last init_window + 0.5 s

  // ---- worker-owned (the worker thread; the caller's in inline mode, or before any input)
  backend::PoseGraph graph;
  std::unique_ptr<loop::LoopDetector> detector;  // calls under det_mutex
  mutable std::mutex det_mutex;
#if LVI_SLAM_VERIFY
  std::optional<loop::LoopVerifier> verifier;
  // Loop consistency (config.loop.enable_consistency): this run's keyframes with their odometry
  // poses, the verified loops between them; loop index → its factor while in the graph.
  std::optional<loop::LoopConsistencyChecker> checker;
  std::map<std::size_t, backend::FactorId> consistent_factors;
#endif
  std::vector<KeyframeId> chain_break_ids;  // keyframes that start a new odometry segment
  std::optional<Job> last_job;
  std::map<KeyframeId, std::shared_ptr<const slam::CompactCloud>> graph_clouds;
  std::deque<KeyframeId> graph_cloud_order;  // this run's ids in graph_clouds, oldest first
  std::set<KeyframeId> loaded_ids;
  std::deque<KeyframeId> run_ids;   // this run's active keyframes in the graph, in order
  std::deque<KeyframeId> anchor_ids;  // frozen keyframes re-added (fixed) for a loop, oldest first
  bool have_loaded_map = false;
  bool relocalised = false;
  std::optional<backend::FactorId> gauge_prior;
  double max_loaded_stamp = 0.0;
  std::optional<double> detector_stamp_offset;

  // ---- worker queue
  std::mutex q_mutex;
  std::condition_variable q_cv, idle_cv;
  std::deque<Job> queue;
  bool busy = false;
  bool stop = false;
  bool discard = false;
  std::thread worker;

  // ---- callbacks (caller-thread ones read without a lock; worker ones copied under cb_mutex)
  std::mutex cb_mutex;
  LviSlamCallbacks callbacks;

  // ---- outputs (out_mutex)
  mutable std::mutex out_mutex;
  SlamState odom_state;  // pose/velocity in the odom frame; corrected at read
  SE3d T_world_odom;
  std::map<KeyframeId, KfRecord> kfs;  // loaded ids < this run's ids: id order = insertion order
  std::deque<KeyframeId> cloud_ids;    // this run's keyframes whose cloud is in memory, oldest first
  std::deque<FrameRecord> frames;
  // Stream mode (config.history): frames[0, frames_final) are final (streamed); final_kf_ids:
  // this run's streamed keyframes still in kfs, oldest first; last_final_kf: the newest streamed.
  std::size_t frames_final = 0;
  std::deque<KeyframeId> final_kf_ids;
  std::optional<KeyframeId> last_final_kf;
  SlamCounters counters;

  // Stream mode: marks this run's keyframes up to `up_to` (all: every one) and their sweeps final,
  // hands them to on_final_keyframe / on_final_pose (no lock held) and trims the history.
  void streamFinal(bool all, KeyframeId up_to) {
    std::vector<KeyframeInfo> infos;
    std::vector<io::StampedPose> poses;
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      for (auto it = last_final_kf ? kfs.upper_bound(*last_final_kf) : kfs.begin();
           it != kfs.end() && (all || it->first <= up_to); ++it) {
        if (it->second.info.loaded) continue;
        infos.push_back(it->second.info);
        infos.back().cloud_in_memory = it->second.cloud != nullptr;
        final_kf_ids.push_back(it->first);
        last_final_kf = it->first;
      }
      auto kf = kfs.end();
      for (; frames_final < frames.size() && (all || frames[frames_final].kf_id <= up_to); ++frames_final) {
        const FrameRecord& f = frames[frames_final];
        if (kf == kfs.end() || kf->first != f.kf_id) kf = kfs.find(f.kf_id);
        poses.push_back({f.stamp, kf->second.info.T_world_imu * f.T_kf_frame});
      }
      counters.keyframes_streamed += infos.size();
      counters.frames_streamed += poses.size();
      trimHistoryLocked();
    }
    for (const auto& k : infos) emit(&LviSlamCallbacks::on_final_keyframe, k);
    for (const auto& p : poses) emit(&LviSlamCallbacks::on_final_pose, p);
  }
  // Drops streamed records beyond the recent windows (out_mutex held). A keyframe record stays
  // while its cloud is in memory, a sweep in memory refers to it, or it is the newest.
  void trimHistoryLocked() {
    while (frames_final > config.history.recent_frames) {
      frames.pop_front();
      --frames_final;
    }
    while (final_kf_ids.size() > config.history.recent_keyframes) {
      auto it = kfs.find(final_kf_ids.front());
      if (it != kfs.end()) {
        if (it->second.cloud || std::next(it) == kfs.end()) break;
        if (!frames.empty() && frames.front().kf_id <= it->first) break;
        kfs.erase(it);
      }
      final_kf_ids.pop_front();
    }
    counters.frames_in_memory = frames.size();
    counters.keyframe_records_in_memory = kfs.size();
  }

  // ================================================================ input (caller thread)

  Status push(slam::Measurement m, SensorCounters SlamCounters::*which, const char* what) {
    if (buffer.hasNewest() && m.key > buffer.newest() + config.sync.max_future_jump) {
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        ++(counters.*which).invalid;
      }
      return Status::InvalidArgument(std::string("LviSlam: ") + what + " at " + num(m.key) +
                                     " s is more than max_future_jump after the newest input " +
                                     num(buffer.newest()) + " s (clock jump?)");
    }
    const double key = m.key;
    if (buffer.push(std::move(m)) == slam::ReorderBuffer::PushResult::kLate) {
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        ++(counters.*which).late;
      }
      return Status::OutOfRange(std::string("LviSlam: ") + what + " at " + num(key) +
                                " s is older than the release horizon " + num(buffer.horizon()) +
                                " s (reorder_window " + num(config.sync.reorder_window) + " s): dropped");
    }
    any_input = true;
    drain();
    return Status::Ok();
  }

  void drain() {
    slam::Measurement m;
    while (buffer.popReady(&m)) {
      last_released = std::max(last_released, m.key);
      switch (m.kind) {
        case slam::SensorKind::kImu: processImu(m.imu); break;
        case slam::SensorKind::kLidar: processLidar(m.cloud); break;
        case slam::SensorKind::kCamera: processImage(m.image); break;
      }
    }
  }

  void processImu(const ImuSample& s) {
    if (config.lio.mode == OdometryMode::kLidarOnly) {
      std::lock_guard<std::mutex> lock(out_mutex);
      ++counters.imu.disabled;
      return;
    }
    const Status st = odo.addImu(s);
    if (!st.ok()) {
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        ++counters.imu.rejected;
      }
      say(LogLevel::kWarning, st.toString());
      return;
    }
    recent_imu.push_back(s);
    imu_history.push_back(s);
    while (!imu_history.empty() && imu_history.front().stamp < s.stamp - config.lio.init_window - 0.5)
      imu_history.pop_front();
    if (recent_imu.size() > 4096) recent_imu.pop_front();  // bounded during a LiDAR blackout
    if (!propagator->addImu(s)) {
      imu_step_refused = true;
      say(LogLevel::kWarning, "LviSlam: IMU propagation refused a step at " + num(s.stamp) + " s");
    }
    SlamState st_out;
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      ++counters.imu.processed;
      if (odo.initialized() && propagator->anchored()) {
        odom_state.stamp = propagator->time();
        fillFromNav(propagator->state(), &odom_state);
        odom_state.pose_covariance = propagator->poseCovariance();
      } else {
        odom_state.stamp = s.stamp;
      }
      odom_state.health = healthAt(s.stamp);
      st_out = correctedLocked();
    }
    if (callbacks.on_state) callbacks.on_state(st_out);
  }

  static void fillFromNav(const imu::NavState& x, SlamState* out) {
    out->T_world_imu = SE3d(x.get<imu::tag::R_world_imu>(), x.get<imu::tag::p_world_imu>());
    out->v_world = x.get<imu::tag::v_world_imu>();
    out->bias_gyro = x.get<imu::tag::bias_gyro>();
    out->bias_acc = x.get<imu::tag::bias_acc>();
  }

  // Health at time t (out_mutex held).
  Health healthAt(double t) const {
    if (resetting) return Health::kLost;
    if (!odo.initialized()) return Health::kInitialising;
    if (!odom_state.T_world_imu.isFinite() || !odom_state.v_world.allFinite()) return Health::kLost;
    const double gap = t - odom_state.last_lidar_update;
    if (gap > config.health.lost_after) return Health::kLost;
    if (gap > config.health.degraded_after) return Health::kDegraded;
    return Health::kOk;
  }

  // The odom-frame state with the correction applied (out_mutex held).
  SlamState correctedLocked() const {
    SlamState s = odom_state;
    s.T_world_odom = T_world_odom;
    s.T_world_imu = T_world_odom * odom_state.T_world_imu;
    s.v_world = T_world_odom.so3() * odom_state.v_world;
    s.relocalised = relocalisedFlag;
    return s;
  }
  bool relocalisedFlag = false;  // out_mutex
  bool resetting = false;        // out_mutex: diverged, the new front end has not updated yet

  // The front end's state in the facade's odom frame (T_odom_front: yaw and translation).
  imu::NavState toOdom(const imu::NavState& x) const {
    imu::NavState y = x;
    y.get<imu::tag::R_world_imu>() = T_odom_front.so3() * x.get<imu::tag::R_world_imu>();
    y.get<imu::tag::p_world_imu>() = T_odom_front * x.get<imu::tag::p_world_imu>();
    y.get<imu::tag::v_world_imu>() = T_odom_front.so3() * x.get<imu::tag::v_world_imu>();
    return y;
  }
  // A pose covariance over [δθ (body); δp (front-end world)] in the odom frame.
  Matrix6d toOdomCov(const Matrix6d& P) const {
    Matrix6d J = Matrix6d::Identity();
    J.block<3, 3>(3, 3) = T_odom_front.rotationMatrix();
    return J * P * J.transpose();
  }

  // Divergence: a new front end (re-initialised from the buffered IMU at the next sweep).
  void resetFrontEnd() {
    LioConfig lc = config.lio;
    lc.init_velocity_std = std::max(lc.init_velocity_std, config.divergence.reinit_velocity_std);
    auto o = LioOdometry::create(lc);
    if (!o) {
      say(LogLevel::kError, "LviSlam: divergence reset failed: " + o.status().toString());
      return;
    }
    odo = std::move(*o);
    for (const auto& s : imu_history) (void)odo.addImu(s);
    awaiting_segment = true;
    chain_break = true;
    bad_streak = 0;
    weak_streak = 0;
    seen_imu_gaps = 0;
    prev_sweep.reset();
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      ++counters.divergences;
      resetting = true;
      odom_state.health = Health::kLost;
    }
    say(LogLevel::kWarning, "LviSlam: divergence detected: front end reset");
  }

  // The IMU-rate state restarts from the filter's state at time t; the samples released after t
  // are replayed (the last one at or before t is the held measurement).
  void reanchor(double t, const Matrix6d& pose_cov) {
    propagator->reset(t, toOdom(odo.navState()), pose_cov);
    while (recent_imu.size() > 1 && recent_imu[1].stamp <= t) recent_imu.pop_front();
    for (const auto& s : recent_imu) (void)propagator->addImu(s);
    while (recent_imu.size() > 1) recent_imu.pop_front();  // keep the held sample
  }

  void processLidar(const PointCloud& sweep) {
    // The IMU prediction (odom frame) for the divergence test.
    const bool test_div = config.divergence.enabled && config.lio.mode == OdometryMode::kLio &&
                          odo.initialized() && propagator->anchored() && !awaiting_segment;
    SE3d T_pred;
    Matrix6d P_pred = Matrix6d::Zero();
    if (test_div) {
      T_pred = propagator->pose();
      P_pred = propagator->poseCovariance();
    }
    auto frame = odo.addLidar(sweep);
    if (frame) {
      if (awaiting_segment) {
        // Join the new front end's frame to the odom frame at the IMU-propagated pose (yaw only:
        // both frames are gravity-aligned).
        const SE3d T_cont = propagator->anchored() ? propagator->pose() : odom_state.T_world_imu;
        auto yawOf = [](const SO3d& R) {
          const Eigen::Matrix3d M = R.matrix();
          return std::atan2(M(1, 0), M(0, 0));
        };
        const SO3d Rz = SO3d::exp(Eigen::Vector3d(0.0, 0.0, yawOf(T_cont.so3()) - yawOf(frame->T_world_imu.so3())));
        T_odom_front = SE3d(Rz, T_cont.translation() - (Rz * frame->T_world_imu.translation()));
        awaiting_segment = false;
      }
      frame->T_world_imu = T_odom_front * frame->T_world_imu;
      frame->pose_covariance = toOdomCov(frame->pose_covariance);
    }
    if (!frame) {
      SlamState st_out;
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        ++counters.lidar.rejected;
        odom_state.health = healthAt(std::max(odom_state.stamp, last_released));
        st_out = correctedLocked();
      }
      say(LogLevel::kWarning, frame.status().toString());
      if (callbacks.on_state) callbacks.on_state(st_out);
      return;
    }
    const double t_end = frame->stamp_end;
    const bool finite = frame->T_world_imu.isFinite() && frame->pose_covariance.allFinite();
    // Divergence statistics.
    double nees = 0.0, match_ratio = 1.0;
    bool diverged = false;
    // Grace after an initialisation, a reset or an IMU gap.
    if (frame->initialising || odo.counters().imu_gaps != seen_imu_gaps || imu_step_refused)
      grace_left = config.divergence.grace_sweeps;
    seen_imu_gaps = odo.counters().imu_gaps;
    imu_step_refused = false;
    const bool in_grace = grace_left > 0;
    if (grace_left > 0) --grace_left;
    if (test_div && !in_grace) {
      if (frame->updated && finite) {
        Eigen::Matrix<double, 6, 1> d;
        d.head<3>() = (T_pred.so3().inverse() * frame->T_world_imu.so3()).log();
        d.tail<3>() = frame->T_world_imu.translation() - T_pred.translation();
        const Matrix6d P = P_pred + Matrix6d::Identity() * 1e-9;
        nees = d.dot(P.ldlt().solve(d));
        if (!std::isfinite(nees)) nees = std::numeric_limits<double>::max();
      }
      if (frame->association.points > 0)
        match_ratio = static_cast<double>(frame->association.matched) / static_cast<double>(frame->association.points);
      const bool bad = !finite || nees > config.divergence.max_nees ||
                       (frame->association.points > 0 && match_ratio < config.divergence.min_match_ratio);
      bad_streak = bad ? bad_streak + 1 : 0;
      weak_streak = (frame->association.points > 0 && match_ratio < config.divergence.sustained_match_ratio)
                        ? weak_streak + 1
                        : 0;
      diverged = bad_streak >= config.divergence.consecutive_sweeps ||
                 weak_streak >= config.divergence.sustained_sweeps;
    }
    // IMU-rate state: re-anchor at the sweep's end, replay the samples released after it.
    if (config.lio.mode == OdometryMode::kLio) reanchor(t_end, frame->pose_covariance);
    const Matrix6d cov_se3 = slam::toSe3Covariance(frame->pose_covariance, frame->T_world_imu);
    if ((frame->updated || frame->initialising) && cov_se3.allFinite() && !cov_se3.isZero(0.0))
      last_cov_se3 = cov_se3;

    // Keyframe?
    bool is_kf = false;
    Job job;
    if (finite && selector.accept(t_end, frame->T_world_imu)) {
      is_kf = true;
      job.id = next_kf_id++;
      job.stamp = t_end;
      job.T_odom_imu = frame->T_world_imu;
      job.cov_se3 = last_cov_se3;
      auto cloud = std::make_shared<PointCloud>();
      slam::makeKeyframeCloud(sweep, config.lio.preprocess, config.keyframes.cloud_voxel,
                              config.lio.T_imu_lidar, t_end, frame->T_world_imu, prev_sweep, cloud.get(),
                              config.keyframes.deskew_with_imu ? odo.lastSweepMotion() : nullptr);
      job.stored = slam::compactCloud(*cloud);
      job.cloud = std::move(cloud);
      job.chain_break = chain_break;
      chain_break = false;
    }
    if (finite) prev_sweep = slam::PreviousPose{t_end, frame->T_world_imu};

    FrameInfo info;
    KeyframeInfo kf_info;
    SlamState st_out;
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      ++counters.lidar.processed;
      info.index = counters.sweeps++;
      if (frame->updated || frame->initialising) {
        ++counters.sweeps_updated;
        odom_state.last_lidar_update = t_end;
      }
      if (frame->updated) resetting = false;
      if (is_kf) {
        KfRecord rec;
        rec.info.id = job.id;
        rec.info.stamp = job.stamp;
        rec.info.T_odom_imu = job.T_odom_imu;
        rec.info.T_world_imu = T_world_odom * job.T_odom_imu;
        rec.cloud = job.stored;
        rec.info.cloud_in_memory = true;
        if (rec.cloud) {
          ++counters.keyframe_clouds_in_memory;
          counters.keyframe_cloud_points_in_memory += rec.cloud->size();
          cloud_ids.push_back(job.id);
        }
        current_kf_id = job.id;
        kfs[job.id] = rec;
        kf_info = rec.info;
        evictOutputCloudsLocked();
        have_kf = true;
        T_odom_current_kf = job.T_odom_imu;
        ++counters.keyframes;
      }
      if (finite && have_kf) frames.push_back({t_end, current_kf_id, T_odom_current_kf.inverse() * frame->T_world_imu});
      counters.frames_in_memory = frames.size();
      counters.keyframe_records_in_memory = kfs.size();
      // The state at the sweep (kLio: the propagator has replayed later samples, keep its time).
      if (config.lio.mode == OdometryMode::kLio) {
        odom_state.stamp = propagator->time();
        fillFromNav(propagator->state(), &odom_state);
        odom_state.pose_covariance = propagator->poseCovariance();
      } else {
        odom_state.stamp = t_end;
        odom_state.T_world_imu = frame->T_world_imu;
        odom_state.pose_covariance = frame->pose_covariance;
        if (prev_frame_pose && t_end - prev_frame_pose->first > 1e-6)
          odom_state.v_world = (frame->T_world_imu.translation() - prev_frame_pose->second.translation()) /
                               (t_end - prev_frame_pose->first);
        prev_frame_pose = std::make_pair(t_end, frame->T_world_imu);
      }
      if (!finite) odom_state.T_world_imu = frame->T_world_imu;  // health reports kLost
      odom_state.health = healthAt(std::max(odom_state.stamp, t_end));
      info.stamp = t_end;
      info.T_odom_imu = frame->T_world_imu;
      info.T_world_imu = T_world_odom * frame->T_world_imu;
      info.pose_covariance = frame->pose_covariance;
      info.updated = frame->updated;
      info.keyframe = is_kf;
      info.keyframe_id = job.id;
      info.innovation_nees = nees;
      info.match_ratio = match_ratio;
      info.diverged = diverged;
      st_out = correctedLocked();
    }
    if (callbacks.on_frame) callbacks.on_frame(info);
    if (callbacks.on_state) callbacks.on_state(st_out);
    if (is_kf) {
      if (callbacks.on_keyframe) callbacks.on_keyframe(kf_info);
      if (config.enable_backend) submit(std::move(job));
    }
    // Without the back end every record is final at once (stream mode).
    if (config.history.stream && !config.enable_backend && have_kf) streamFinal(false, current_kf_id);
    if (diverged) resetFrontEnd();
  }

  void processImage(const GrayImage& image) {
    if (!config.enable_vision) {
      std::lock_guard<std::mutex> lock(out_mutex);
      ++counters.image.disabled;
      return;
    }
    // The front end's photometric update (LioConfig::visual_update, set from enable_vision).
    auto vf = odo.addImage(image);
    if (!vf) {
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        ++counters.image.rejected;
      }
      say(LogLevel::kWarning, vf.status().toString());
      return;
    }
    const bool moved = config.lio.mode == OdometryMode::kLio && odo.initialized();
    if (moved) reanchor(odo.time(), propagator->poseCovariance());
    SlamState st_out;
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      ++counters.image.processed;
      if (vf->updated) ++counters.images_updated;
      if (vf->updated) odom_state.last_lidar_update = std::max(odom_state.last_lidar_update, vf->stamp);
      if (moved) {
        odom_state.stamp = propagator->time();
        fillFromNav(propagator->state(), &odom_state);
        odom_state.pose_covariance = propagator->poseCovariance();
      }
      odom_state.health = healthAt(std::max(odom_state.stamp, last_released));
      st_out = correctedLocked();
    }
    if (callbacks.on_state) callbacks.on_state(st_out);
  }

  // ================================================================ back end

  void submit(Job job) {
    if (!config.threaded) {
      processJobSafe(job);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(q_mutex);
      queue.push_back(std::move(job));
      std::lock_guard<std::mutex> lock2(out_mutex);
      counters.worker_queue_max = std::max(counters.worker_queue_max, queue.size());
    }
    q_cv.notify_one();
  }

  void workerLoop() {
    for (;;) {
      Job job;
      {
        std::unique_lock<std::mutex> lock(q_mutex);
        q_cv.wait(lock, [this] { return stop || !queue.empty(); });
        if (stop && (discard || queue.empty())) {
          queue.clear();
          busy = false;
          idle_cv.notify_all();
          return;
        }
        job = std::move(queue.front());
        queue.pop_front();
        busy = true;
      }
      processJobSafe(job);
      {
        std::lock_guard<std::mutex> lock(q_mutex);
        busy = false;
      }
      idle_cv.notify_all();
    }
  }

  void waitIdle() {
    if (!config.threaded || !worker.joinable()) return;
    std::unique_lock<std::mutex> lock(q_mutex);
    idle_cv.wait(lock, [this] { return (queue.empty() && !busy) || stop; });
  }

  void processJobSafe(const Job& job) {
    try {
      const Status st = processJob(job);
      if (!st.ok()) {
        {
          std::lock_guard<std::mutex> lock(out_mutex);
          ++counters.backend_failures;
        }
        say(LogLevel::kWarning, "LviSlam back end: " + st.toString());
      }
    } catch (const std::exception& e) {
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        ++counters.backend_failures;
      }
      say(LogLevel::kError, std::string("LviSlam back end: exception: ") + e.what());
    } catch (...) {
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        ++counters.backend_failures;
      }
      say(LogLevel::kError, "LviSlam back end: unknown exception");
    }
  }

  template <typename Event>
  void emit(std::function<void(const Event&)> LviSlamCallbacks::*member, const Event& ev) {
    std::function<void(const Event&)> f;
    {
      std::lock_guard<std::mutex> lock(cb_mutex);
      f = callbacks.*member;
    }
    if (f) f(ev);
  }

  Status processJob(const Job& job) {
    // ---- the pose and its odometry factor
    if (!last_job) {
      if (have_loaded_map && !relocalised) {
        // Not yet placed in the saved map: this run's chain is held by a prior on its first pose.
        LVI_RETURN_IF_ERROR(graph.addPose(job.id, job.T_odom_imu));
        auto prior = graph.addPosePrior(job.id, job.T_odom_imu, Matrix6d::Identity() * 1e6);
        if (!prior) return prior.status();
        gauge_prior = *prior;
      } else {
        LVI_RETURN_IF_ERROR(graph.addPose(job.id, T_world_odom_worker * job.T_odom_imu));
      }
    } else {
      auto prev = graph.pose(last_job->id);
      if (!prev) return prev.status();
      const SE3d T_i_j = last_job->T_odom_imu.inverse() * job.T_odom_imu;
      LVI_RETURN_IF_ERROR(graph.addPose(job.id, *prev * T_i_j));
      // After a front-end reset the step is a guess (σ ~ 100 m, 1 rad): a loop can re-place it.
      const Matrix6d info =
          job.chain_break
              ? Matrix6d((Eigen::Matrix<double, 6, 1>() << 1.0, 1.0, 1.0, 1e-4, 1e-4, 1e-4).finished().asDiagonal())
              : slam::odometryInformation(last_job->cov_se3, job.cov_se3, config.min_odometry_sigma_rot,
                                          config.min_odometry_sigma_pos);
      auto f = graph.addOdometry(last_job->id, job.id, T_i_j, info);
      if (!f) return f.status();
    }
    if (job.chain_break) chain_break_ids.push_back(job.id);
#if LVI_SLAM_VERIFY
    if (useConsistency()) {
      if (!checker) {
        auto ch = loop::LoopConsistencyChecker::create(config.loop.consistency);
        if (!ch) return ch.status();
        checker.emplace(std::move(*ch));
      }
      // The front end's (odometry) pose, not the loop-corrected one.
      LVI_RETURN_IF_ERROR(checker->addKeyframe(job.id, job.T_odom_imu * config.lio.T_imu_lidar));
    }
#endif
    last_job = job;
    last_job->cloud.reset();  // only the pose and covariance are needed later
    last_job->stored.reset();
    run_ids.push_back(job.id);
    LVI_RETURN_IF_ERROR(boundGraph());
    if (job.stored) {
      graph_clouds[job.id] = job.stored;
      graph_cloud_order.push_back(job.id);
      const std::size_t cap = config.keyframes.max_clouds_in_memory;
      while (cap > 0 && graph_cloud_order.size() > cap) {
        graph_clouds.erase(graph_cloud_order.front());
        graph_cloud_order.pop_front();
      }
    }

    // ---- loop closure
    bool optimise = false;
    if (config.enable_loop_closure && detector) {
      if (!detector_stamp_offset) {
        // Loaded keyframes carry another session's stamps: shift this run's past them so that the
        // detector's time-based recency exclusion does not hide the saved map.
        double off = 0.0;
        if (have_loaded_map)
          off = std::max(0.0, max_loaded_stamp + config.loop.query.exclude_recent_seconds + 1.0 - job.stamp);
        detector_stamp_offset = off;
      }
      auto T_world_q = graph.pose(job.id);
      loop::LoopKeyframe q;
      q.id = job.id;
      q.stamp = job.stamp + *detector_stamp_offset;
      q.T_world_lidar = *T_world_q * config.lio.T_imu_lidar;
      q.cloud = job.cloud.get();
      Expected<std::vector<loop::LoopCandidate>> cands = std::vector<loop::LoopCandidate>{};
      {
        std::lock_guard<std::mutex> lock(det_mutex);
        cands = detector->query(q, config.loop.query);
      }
      if (!cands) {
        say(LogLevel::kWarning, "LviSlam loop query: " + cands.status().toString());
      } else {
        for (const auto& c : *cands) {
          const bool loaded = loaded_ids.count(c.match_id) > 0;
          if (!loaded && (c.match_id >= job.id || job.id - c.match_id < config.loop.min_keyframe_gap)) continue;
          auto mc = graph_clouds.find(c.match_id);
          // A frozen keyframe of this run (max_graph_keyframes): re-added as an anchor if accepted.
          const bool frozen = !loaded && !graph.hasPose(c.match_id) && isRunKeyframe(c.match_id);
          // (A frozen keyframe's record can be gone in stream mode while the worker still holds
          // its cloud, threaded: it cannot be re-anchored either.)
          if ((mc == graph_clouds.end() || (frozen && !hasRecord(c.match_id))) && (graph.hasPose(c.match_id) || frozen)) {
            std::lock_guard<std::mutex> lock(out_mutex);
            ++counters.loops_skipped_evicted;  // its cloud was dropped (max_clouds_in_memory)
            continue;
          }
          if (mc == graph_clouds.end() || (!graph.hasPose(c.match_id) && !frozen)) continue;
          {
            std::lock_guard<std::mutex> lock(out_mutex);
            ++counters.loops_proposed;
          }
          LoopEvent ev;
          ev.query_id = job.id;
          ev.match_id = c.match_id;
          ev.score = c.score;
          bool accepted = false;
#if LVI_SLAM_VERIFY
          if (!verifier) {
            auto v = loop::LoopVerifier::create(config.loop.verification);
            if (!v) return v.status();
            verifier.emplace(std::move(*v));
          }
          auto lc = verifier->verify(*job.cloud, slam::expandCloud(*mc->second, 0.0), c);
          if (!lc) {
            ev.reason = lc.status().toString();
          } else {
            ev.reason = lc->reason;
            ev.fitness = lc->fitness;
            ev.inlier_ratio = lc->inlier_ratio;
            const SE3d& A = config.lio.T_imu_lidar;
            ev.T_match_query_imu = A * lc->T_match_query * A.inverse();
            accepted = lc->accepted && ev.T_match_query_imu.isFinite() && lc->information.allFinite();
            // Loop consistency: only loops of the largest consistent set reach the graph (between
            // this run's keyframes of one odometry segment; loaded keyframes are not checked).
            std::optional<std::size_t> loop_index;
            if (accepted && useConsistency() && !loaded && sameSegment(c.match_id, job.id)) {
              auto idx = checker->addLoop({job.id, c.match_id, lc->T_match_query});
              if (!idx) return idx.status();
              const std::vector<std::size_t> keep = checker->solve();
              const auto kept = [&keep](std::size_t i) { return std::binary_search(keep.begin(), keep.end(), i); };
              std::size_t retracted = 0;
              for (auto it = consistent_factors.begin(); it != consistent_factors.end();) {
                const bool alive = graph.factorType(it->second).ok();  // gone with a frozen pose
                if (alive && kept(it->first)) {
                  ++it;
                  continue;
                }
                if (alive) {
                  LVI_RETURN_IF_ERROR(graph.removeFactor(it->second));
                  ++retracted;
                  optimise = true;
                }
                it = consistent_factors.erase(it);
              }
              if (kept(*idx)) {
                loop_index = *idx;
              } else {
                accepted = false;
                const loop::ConsistencyError oe = checker->odometryError(*idx);
                ev.reason = std::string("inconsistent: ") +
                            (checker->passesOdometry(*idx) ? "not in the largest consistent set of loops"
                                                           : "odometry test failed") +
                            " (odometry error " + num(oe.translation) + " m / " + num(oe.rotation) + " rad)";
              }
              std::lock_guard<std::mutex> lock(out_mutex);
              counters.loops_retracted += retracted;
              if (!loop_index) ++counters.loops_inconsistent;
            }
            if (accepted) {
              // Right perturbation: δ_imu = Ad_A δ_lidar → Λ_imu = Ad_A⁻ᵀ Λ Ad_A⁻¹.
              const Matrix6d AdInv = A.inverse().adjoint();
              Matrix6d info = AdInv.transpose() * lc->information * AdInv * config.loop.information_scale;
              info = 0.5 * (info + info.transpose());
              if (loaded && !relocalised) {
                // Relocalisation: move this run's chain into the saved map's frame.
                auto T_w_match = graph.pose(c.match_id);
                auto T_w_query = graph.pose(job.id);
                if (!T_w_match || !T_w_query) return Status::Internal("LviSlam: relocalisation lost a pose");
                const SE3d T_fix = (*T_w_match * ev.T_match_query_imu) * T_w_query->inverse();
                for (KeyframeId id : run_ids) {
                  auto p = graph.pose(id);
                  if (p) LVI_RETURN_IF_ERROR(graph.setPose(id, T_fix * *p));
                }
                if (gauge_prior) {
                  LVI_RETURN_IF_ERROR(graph.removeFactor(*gauge_prior));
                  gauge_prior.reset();
                }
                relocalised = true;
                ev.relocalisation = true;
                std::lock_guard<std::mutex> lock(out_mutex);
                ++counters.relocalisations;
                relocalisedFlag = true;
              }
              if (frozen) LVI_RETURN_IF_ERROR(addAnchor(c.match_id));
              // A verified loop to the saved map (fixed, trusted) once relocalised: no robust
              // kernel (loop.trust_saved_map), so that it outweighs a drifting odometry chain.
              const bool trusted = loaded && relocalised && config.loop.trust_saved_map;
              auto f = trusted ? graph.addOdometry(c.match_id, job.id, ev.T_match_query_imu, info)
                               : graph.addLoop(c.match_id, job.id, ev.T_match_query_imu, info);
              if (!f) {
                accepted = false;
                ev.reason = f.status().toString();
              } else {
                optimise = true;
                if (loop_index) consistent_factors[*loop_index] = *f;
              }
            }
          }
#else
          ev.reason = "no loop verifier built (lvi::loop missing)";
#endif
          ev.accepted = accepted;
          {
            std::lock_guard<std::mutex> lock(out_mutex);
            if (accepted) ++counters.loops_accepted;
            else ++counters.loops_rejected;
          }
          emit(&LviSlamCallbacks::on_loop, ev);
        }
      }
      Status add_st;
      {
        std::lock_guard<std::mutex> lock(det_mutex);
        add_st = detector->addKeyframe(q);
      }
      if (!add_st.ok()) say(LogLevel::kWarning, "LviSlam loop database: " + add_st.toString());
    }

    // ---- optimisation (only a loop changes the optimum of an odometry chain)
    std::optional<BackendEvent> bev;
    if (optimise) {
      auto summary = graph.optimize(config.backend);
      BackendEvent e;
      if (!summary) {
        std::lock_guard<std::mutex> lock(out_mutex);
        ++counters.backend_failures;
        say(LogLevel::kWarning, "LviSlam back end: " + summary.status().toString());
      } else {
        e.usable = summary->usable;
        e.initial_cost = summary->initial_cost;
        e.final_cost = summary->final_cost;
        e.iterations = summary->iterations;
        e.time_s = summary->time_s;
      }
      e.keyframes = graph.numPoses();
      bev = e;
    }

    // ---- publish the optimised poses and the correction
    auto T_world_j = graph.pose(job.id);
    if (!T_world_j) return T_world_j.status();
    T_world_odom_worker = *T_world_j * job.T_odom_imu.inverse();
    std::map<backend::PoseId, SE3d> poses;
    if (optimise) poses = graph.poses();
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      if (optimise) {
        for (const auto& [id, T] : poses) {
          auto it = kfs.find(static_cast<KeyframeId>(id));
          if (it != kfs.end()) it->second.info.T_world_imu = T;
        }
        ++counters.backend_runs;
        if (bev && !bev->usable) ++counters.backend_failures;
        bev->run = counters.backend_runs;
        bev->loops = counters.loops_accepted;
      } else {
        auto it = kfs.find(job.id);
        if (it != kfs.end()) it->second.info.T_world_imu = *T_world_j;
      }
      T_world_odom = T_world_odom_worker;
      if (bev) bev->T_world_odom = T_world_odom;
      counters.graph_poses = graph.numPoses();
      counters.graph_factors = graph.numFactors();
    }
    if (bev) emit(&LviSlamCallbacks::on_backend, *bev);
    return Status::Ok();
  }
  SE3d T_world_odom_worker;  // the worker's copy of the correction

  bool useConsistency() const {
#if LVI_SLAM_VERIFY
    return config.loop.enable_consistency && config.enable_loop_closure && detector != nullptr;
#else
    return false;
#endif
  }
  // No front-end reset between keyframes a < b (their odometry path is continuous).
  bool sameSegment(KeyframeId a, KeyframeId b) const {
    if (a > b) std::swap(a, b);
    for (KeyframeId k : chain_break_ids)
      if (k > a && k <= b) return false;
    return true;
  }

  // ---- pose-graph bound (LviSlamConfig::max_graph_keyframes; worker)
  // This run's keyframe (its record may have been streamed out of memory: history.stream).
  bool isRunKeyframe(KeyframeId id) const {
    if (loaded_ids.count(id) > 0) return false;
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      if (kfs.count(id) > 0) return true;
    }
    return last_job && id <= last_job->id;
  }
  bool hasRecord(KeyframeId id) const {
    std::lock_guard<std::mutex> lock(out_mutex);
    return kfs.count(id) > 0;
  }
  // Freezes the oldest active keyframes beyond the bound: out of the graph with their factors;
  // the new oldest is held fixed (gauge). Anchors beyond the bound are removed, oldest first.
  Status boundGraph() {
    const std::size_t cap = config.max_graph_keyframes;
    if (cap == 0) return Status::Ok();
    std::size_t frozen = 0;
    KeyframeId last_frozen = 0;
    while (run_ids.size() > cap) {
      const KeyframeId old = run_ids.front();
      last_frozen = old;
      run_ids.pop_front();
      LVI_RETURN_IF_ERROR(graph.removePose(old));
      if (gauge_prior && !graph.factorType(*gauge_prior).ok()) gauge_prior.reset();  // it was on `old`
      LVI_RETURN_IF_ERROR(graph.setFixed(run_ids.front(), true));
      ++frozen;
    }
    while (anchor_ids.size() > cap) {
      if (graph.hasPose(anchor_ids.front())) LVI_RETURN_IF_ERROR(graph.removePose(anchor_ids.front()));
      anchor_ids.pop_front();
    }
    if (frozen > 0) {
      {
        std::lock_guard<std::mutex> lock(out_mutex);
        counters.keyframes_frozen += frozen;
      }
      // A frozen keyframe's pose is final (an anchor is re-added fixed at it).
      if (config.history.stream) streamFinal(false, last_frozen);
    }
    return Status::Ok();
  }
  // A frozen keyframe back into the graph as a fixed pose at its last optimised estimate.
  Status addAnchor(KeyframeId id) {
    SE3d T;
    {
      std::lock_guard<std::mutex> lock(out_mutex);
      auto it = kfs.find(id);
      if (it == kfs.end()) return Status::NotFound("LviSlam: frozen keyframe " + std::to_string(id) + " has no record");
      T = it->second.info.T_world_imu;
      ++counters.loops_to_frozen;
    }
    LVI_RETURN_IF_ERROR(graph.addPose(id, T, /*fixed=*/true));
    anchor_ids.push_back(id);
    return boundGraph();
  }

  // ================================================================ lifecycle

  void shutdownNow(bool discard_pending) {
    if (shut) return;
    shut = true;
    if (worker.joinable()) {
      {
        std::lock_guard<std::mutex> lock(q_mutex);
        stop = true;
        discard = discard_pending;
      }
      q_cv.notify_all();
      worker.join();
    }
    // Nothing changes any more: the rest of the records are final.
    if (config.history.stream) streamFinal(true, 0);
  }
};

// ---------------------------------------------------------------- public API

LviSlam::LviSlam(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

LviSlam::~LviSlam() {
  if (impl_) impl_->shutdownNow(true);
}

Expected<std::unique_ptr<LviSlam>> LviSlam::create(const LviSlamConfig& config,
                                                   std::unique_ptr<loop::LoopDetector> detector,
                                                   LviSlamCallbacks callbacks) {
  LVI_RETURN_IF_ERROR(config.validate());
  LviSlamConfig effective = config;
  effective.lio = effectiveLio(config);
  auto odo = LioOdometry::create(effective.lio);
  if (!odo) return odo.status().withContext("LviSlam::create");
  auto impl = std::make_unique<Impl>(effective, std::move(*odo), std::move(detector), std::move(callbacks));
  if (config.enable_loop_closure && config.enable_backend && !impl->detector)
    impl->say(LogLevel::kInfo, "LviSlam: no loop detector given: loop closure does nothing");
  if (config.threaded && config.enable_backend) {
    try {
      Impl* p = impl.get();
      impl->worker = std::thread([p] { p->workerLoop(); });
    } catch (const std::exception& e) {
      return Status::Internal(std::string("LviSlam::create: cannot start the worker thread: ") + e.what());
    }
  }
  return std::unique_ptr<LviSlam>(new LviSlam(std::move(impl)));
}

namespace {
Status shutDownError() { return Status::FailedPrecondition("LviSlam: shut down: no more input is accepted"); }
}  // namespace

Status LviSlam::addImu(const ImuSample& sample) {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.out_mutex);
    ++m.counters.imu.received;
  }
  if (m.shut) return shutDownError();
  if (!sample.isFinite()) {
    std::lock_guard<std::mutex> lock(m.out_mutex);
    ++m.counters.imu.invalid;
    return Status::InvalidArgument("LviSlam::addImu: non-finite sample (stamp " + num(sample.stamp) + " s)");
  }
  slam::Measurement meas;
  ImuSample s = sample;
  s.stamp += m.config.sync.imu_time_offset;
  meas.key = s.stamp;
  meas.kind = slam::SensorKind::kImu;
  meas.imu = s;
  return m.push(std::move(meas), &SlamCounters::imu, "IMU sample");
}

Status LviSlam::addLidar(const PointCloud& sweep) {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.out_mutex);
    ++m.counters.lidar.received;
  }
  if (m.shut) return shutDownError();
  if (!std::isfinite(sweep.stamp) || sweep.empty()) {
    std::lock_guard<std::mutex> lock(m.out_mutex);
    ++m.counters.lidar.invalid;
    return Status::InvalidArgument(sweep.empty() ? "LviSlam::addLidar: empty sweep"
                                                 : "LviSlam::addLidar: the sweep's stamp is not finite");
  }
  // Key: the sweep's end (finite point times, clipped to what preprocessing keeps).
  const auto& pre = m.config.lio.preprocess;
  double t_max = 0.0;
  if (pre.time_mode == PointTimeMode::kKeep || pre.time_mode == PointTimeMode::kAuto) {
    for (const auto& pt : sweep)
      if (std::isfinite(pt.time) && pt.time > t_max) t_max = pt.time;
  }
  if (pre.time_mode != PointTimeMode::kKeep && t_max <= 0.0) t_max = pre.scan_period;
  t_max = std::min(t_max, pre.max_time_offset);
  slam::Measurement meas;
  PointCloud c = sweep;
  c.stamp += m.config.sync.lidar_time_offset;
  meas.key = c.stamp + t_max;
  meas.kind = slam::SensorKind::kLidar;
  meas.cloud = std::move(c);
  return m.push(std::move(meas), &SlamCounters::lidar, "LiDAR sweep (end)");
}

Status LviSlam::addImage(const GrayImage& image) {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.out_mutex);
    ++m.counters.image.received;
  }
  if (m.shut) return shutDownError();
  if (!std::isfinite(image.stamp) || image.empty() ||
      image.data.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height)) {
    std::lock_guard<std::mutex> lock(m.out_mutex);
    ++m.counters.image.invalid;
    return Status::InvalidArgument("LviSlam::addImage: empty image, size mismatch or non-finite stamp");
  }
  slam::Measurement meas;
  GrayImage g = image;
  g.stamp += m.config.sync.camera_time_offset;
  meas.key = g.stamp;
  meas.kind = slam::SensorKind::kCamera;
  meas.image = std::move(g);
  return m.push(std::move(meas), &SlamCounters::image, "image");
}

Status LviSlam::flush() {
  Impl& m = *impl_;
  if (m.shut) return shutDownError();
  m.buffer.releaseAll();
  m.drain();
  m.waitIdle();
  return Status::Ok();
}

void LviSlam::shutdown(bool discard_pending) { impl_->shutdownNow(discard_pending); }

void LviSlam::setCallbacks(LviSlamCallbacks callbacks) {
  std::lock_guard<std::mutex> lock(impl_->cb_mutex);
  impl_->callbacks = std::move(callbacks);
}

SlamState LviSlam::currentState() const {
  std::lock_guard<std::mutex> lock(impl_->out_mutex);
  return impl_->correctedLocked();
}

std::vector<KeyframeInfo> LviSlam::keyframes() const {
  std::lock_guard<std::mutex> lock(impl_->out_mutex);
  std::vector<KeyframeInfo> out;
  out.reserve(impl_->kfs.size());
  for (const auto& [id, k] : impl_->kfs) {
    out.push_back(k.info);
    out.back().cloud_in_memory = k.cloud != nullptr;
  }
  return out;
}

std::vector<io::StampedPose> LviSlam::trajectory() const {
  std::lock_guard<std::mutex> lock(impl_->out_mutex);
  std::vector<io::StampedPose> out;
  out.reserve(impl_->frames.size());
  auto kf = impl_->kfs.end();
  for (const auto& f : impl_->frames) {
    if (kf == impl_->kfs.end() || kf->first != f.kf_id) kf = impl_->kfs.find(f.kf_id);
    out.push_back({f.stamp, kf->second.info.T_world_imu * f.T_kf_frame});
  }
  return out;
}

Expected<std::vector<Eigen::Vector3f>> LviSlam::globalMap(double voxel_size) const {
  if (!(std::isfinite(voxel_size) && voxel_size >= 0.0))
    return Status::InvalidArgument("LviSlam::globalMap: voxel_size must be >= 0 m, got " + num(voxel_size));
  std::vector<std::pair<SE3d, std::shared_ptr<const slam::CompactCloud>>> items;
  {
    std::lock_guard<std::mutex> lock(impl_->out_mutex);
    for (const auto& [id, k] : impl_->kfs)
      if (k.cloud) items.emplace_back(k.info.T_world_imu * impl_->config.lio.T_imu_lidar, k.cloud);
  }
  PointCloud all;
  std::size_t n = 0;
  for (const auto& it : items) n += it.second->size();
  all.reserve(n);
  for (const auto& [T_world_lidar, cloud] : items) {
    const Eigen::Matrix3f R = T_world_lidar.rotationMatrix().cast<float>();
    const Eigen::Vector3f t = T_world_lidar.translation().cast<float>();
    for (const auto& p : *cloud) {
      LidarPoint q;
      q.p = R * p + t;
      all.push_back(q);
    }
  }
  PointCloud down;
  const PointCloud* src = &all;
  if (voxel_size > 0.0) {
    voxelDownsample(all, voxel_size, &down);
    src = &down;
  }
  std::vector<Eigen::Vector3f> out;
  out.reserve(src->size());
  for (const auto& pt : *src) out.push_back(pt.p);
  return out;
}

SlamCounters LviSlam::counters() const {
  std::lock_guard<std::mutex> lock(impl_->out_mutex);
  return impl_->counters;
}

const LviSlamConfig& LviSlam::config() const { return impl_->config; }

Status LviSlam::saveMap(const std::filesystem::path& path) const {
  io::MapFileContents contents;
  std::string clouds_note;
  const SE3d& A = impl_->config.lio.T_imu_lidar;
  {
    std::lock_guard<std::mutex> lock(impl_->out_mutex);
    std::size_t with_cloud = 0;
    for (const auto& [id, k] : impl_->kfs) with_cloud += k.cloud ? 1 : 0;
    // Keyframes whose cloud was dropped (keyframes.max_clouds_in_memory) are saved without points.
    clouds_note = "; keyframe clouds in memory " + std::to_string(with_cloud) + " of " +
                  std::to_string(impl_->kfs.size()) + " (keyframes.max_clouds_in_memory " +
                  std::to_string(impl_->config.keyframes.max_clouds_in_memory) + ")";
    for (const auto& [id, k] : impl_->kfs) {
      io::MapKeyframe mk;
      mk.id = k.info.id;
      mk.stamp = k.info.stamp;
      mk.T_world_imu = k.info.T_world_imu;
      if (k.cloud) {
        mk.points_imu.reserve(k.cloud->size());
        for (const auto& p : *k.cloud) mk.points_imu.push_back((A * p.cast<double>()).cast<float>());
      }
      contents.keyframes.push_back(std::move(mk));
    }
  }
  if (impl_->detector) {
    std::lock_guard<std::mutex> lock(impl_->det_mutex);
    contents.loop_detector_name = impl_->detector->name();
    LVI_RETURN_IF_ERROR(impl_->detector->save(&contents.loop_database).withContext("LviSlam::saveMap"));
  }
  contents.metadata = std::string("lvi_slam facade map; mode ") +
                      (impl_->config.lio.mode == OdometryMode::kLio ? "lio" : "lidar_only") + clouds_note;
  return io::writeMapFile(path, contents).withContext("LviSlam::saveMap");
}

Status LviSlam::loadMap(const std::filesystem::path& path) {
  Impl& m = *impl_;
  if (m.shut) return shutDownError();
  if (m.any_input || m.next_kf_id != 0 || m.have_loaded_map)
    return Status::FailedPrecondition("LviSlam::loadMap: load the map before any input (and only once)");
  auto contents = io::readMapFile(path);
  if (!contents) return contents.status().withContext("LviSlam::loadMap");
  if (m.detector) {
    if (!contents->loop_database.empty() && contents->loop_detector_name != m.detector->name())
      return Status::InvalidArgument("LviSlam::loadMap: the map's loop database was written by '" +
                                     contents->loop_detector_name + "', the detector is '" +
                                     m.detector->name() + "'");
    if (!contents->loop_database.empty())
      LVI_RETURN_IF_ERROR(m.detector->load(contents->loop_database).withContext("LviSlam::loadMap"));
  }
  // The worker is idle (no input yet): the graph may be touched here.
  const SE3d T_lidar_imu = m.config.lio.T_imu_lidar.inverse();
  KeyframeId max_id = 0;
  std::lock_guard<std::mutex> lock(m.out_mutex);
  for (const auto& mk : contents->keyframes) {
    if (m.graph.hasPose(mk.id)) return Status::InvalidArgument("LviSlam::loadMap: duplicate keyframe id " + std::to_string(mk.id));
    LVI_RETURN_IF_ERROR(m.graph.addPose(mk.id, mk.T_world_imu, /*fixed=*/true).withContext("LviSlam::loadMap"));
    auto cloud = std::make_shared<slam::CompactCloud>();
    cloud->reserve(mk.points_imu.size());
    for (const auto& p : mk.points_imu) cloud->push_back((T_lidar_imu * p.cast<double>()).cast<float>());
    m.graph_clouds[mk.id] = cloud;
    m.loaded_ids.insert(mk.id);
    Impl::KfRecord rec;
    rec.info.id = mk.id;
    rec.info.stamp = mk.stamp;
    rec.info.T_odom_imu = mk.T_world_imu;
    rec.info.T_world_imu = mk.T_world_imu;
    rec.info.loaded = true;
    rec.info.cloud_in_memory = true;
    ++m.counters.keyframe_clouds_in_memory;
    m.counters.keyframe_cloud_points_in_memory += cloud->size();
    rec.cloud = cloud;
    m.kfs[mk.id] = std::move(rec);
    m.counters.keyframe_records_in_memory = m.kfs.size();
    max_id = std::max(max_id, mk.id);
    m.max_loaded_stamp = std::max(m.max_loaded_stamp, mk.stamp);
  }
  m.have_loaded_map = !contents->keyframes.empty();
  if (m.have_loaded_map)
    m.next_kf_id = max_id + 1 + m.config.loop.query.exclude_recent_keyframes + m.config.loop.min_keyframe_gap;
  return Status::Ok();
}

}  // namespace lvi
