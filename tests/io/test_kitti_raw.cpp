// KITTI raw: timestamps, oxts, calibration files, per-point times from the azimuth, and the
// writer → open() round trip.
#include <gtest/gtest.h>

#include <cmath>

#include "io_test_util.hpp"
#include "lvi/io/dataset_source.hpp"
#include "lvi/io/image_io.hpp"
#include "lvi/io/kitti_raw.hpp"

namespace lvi::io {
namespace {

using test::ScratchDir;
using test::writeText;

TEST(KittiRawTimestamps, ParseAndFormat) {
  auto t = parseKittiTimestamp("2011-09-26 13:02:25.964389445");
  ASSERT_TRUE(t.ok()) << t.status();
  // 2011-09-26 is day 15243 since 1970-01-01.
  EXPECT_NEAR(*t, 15243.0 * 86400 + 13 * 3600 + 2 * 60 + 25.964389445, 1e-6);
  // A double near 1.3e9 s resolves 0.24 us: the nanoseconds come back to the microsecond.
  EXPECT_EQ(formatKittiTimestamp(*t).substr(0, 26), "2011-09-26 13:02:25.964389");
  EXPECT_EQ(formatKittiTimestamp(0.0), "1970-01-01 00:00:00.000000000");
  EXPECT_EQ(formatKittiTimestamp(951782400.5), "2000-02-29 00:00:00.500000000");  // leap day
  // Beyond int64 nanoseconds (after 2262; found by fuzz_kitti_raw_timestamps): still formatted.
  EXPECT_EQ(formatKittiTimestamp(23404165345.0).substr(0, 19), "2711-08-26 13:02:25");
  EXPECT_EQ(formatKittiTimestamp(std::nan("")), "1970-01-01 00:00:00.000000000");
  EXPECT_FALSE(parseKittiTimestamp("2011-09-26 13:02").ok());
  EXPECT_FALSE(parseKittiTimestamp("2011-13-26 13:02:25.1").ok());
  ScratchDir dir;
  writeText(dir / "ts.txt", "2011-09-26 13:02:25.1\n2011-09-26 13:02:25.2\n2011-09-26 13:02:25.0\n");
  auto r = readKittiTimestamps(dir / "ts.txt");
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("ts.txt:3"), std::string::npos) << r.status();
  EXPECT_NE(r.status().message().find("backwards"), std::string::npos) << r.status();
}

TEST(KittiRawOxts, ParsesThirtyValuesAndConverts) {
  ScratchDir dir;
  // A packet from a KITTI drive (2011_09_26_drive_0001, frame 0).
  writeText(dir / "o.txt",
            "49.015003823272 8.4342971002335 116.43032836914 0.035752 0.00903 -0.6929 "
            "-1.5497 -11.8125 11.8917 0.1139 0.3148 -0.2247 1.2839 9.7883 -0.4349 0.3109 9.7846 "
            "-0.0237 -0.0161 -0.0194 -0.0215 -0.0197 -0.0171 0.3316 0.0361 4 10 4 4 0\n");
  auto p = readOxtsFile(dir / "o.txt");
  ASSERT_TRUE(p.ok()) << p.status();
  EXPECT_DOUBLE_EQ(p->lat, 49.015003823272);
  EXPECT_DOUBLE_EQ(p->az, 9.7883);
  EXPECT_EQ(p->numsats, 10);
  const ImuSample s = oxtsToImu(*p, 3.0);
  EXPECT_EQ(s.acc_imu, Eigen::Vector3d(-0.2247, 1.2839, 9.7883));
  EXPECT_EQ(s.gyro_imu, Eigen::Vector3d(-0.0237, -0.0161, -0.0194));
  // Mercator: x = scale·R·lon·π/180; the inverse recovers lat/lon.
  const double scale = std::cos(p->lat * M_PI / 180.0);
  const SE3d T = oxtsToMercatorPose(*p, scale);
  EXPECT_NEAR(T.translation().x(), scale * 6378137.0 * p->lon * M_PI / 180.0, 1e-6);
  double lat = 0, lon = 0;
  mercatorToLatLon(T.translation().x(), T.translation().y(), scale, lat, lon);
  EXPECT_NEAR(lat, p->lat, 1e-11);
  EXPECT_NEAR(lon, p->lon, 1e-11);
  // Yaw -0.6929 rad (east = 0, counter-clockwise): the heading's x axis points south of east.
  const Eigen::Vector3d fwd = T.rotationMatrix().col(0);
  EXPECT_NEAR(std::atan2(fwd.y(), fwd.x()), -0.6929, 1e-3);

  writeText(dir / "short.txt", "49.0 8.4 116.4\n");
  auto bad = readOxtsFile(dir / "short.txt");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("short.txt:1"), std::string::npos) << bad.status();
  std::string nan_line = "nan";
  for (int i = 1; i < 30; ++i) nan_line += " 0";
  writeText(dir / "nan.txt", nan_line + "\n");
  EXPECT_FALSE(readOxtsFile(dir / "nan.txt").ok());
}

TEST(KittiRawCalib, MissingKeysNameTheFile) {
  ScratchDir dir;
  writeText(dir / "calib_imu_to_velo.txt", "calib_time: 25-May-2012 16:47:16\nR: 1 0 0 0 1 0 0 0 1\n");
  auto a = readKittiRigidCalib(dir / "calib_imu_to_velo.txt");
  ASSERT_FALSE(a.ok());
  EXPECT_NE(a.status().message().find("calib_imu_to_velo.txt"), std::string::npos);
  EXPECT_NE(a.status().message().find("'T:'"), std::string::npos) << a.status();
  writeText(dir / "c2.txt", "R: 1 0 0 0 1 0 0 0\nT: 0 0 0\n");
  auto b = readKittiRigidCalib(dir / "c2.txt");
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("c2.txt:1"), std::string::npos) << b.status();
  // A drive without calibration files cannot be opened.
  std::filesystem::create_directories(dir / "d" / "velodyne_points" / "data");
  auto c = open(DatasetFormat::kKittiRaw, dir / "d");
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.status().message().find("calib_imu_to_velo.txt"), std::string::npos) << c.status();
}

TEST(KittiRawPointTimes, RecoveredFromAzimuth) {
  // A counter-clockwise sweep starting behind the sensor; the trigger (azimuth 0) is mid-sweep.
  PointCloud c = test::makeSweep(0.0, 4, 720, 0.1);
  const PointCloud truth = c;
  for (auto& p : c) p.time = -1.0f;
  assignKittiRawPointTimes(c, 100.0, 100.1, 100.05);
  EXPECT_EQ(c.stamp, 100.0);
  float worst = 0.0f;
  for (std::size_t i = 0; i < c.size(); ++i) worst = std::max(worst, std::abs(c[i].time - truth[i].time - 0.1f / 1440));
  EXPECT_LT(worst, 1e-5f);  // columns sit half a step after their time in makeSweep
  // Monotone within each ring.
  for (std::size_t i = 4; i < c.size(); ++i) EXPECT_GE(c[i].time, c[i - 4].time);
}

TEST(KittiRaw, WriterReaderRoundTrip) {
  ScratchDir dir;
  const SensorRig rig = test::testRig();
  auto w = makeDatasetWriter(DatasetFormat::kKittiRaw, dir.path(), rig);
  ASSERT_TRUE(w.ok()) << w.status();
  DatasetWriter& writer = **w;
  const double t0 = 1317000000.0;  // 2011-09-26
  const int kSweeps = 3;
  std::vector<PointCloud> sweeps;
  for (int k = 0; k < kSweeps; ++k) sweeps.push_back(test::makeSweep(t0 + 0.1 * k, 8, 360, 0.1, 0, k + 3));
  int next = 0;
  for (int i = 0; i <= 40; ++i) {
    const double t = t0 + 0.01 * i;
    ASSERT_TRUE(writer.writeGroundTruth(t, test::truthPose(t, t0)).ok());
    ASSERT_TRUE(writer.writeImu(test::imuAt(t)).ok());
    if (next < kSweeps && i == 10 * next + 10) {
      ASSERT_TRUE(writer.writeLidar(sweeps[static_cast<std::size_t>(next)]).ok());
      ASSERT_TRUE(writer.writeImage(test::makeImage(t0 + 0.1 * next + 0.05, 64, 48, next)).ok());
      ++next;
    }
  }
  ASSERT_TRUE(writer.finish().ok());
  EXPECT_EQ(writer.stats().imu, 41u);
  EXPECT_EQ(writer.stats().poses_extrapolated, 0u);
  const auto drive = dir / "2011_09_26" / "2011_09_26_drive_0001_sync";
  ASSERT_TRUE(std::filesystem::exists(drive / "velodyne_points" / "data" / "0000000002.bin"));
  ASSERT_TRUE(std::filesystem::exists(dir / "2011_09_26" / "calib_cam_to_cam.txt"));

  for (bool rectified : {true, false}) {
    OpenOptions opt;
    opt.kitti_raw_rectified = rectified;
    auto src = open(DatasetFormat::kKittiRaw, dir.path(), opt);  // finds the one drive below
    ASSERT_TRUE(src.ok()) << src.status();
    const SensorRig& r = (*src)->rig();
    test::expectPoseNear(r.T_imu_lidar, rig.T_imu_lidar, 1e-12, "T_imu_lidar");
    test::expectPoseNear(r.T_imu_cam, rig.T_imu_cam, 1e-12, "T_imu_cam");
    EXPECT_DOUBLE_EQ(r.camera.fx, rig.camera.fx);
    EXPECT_EQ(r.camera.width, 64);
    EXPECT_DOUBLE_EQ(r.camera.k1, rectified ? 0.0 : rig.camera.k1);
    EXPECT_DOUBLE_EQ(r.camera.p2, rectified ? 0.0 : rig.camera.p2);
    if (!rectified) continue;

    int clouds = 0, imus = 0, poses = 0, images = 0;
    const Eigen::Vector3d origin = test::truthPose(t0, t0).translation();
    double last_time = -1e300;
    while (true) {
      auto ev = (*src)->next();
      ASSERT_TRUE(ev.ok()) << ev.status();
      if (!*ev) break;
      EXPECT_GE(eventTime(**ev), last_time);
      last_time = eventTime(**ev);
      if (auto* c = std::get_if<PointCloud>(&**ev)) {
        const PointCloud& o = sweeps[static_cast<std::size_t>(clouds)];
        ASSERT_EQ(c->size(), o.size());
        EXPECT_NEAR(c->stamp, o.stamp, 1e-6);
        float worst = 0.0f;
        for (std::size_t i = 0; i < o.size(); ++i) {
          ASSERT_EQ((*c)[i].p, o[i].p);
          worst = std::max(worst, std::abs((*c)[i].time - o[i].time));
        }
        EXPECT_LT(worst, 2e-5f) << "per-point times from the azimuth";
        ++clouds;
      } else if (auto* s = std::get_if<ImuSample>(&**ev)) {
        const ImuSample e = test::imuAt(t0 + 0.01 * imus);
        EXPECT_NEAR(s->stamp, e.stamp, 1e-6);
        EXPECT_EQ(s->acc_imu, e.acc_imu);
        EXPECT_EQ(s->gyro_imu, e.gyro_imu);
        ++imus;
      } else if (auto* g = std::get_if<GroundTruthPose>(&**ev)) {
        SE3d e = test::truthPose(t0 + 0.01 * poses, t0);
        e.translation() -= origin;  // the reader's world origin is the first oxts position
        test::expectPoseNear(g->T_world_body, e, 1e-6, "oxts pose " + std::to_string(poses));
        ++poses;
      } else if (auto* f = std::get_if<CameraFrame>(&**ev)) {
        EXPECT_EQ(f->image.data, test::makeImage(0, 64, 48, images).data);
        EXPECT_NEAR(f->image.stamp, t0 + 0.1 * images + 0.05, 1e-6);
        ++images;
      }
    }
    EXPECT_EQ(clouds, kSweeps);
    EXPECT_EQ(imus, 41);
    EXPECT_EQ(poses, 41);
    EXPECT_EQ(images, haveImageCodecs() ? kSweeps : 0);
  }
}

// A clockwise sweep (as the simulator's Velodyne/Ouster models spin by default): the writer
// detects the direction and notes it, so the reader derives the right per-point times.
TEST(KittiRaw, ClockwiseSweepsRoundTrip) {
  ScratchDir dir;
  const SensorRig rig = test::testRig();
  auto w = makeDatasetWriter(DatasetFormat::kKittiRaw, dir.path(), rig);
  ASSERT_TRUE(w.ok()) << w.status();
  PointCloud cw = test::makeSweep(1317000000.0, 4, 360, 0.1, 0, 9);
  for (auto& p : cw) p.p.y() = -p.p.y();  // mirror: azimuth now decreases with time
  ASSERT_TRUE((*w)->writeLidar(cw).ok());
  ASSERT_TRUE((*w)->finish().ok());
  OpenOptions opt;
  opt.imu = opt.ground_truth = opt.images = false;
  auto src = open(DatasetFormat::kKittiRaw, dir.path(), opt);
  ASSERT_TRUE(src.ok()) << src.status();
  auto ev = (*src)->next();
  ASSERT_TRUE(ev.ok() && *ev) << ev.status();
  const auto& c = std::get<PointCloud>(**ev);
  ASSERT_EQ(c.size(), cw.size());
  float worst = 0.0f;
  for (std::size_t i = 0; i < c.size(); ++i) worst = std::max(worst, std::abs(c[i].time - cw[i].time));
  EXPECT_LT(worst, 2e-5f);
  // Forcing the README's direction instead gives times that are wrong: the note matters.
  std::filesystem::remove(dir / "2011_09_26" / "2011_09_26_drive_0001_sync" / "velodyne_points" / "lvi_spin_direction.txt");
  auto src2 = open(DatasetFormat::kKittiRaw, dir.path(), opt);
  ASSERT_TRUE(src2.ok());
  auto ev2 = (*src2)->next();
  ASSERT_TRUE(ev2.ok() && *ev2);
  const auto& c2 = std::get<PointCloud>(**ev2);
  float worst2 = 0.0f;
  for (std::size_t i = 0; i < c2.size(); ++i) worst2 = std::max(worst2, std::abs(c2[i].time - cw[i].time));
  EXPECT_GT(worst2, 0.01f);
}

}  // namespace
}  // namespace lvi::io
