// What the example binaries drive: the LviSlam facade (lvi::slam, when built) or the LIO front end alone.
// Both see the same time-ordered measurements; the summary and outputs do not depend on which.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/image.hpp"
#include "lvi/core/imu_sample.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/status.hpp"
#include "lvi/io/trajectory_io.hpp"
#include "lvi/core/se3.hpp"
#include "lvi_example/run_config.hpp"

namespace lvi::example {

struct EngineOptions {
  example::RunConfig config;      // front end and module switches (already merged with flags)
  std::string loop_detector = "scancontext";  // lvi::loop::makeLoopDetector name (facade only)
  std::string lcnet_model;                    // ONNX file for "lcnet"
  bool threaded = true;           // facade: back end on a worker thread
};

// What the camera stream came to (received = updated + skipped + refused + unused).
struct ImageStats {
  std::size_t received = 0;
  std::size_t updated = 0;  // the filter took the visual update
  std::size_t skipped = 0;  // processed, no update (black/textureless image, too few points, ...)
  std::size_t refused = 0;  // errors: before the first sweep, out of order, bad size, late
  std::size_t unused = 0;   // vision off (or the front end alone without it): not given to the filter
  std::string first_skip;   // the first skip reason seen (LIO engine only; empty when unknown)
};

class Engine {
 public:
  virtual ~Engine() = default;
  virtual ImageStats images() const = 0;
  // Wall time spent in all add*/finish calls so far [ms] (IMU, sweeps, images, back end inline).
  double inputMs() const { return input_ms_; }

 protected:
  double input_ms_ = 0.0;

 public:
  virtual void addImu(const ImuSample& s) = 0;
  virtual void addLidar(const PointCloud& sweep) = 0;
  virtual void addImage(const GrayImage& image) = 0;
  virtual Status finish() = 0;  // everything buffered processed, back end idle
  // Frames processed so far and their front-end time [ms] (the caller's thread).
  virtual std::size_t frames() const = 0;
  virtual const std::vector<double>& frameMs() const = 0;
  // The final trajectory (after finish(): with the back end's corrections).
  virtual std::vector<io::StampedPose> trajectory() const = 0;
  // Map points in world [m].
  virtual Expected<std::vector<Eigen::Vector3f>> mapPoints(double voxel) const = 0;
  virtual std::string mode() const = 0;
  virtual std::vector<std::pair<std::string, std::string>> details() const = 0;
};

using Clock = std::chrono::steady_clock;
inline double msSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// The LIO front end alone (no back end, no loop closure).
Expected<std::unique_ptr<Engine>> makeLioEngine(const EngineOptions& options);
// The facade; Unsupported when lvi_run was built without lvi::slam.
Expected<std::unique_ptr<Engine>> makeSlamEngine(const EngineOptions& options);
bool haveSlamEngine();
bool haveLoopDetector();

}  // namespace lvi::example
