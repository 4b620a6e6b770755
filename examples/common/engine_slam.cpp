// Engine over the lvi::LviSlam facade (built only when lvi::slam exists).
#include <cstdio>

#include "lvi_example/engine.hpp"

#ifdef LVI_EXAMPLE_HAVE_SLAM
#include "lvi/lvi_slam.hpp"
#ifdef LVI_EXAMPLE_HAVE_LOOP
#include "lvi/loop/detector_factory.hpp"
#endif
#endif

namespace lvi::example {

#ifdef LVI_EXAMPLE_HAVE_SLAM
namespace {

class SlamEngine final : public Engine {
 public:
  Status init(const EngineOptions& o) {
    LviSlamConfig c;
    c.lio = o.config.lio;
    c.enable_lidar_update = o.config.modules.lidar;
    c.enable_vision = o.config.modules.vision;
    c.enable_backend = o.config.modules.backend;
    c.enable_loop_closure = o.config.modules.backend && o.config.modules.loop_closure;
    c.threaded = o.threaded;
    std::unique_ptr<loop::LoopDetector> detector;
    if (c.enable_loop_closure) {
#ifdef LVI_EXAMPLE_HAVE_LOOP
      loop::DetectorOptions dopt;
      dopt.lcnet_model_path = o.lcnet_model;
      auto d = loop::makeLoopDetector(o.loop_detector, dopt);
      if (!d) return d.status();
      detector = std::move(*d);
      detector_name_ = o.loop_detector;
#else
      detector_name_ = "none (lvi::loop not built)";
#endif
    }
    LviSlamCallbacks cb;
    cb.on_frame = [this](const FrameInfo&) {
      const auto now = Clock::now();
      const auto from = call_start_ > last_frame_ ? call_start_ : last_frame_;
      ms_.push_back(std::chrono::duration<double, std::milli>(now - from).count());
      last_frame_ = now;
    };
    auto slam = LviSlam::create(c, std::move(detector), std::move(cb));
    if (!slam) return slam.status();
    slam_ = std::move(*slam);
    config_ = c;
    return Status::Ok();
  }

  void addImu(const ImuSample& s) override {
    call_start_ = Clock::now();
    (void)slam_->addImu(s);
    input_ms_ += msSince(call_start_);
  }
  void addLidar(const PointCloud& sweep) override {
    call_start_ = Clock::now();
    (void)slam_->addLidar(sweep);
    input_ms_ += msSince(call_start_);
  }
  void addImage(const GrayImage& image) override {
    call_start_ = Clock::now();
    (void)slam_->addImage(image);
    input_ms_ += msSince(call_start_);
  }
  Status finish() override {
    call_start_ = Clock::now();
    const Status s = slam_->flush();
    slam_->shutdown();
    input_ms_ += msSince(call_start_);
    return s;
  }
  ImageStats images() const override {
    const SlamCounters c = slam_->counters();
    ImageStats i;
    i.received = c.image.received;
    i.updated = c.images_updated;
    i.skipped = c.image.processed - c.images_updated;
    i.refused = c.image.late + c.image.invalid + c.image.rejected;
    i.unused = c.image.disabled;
    return i;
  }
  std::size_t frames() const override { return ms_.size(); }
  const std::vector<double>& frameMs() const override { return ms_; }
  std::vector<io::StampedPose> trajectory() const override { return slam_->trajectory(); }
  Expected<std::vector<Eigen::Vector3f>> mapPoints(double voxel) const override { return slam_->globalMap(voxel); }
  std::string mode() const override {
    std::string m = config_.lio.mode != OdometryMode::kLio ? "LiDAR-only (constant velocity)"
                    : !config_.enable_vision             ? "LIO (IMU + LiDAR)"
                    : config_.enable_lidar_update        ? "LVIO (IMU + LiDAR + camera)"
                                                         : "VIO (IMU + camera, LiDAR for depth only)";
    if (!config_.lio.deskew) m += ", no deskew";
    m += config_.enable_backend ? " + back end" : ", no back end";
    if (config_.enable_backend) m += config_.enable_loop_closure ? " + loop closure (" + detector_name_ + ")" : ", no loop closure";
    return m;
  }
  std::vector<std::pair<std::string, std::string>> details() const override {
    const SlamCounters c = slam_->counters();
    char buf[320];
    std::vector<std::pair<std::string, std::string>> d;
    auto sensor = [&](const char* name, const SensorCounters& s) {
      std::snprintf(buf, sizeof(buf), "received %zu, processed %zu, late %zu, invalid %zu, rejected %zu, disabled %zu",
                    s.received, s.processed, s.late, s.invalid, s.rejected, s.disabled);
      d.emplace_back(name, buf);
    };
    sensor("imu", c.imu);
    sensor("lidar", c.lidar);
    if (c.image.received > 0) {
      sensor("images", c.image);
      std::snprintf(buf, sizeof(buf), "updates accepted %zu, skipped %zu (of %zu processed)", c.images_updated,
                    c.image.processed - c.images_updated, c.image.processed);
      d.emplace_back("camera", buf);
    }
    std::snprintf(buf, sizeof(buf), "%zu (sweeps %zu, with LiDAR update %zu)", c.keyframes, c.sweeps, c.sweeps_updated);
    d.emplace_back("keyframes", buf);
    std::snprintf(buf, sizeof(buf), "proposed %zu, accepted %zu, rejected %zu; back-end runs %zu (failed %zu)",
                  c.loops_proposed, c.loops_accepted, c.loops_rejected, c.backend_runs, c.backend_failures);
    d.emplace_back("loops", buf);
    return d;
  }
  LviSlam& slam() { return *slam_; }

 private:
  std::unique_ptr<LviSlam> slam_;
  LviSlamConfig config_;
  std::string detector_name_ = "off";
  std::vector<double> ms_;
  Clock::time_point call_start_{}, last_frame_{};
};

}  // namespace

Expected<std::unique_ptr<Engine>> makeSlamEngine(const EngineOptions& options) {
  auto e = std::make_unique<SlamEngine>();
  LVI_RETURN_IF_ERROR(e->init(options));
  return std::unique_ptr<Engine>(std::move(e));
}
bool haveSlamEngine() { return true; }

#else

Expected<std::unique_ptr<Engine>> makeSlamEngine(const EngineOptions&) {
  return Status::Unsupported("built without lvi::slam (the LviSlam facade)");
}
bool haveSlamEngine() { return false; }

#endif

bool haveLoopDetector() {
#if defined(LVI_EXAMPLE_HAVE_SLAM) && defined(LVI_EXAMPLE_HAVE_LOOP)
  return true;
#else
  return false;
#endif
}

}  // namespace lvi::example
