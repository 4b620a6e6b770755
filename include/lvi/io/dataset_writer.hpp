// Writers that lay out a sequence exactly as the real dataset does, so that lvi::io's readers and
// the users' own tools read it (used by lvi_simulate --format kitti|kitti-raw|mulran|euroc).
// Calls may come in any interleaving of sensors, but each sensor's samples in increasing time.
// finish() flushes buffered files and must be called; its status is the final word.
//
//   auto w = lvi::io::makeDatasetWriter(lvi::io::DatasetFormat::kEuroc, out_dir, rig);
//   w.value()->writeImu(sample); ... w.value()->finish();
#pragma once

#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>

#include "lvi/core/expected.hpp"
#include "lvi/core/image.hpp"
#include "lvi/core/imu_sample.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/io/dataset_source.hpp"
#include "lvi/io/sensor_event.hpp"
#include "lvi/io/sensor_rig.hpp"

namespace lvi::io {

// What a writer wrote and what its format cannot hold (counted, never silent).
struct WriterStats {
  std::size_t imu = 0, lidar = 0, images = 0, ground_truth = 0, gnss = 0;  // written
  std::size_t ignored_imu = 0;     // format has no IMU (KITTI odometry)
  std::size_t ignored_lidar = 0;   // format has no LiDAR (EuRoC)
  std::size_t ignored_images = 0;  // format has no camera (MulRan) or no image codecs
  std::size_t ignored_gnss = 0;
  std::size_t dropped_points = 0;  // points the format cannot place (MulRan: outside 64x1024 grid)
  std::size_t lidar_not_deskewed = 0;  // KITTI odometry: sweeps no ground truth covered
  std::size_t poses_extrapolated = 0;  // records whose pose was clamped to the ground truth's ends
};

class DatasetWriter {
 public:
  virtual ~DatasetWriter() = default;
  // imu: specific force and angular rate in the IMU frame.
  virtual Status writeImu(const ImuSample& sample) = 0;
  // A sweep in the LiDAR frame, point times from cloud.stamp.
  virtual Status writeLidar(const PointCloud& cloud) = 0;
  // A grey image of camera 0 (image.stamp [s]).
  virtual Status writeImage(const GrayImage& image) = 0;
  // A grey image of camera `camera_id` (0: writeImage(image); 1: the stereo partner, written by
  // formats with a second camera (EuRoC cam1, from SensorRig::camera1); others ignore it, counted).
  virtual Status writeCameraImage(int camera_id, const GrayImage& image) {
    if (camera_id == 0) return writeImage(image);
    ++stats_.ignored_images;
    return Status::Ok();
  }
  // Ground truth of the IMU (body) frame.
  virtual Status writeGroundTruth(double stamp, const SE3d& T_world_imu) = 0;
  // A GNSS fix (MulRan gps.csv); other formats ignore it (counted).
  virtual Status writeGnss(const GnssFix& fix) {
    (void)fix;
    ++stats_.ignored_gnss;
    return Status::Ok();
  }
  // Writes what is buffered (times/pose files, sorted indices). No writes after it.
  virtual Status finish() = 0;
  const WriterStats& stats() const { return stats_; }

 protected:
  WriterStats stats_;
};

// One of the four writers (see kitti.hpp, kitti_raw.hpp, mulran.hpp, euroc.hpp for what each
// writes and what it derives). Fails when `rig` does not validate or `dir` cannot be created.
Expected<std::unique_ptr<DatasetWriter>> makeDatasetWriter(DatasetFormat format,
                                                           const std::filesystem::path& dir,
                                                           const SensorRig& rig);

}  // namespace lvi::io
