// Engine over lvi::LioOdometry alone: one pose per accepted sweep, no back end.
#include <cstdio>

#include "lvi/lidar/preprocess.hpp"
#include "lvi/lio/lio_odometry.hpp"
#include "lvi_example/engine.hpp"

namespace lvi::example {
namespace {

class LioEngine final : public Engine {
 public:
  explicit LioEngine(LioOdometry odo) : odo_(std::move(odo)) {}

  void addImu(const ImuSample& s) override {
    const auto t0 = Clock::now();
    if (odo_.mode() == OdometryMode::kLio) (void)odo_.addImu(s);
    input_ms_ += msSince(t0);
  }
  void addLidar(const PointCloud& sweep) override {
    const auto t0 = Clock::now();
    auto frame = odo_.addLidar(sweep);
    const double ms = msSince(t0);
    input_ms_ += ms;
    if (!frame) return;
    if (!frame->updated && !frame->initialising) ++not_updated_;
    traj_.push_back({frame->stamp_end, frame->T_world_imu});
    ms_.push_back(ms);
  }
  // The photometric update (LioOdometry::addImage) when LioConfig::visual_update is on; images
  // before the first sweep has initialised the state are refused (counted).
  void addImage(const GrayImage& image) override {
    ++images_.received;
    if (!odo_.config().visual_update) {
      ++images_.unused;
      return;
    }
    const auto t0 = Clock::now();
    auto f = odo_.addImage(image);
    input_ms_ += msSince(t0);
    if (!f) {
      ++images_.refused;
      if (first_refusal_.empty()) first_refusal_ = f.status().toString();
    } else if (f->updated) {
      ++images_.updated;
    } else {
      ++images_.skipped;
      if (images_.first_skip.empty()) images_.first_skip = f->skip_reason;
    }
  }
  ImageStats images() const override { return images_; }
  Status finish() override { return Status::Ok(); }
  std::size_t frames() const override { return traj_.size(); }
  const std::vector<double>& frameMs() const override { return ms_; }
  std::vector<io::StampedPose> trajectory() const override { return traj_; }
  Expected<std::vector<Eigen::Vector3f>> mapPoints(double voxel) const override {
    if (!(voxel >= 0.0)) return Status::InvalidArgument("mapPoints: voxel must be >= 0");
    PointCloud all;
    for (const auto& p : odo_.map().points()) {
      LidarPoint lp;
      lp.p = p.cast<float>();
      all.push_back(lp);
    }
    PointCloud down;
    if (voxel > 0.0) voxelDownsample(all, voxel, &down);
    else down = std::move(all);
    std::vector<Eigen::Vector3f> out;
    out.reserve(down.size());
    for (const auto& p : down) out.push_back(p.p);
    return out;
  }
  std::string mode() const override {
    const LioConfig& c = odo_.config();
    std::string m = odo_.mode() != OdometryMode::kLio ? "LiDAR-only (constant velocity)"
                    : !c.visual_update              ? "LIO (IMU + LiDAR)"
                    : c.lidar_update                ? "LVIO (IMU + LiDAR + camera)"
                                                    : "VIO (IMU + camera, LiDAR for depth only)";
    if (!odo_.config().deskew) m += ", no deskew";
    return m + ", front end only";
  }
  std::vector<std::pair<std::string, std::string>> details() const override {
    const auto& c = odo_.counters();
    char buf[256];
    std::vector<std::pair<std::string, std::string>> d;
    std::snprintf(buf, sizeof(buf), "%zu points in %zu voxels (local map)", odo_.map().numPoints(), odo_.map().numVoxels());
    d.emplace_back("map", buf);
    std::snprintf(buf, sizeof(buf), "imu %zu, sweeps %zu, updates skipped %zu, failed %zu; without update %zu",
                  c.imu_rejected, c.sweeps_rejected, c.updates_skipped, c.updates_failed, not_updated_);
    d.emplace_back("dropped", buf);
    if (images_.received > 0) {
      if (images_.unused == images_.received) {
        std::snprintf(buf, sizeof(buf), "%zu images not used (vision off)", images_.received);
      } else {
        std::snprintf(buf, sizeof(buf), "%zu images: updates accepted %zu, skipped %zu, refused %zu",
                      images_.received, images_.updated, images_.skipped, images_.refused);
      }
      d.emplace_back("camera", buf);
      if (!images_.first_skip.empty()) d.emplace_back("camera first skip", images_.first_skip);
      if (!first_refusal_.empty()) d.emplace_back("camera first refusal", first_refusal_);
    }
    return d;
  }

 private:
  LioOdometry odo_;
  std::vector<io::StampedPose> traj_;
  std::vector<double> ms_;
  std::size_t not_updated_ = 0;
  ImageStats images_;
  std::string first_refusal_;
};

}  // namespace

Expected<std::unique_ptr<Engine>> makeLioEngine(const EngineOptions& options) {
  auto odo = LioOdometry::create(options.config.lio);
  if (!odo) return odo.status();
  return std::unique_ptr<Engine>(new LioEngine(std::move(*odo)));
}

}  // namespace lvi::example
