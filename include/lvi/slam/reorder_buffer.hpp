// ReorderBuffer: the facade's measurement synchronisation. Measurements from several sensors
// arrive out of order (driver threads, USB latency); they are held for `window` seconds (on the
// IMU clock, measured by the newest key seen) and released sorted by (key, sensor, arrival).
//
//   key      the instant the measurement is complete on the IMU clock (IMU: stamp; LiDAR: the
//            sweep's end; camera: mid-exposure stamp), per-sensor offsets already applied
//   horizon  max(newest key − window, forced horizon); everything with key <= horizon is
//            released; a push with key < horizon is LATE (refused, never reordered)
//   tie      equal keys: IMU, then LiDAR, then camera (so a sweep's IMU comes first), then
//            arrival order
//
// Deterministic: the release order depends only on the sequence of pushes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

#include "lvi/core/image.hpp"
#include "lvi/core/imu_sample.hpp"
#include "lvi/core/point_cloud.hpp"

namespace lvi::slam {

enum class SensorKind : int { kImu = 0, kLidar = 1, kCamera = 2 };

// One of the three payloads, selected by `kind` (a plain struct rather than std::variant: GCC 12
// reports a false maybe-uninitialized through variant moves inside the heap).
struct Measurement {
  double key = 0.0;         // [s] ordering time (see the file comment)
  std::uint64_t seq = 0;    // arrival number (set by push)
  SensorKind kind = SensorKind::kImu;
  ImuSample imu;            // kImu
  PointCloud cloud;         // kLidar
  GrayImage image;          // kCamera
};

class ReorderBuffer {
 public:
  enum class PushResult { kAccepted, kLate };

  explicit ReorderBuffer(double window) : window_(window) {}

  // Buffers `m` unless it is late (key < horizon()).
  PushResult push(Measurement m) {
    if (m.key < horizon()) return PushResult::kLate;
    if (m.key > newest_) newest_ = m.key;
    m.seq = next_seq_++;
    heap_.push(std::move(m));
    return PushResult::kAccepted;
  }

  // The next measurement with key <= horizon(), in release order; false when none is ready.
  bool popReady(Measurement* out) {
    if (heap_.empty() || heap_.top().key > horizon()) return false;
    // Move out of the top: the ordering fields (key, kind, seq) are trivially copied by the move,
    // so the heap stays valid for pop().
    *out = std::move(const_cast<Measurement&>(heap_.top()));
    heap_.pop();
    return true;
  }

  // Moves the horizon to the newest key: everything buffered becomes ready.
  void releaseAll() {
    if (newest_ > forced_) forced_ = newest_;
  }

  double horizon() const {
    const double h = newest_ - window_;
    return h > forced_ ? h : forced_;
  }
  double newest() const { return newest_; }  // -inf before the first push
  bool hasNewest() const { return newest_ > -std::numeric_limits<double>::infinity(); }
  std::size_t size() const { return heap_.size(); }
  double window() const { return window_; }

 private:
  struct Later {
    bool operator()(const Measurement& a, const Measurement& b) const {
      if (a.key != b.key) return a.key > b.key;
      if (a.kind != b.kind) return static_cast<int>(a.kind) > static_cast<int>(b.kind);
      return a.seq > b.seq;
    }
  };
  double window_;
  double newest_ = -std::numeric_limits<double>::infinity();
  double forced_ = -std::numeric_limits<double>::infinity();
  std::uint64_t next_seq_ = 0;
  std::priority_queue<Measurement, std::vector<Measurement>, Later> heap_;
};

}  // namespace lvi::slam
