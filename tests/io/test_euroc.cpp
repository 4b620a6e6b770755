// EuRoC: the real spreadsheet-damaged IMU log (malformed lines dropped, counted, reported), the
// sensor.yaml files, Leica positions, the writer → open() round trip, bad input.
#include <gtest/gtest.h>

#include <fstream>

#include "io_test_util.hpp"
#include "lvi/io/dataset_source.hpp"
#include "lvi/io/euroc.hpp"
#include "lvi/io/image_io.hpp"
#include "lvi_test/data.hpp"

namespace lvi::io {
namespace {

using test::ScratchDir;
using test::writeText;

class CollectingSink : public LogSink {
 public:
  void write(LogLevel, std::string_view m) override { messages.emplace_back(m); }
  std::vector<std::string> messages;
};

TEST(EurocImu, RealLogDropsCountsAndReportsJunkLines) {
  const auto csv = LVI_REQUIRE_DATA("euroc_mh01/mav0/imu0/data.csv");
  // Independent count of the junk: data lines (not '#') without 7 non-empty fields.
  std::size_t data_lines = 0, junk = 0;
  std::vector<std::size_t> junk_lines;
  {
    std::ifstream in(csv);
    std::string line;
    std::size_t n = 0;
    while (std::getline(in, line)) {
      ++n;
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      ++data_lines;
      std::size_t fields = 0, start = 0;
      bool empty_field = false;
      for (std::size_t i = 0; i <= line.size(); ++i)
        if (i == line.size() || line[i] == ',') {
          ++fields;
          empty_field |= (i == start);
          start = i + 1;
        }
      if (fields != 7 || empty_field || line.rfind("Step", 0) == 0) {
        ++junk;
        junk_lines.push_back(n);
      }
    }
  }
  EXPECT_EQ(junk, 7u);  // data/README.md: seven junk lines at the end
  CollectingSink sink;
  auto log = readEurocImu(csv, &sink);
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_EQ(log->malformed_lines, junk);
  EXPECT_EQ(log->malformed_line_numbers, junk_lines);
  EXPECT_EQ(log->out_of_order_lines, 0u);
  EXPECT_EQ(log->samples.size(), data_lines - junk);
  EXPECT_EQ(log->samples.size(), 36820u);
  // Reported: the summary names the count and the lines, and went to the sink.
  EXPECT_NE(log->report().find("dropped 7 malformed lines (36822, 36823"), std::string::npos) << log->report();
  ASSERT_EQ(sink.messages.size(), 1u);
  EXPECT_NE(sink.messages[0].find("data.csv"), std::string::npos);
  // "1.40363657975856E+018,-0.0991347015,0.1473057889,0.0272271363,8.1476917083,-0.3759215833,-2.40262925"
  const ImuSample& s0 = log->samples.front();
  EXPECT_NEAR(s0.stamp, 1403636579.75856, 1e-6);
  EXPECT_DOUBLE_EQ(s0.gyro_imu.x(), -0.0991347015);
  EXPECT_DOUBLE_EQ(s0.acc_imu.z(), -2.40262925);
  // 200 Hz throughout (10 us timestamp resolution).
  for (std::size_t i = 1; i < log->samples.size(); ++i) {
    const double dt = log->samples[i].stamp - log->samples[i - 1].stamp;
    ASSERT_NEAR(dt, 0.005, 2e-5) << "sample " << i;
  }
}

TEST(EurocImu, RealLogStreamsThroughOpen) {
  const auto dir = LVI_REQUIRE_DATA("euroc_mh01");
  auto src = open(DatasetFormat::kEuroc, dir);
  ASSERT_TRUE(src.ok()) << src.status();
  std::size_t n = 0;
  while (true) {
    auto ev = (*src)->next();
    ASSERT_TRUE(ev.ok()) << ev.status();
    if (!*ev) break;
    ASSERT_TRUE(std::holds_alternative<ImuSample>(**ev));
    ++n;
  }
  EXPECT_EQ(n, 36820u);
  const DatasetStats st = (*src)->stats();
  EXPECT_EQ(st.dropped_lines, 7u);
  ASSERT_EQ(st.notes.size(), 1u);
  EXPECT_NE(st.notes[0].find("7 malformed lines dropped (first at line 36822)"), std::string::npos) << st.notes[0];
  // The rig from the sensor.yaml files.
  const SensorRig& rig = (*src)->rig();
  EXPECT_DOUBLE_EQ(rig.camera.fx, 458.654);
  EXPECT_DOUBLE_EQ(rig.camera.cy, 248.375);
  EXPECT_EQ(rig.camera.width, 752);
  EXPECT_DOUBLE_EQ(rig.camera.k1, -0.28340811);
  EXPECT_DOUBLE_EQ(rig.camera.p2, 1.76187114e-05);
  EXPECT_NEAR(rig.T_imu_cam.translation().y(), -0.064676986768, 1e-12);
  EXPECT_DOUBLE_EQ(rig.imu_rate_hz, 200.0);
  EXPECT_DOUBLE_EQ(rig.imu_noise.gyro_noise_density, 1.6968e-04);
  EXPECT_DOUBLE_EQ(rig.imu_noise.acc_random_walk, 3.0e-3);
}

TEST(EurocYaml, RealSensorFiles) {
  const auto dir = LVI_REQUIRE_DATA("euroc_mh01/mav0");
  auto cam = readEurocSensorYaml(dir / "cam1" / "sensor.yaml");
  ASSERT_TRUE(cam.ok()) << cam.status();
  EXPECT_EQ(cam->sensor_type, "camera");
  EXPECT_TRUE(cam->has_T_BS);
  EXPECT_NEAR(cam->T_body_sensor.translation().x(), -0.0198435579556, 1e-12);
  EXPECT_EQ(cam->intrinsics, (std::vector<double>{457.587, 456.134, 379.999, 255.238}));
  EXPECT_EQ(cam->distortion_model, "radial-tangential");
  EXPECT_EQ(cam->height, 480);
  auto leica = readEurocSensorYaml(dir / "leica0" / "sensor.yaml");
  ASSERT_TRUE(leica.ok()) << leica.status();
  EXPECT_NEAR(leica->T_body_sensor.translation().z(), -1.20209e-01, 1e-15);
  auto pos = readEurocLeica(dir / "leica0" / "data.csv");
  ASSERT_TRUE(pos.ok()) << pos.status();
  std::size_t lines = 0;
  {
    std::ifstream in(dir / "leica0" / "data.csv");
    std::string l;
    while (std::getline(in, l)) lines += (!l.empty() && l[0] != '#');
  }
  EXPECT_EQ(pos->size(), lines);
  EXPECT_DOUBLE_EQ(pos->front().p_world.x(), 4.7822997174796811);
  EXPECT_NEAR(pos->front().stamp, 1403636578.922881280, 1e-6);
}

TEST(EurocGroundTruth, RealV102Csv) {
  const auto csv = LVI_REQUIRE_DATA("trajectories/estimates/V102_groundtruth.csv");
  auto gt = readEurocGroundTruth(csv);
  ASSERT_TRUE(gt.ok()) << gt.status();
  EXPECT_EQ(gt->size(), 16702u);
  // "1403715524907143168,0.515356,1.996773,0.971104,0.161996,0.789985,-0.205376,0.554528,..."
  EXPECT_DOUBLE_EQ(gt->front().T_world_body.translation().y(), 1.996773);
  const Eigen::Quaterniond q(0.161996, 0.789985, -0.205376, 0.554528);
  EXPECT_NEAR(std::abs(gt->front().T_world_body.so3().quaternion().dot(q.normalized())), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(gt->front().v_world.x(), -0.002276);
}

TEST(EurocBadInput, NaNAndBackwardsAreCountedDropsAndGroundTruthErrorsNameTheLine) {
  ScratchDir dir;
  writeText(dir / "imu.csv",
            "#timestamp [ns],wx,wy,wz,ax,ay,az\n"
            "1000000000,0,0,0,0,0,9.8\n"
            "1005000000,nan,0,0,0,0,9.8\n"
            "1010000000,0,0,0,0,0,9.8\n"
            "1007000000,0,0,0,0,0,9.8\n"
            "1015000000,0,0,0,0,0\n"
            "\n"
            "1020000000,0,0,0,0,0,9.8\n");
  auto log = readEurocImu(dir / "imu.csv");
  ASSERT_TRUE(log.ok()) << log.status();
  EXPECT_EQ(log->samples.size(), 3u);
  EXPECT_EQ(log->malformed_lines, 2u);
  EXPECT_EQ(log->malformed_line_numbers, (std::vector<std::size_t>{3, 6}));
  EXPECT_EQ(log->out_of_order_lines, 1u);
  EXPECT_EQ(log->out_of_order_line_numbers, (std::vector<std::size_t>{5}));
  writeText(dir / "junk.csv", "#h\nfoo\n,,,\n");
  auto junk = readEurocImu(dir / "junk.csv");
  ASSERT_FALSE(junk.ok());
  EXPECT_EQ(junk.status().code(), StatusCode::kParseError);

  writeText(dir / "gt.csv", "#h\n1000000000,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0\n1010000000,0,0,nan,1,0,0,0,0,0,0,0,0,0,0,0,0\n");
  auto gt = readEurocGroundTruth(dir / "gt.csv");
  ASSERT_FALSE(gt.ok());
  EXPECT_NE(gt.status().message().find("gt.csv:3"), std::string::npos) << gt.status();

  writeText(dir / "s.yaml", "T_BS:\n  data: [1, 0, 0, 0,\n  0, 1, 0, 0]\n");
  auto y = readEurocSensorYaml(dir / "s.yaml");
  ASSERT_FALSE(y.ok());
  EXPECT_NE(y.status().message().find("s.yaml:2"), std::string::npos) << y.status();
  writeText(dir / "u.yaml", "intrinsics: [1, 2\n");
  EXPECT_FALSE(readEurocSensorYaml(dir / "u.yaml").ok());
}

// Nanosecond stamps are int64: a stamp after 2262 (or before 1677) is clamped, never a signed
// overflow (UBSan in the sanitizer stage), and the streaming writer rejects a second clamped stamp.
TEST(EurocWriter, StampsOutsideInt64NanosecondsAreClamped) {
  ScratchDir dir;
  auto sample = [](double t) {
    ImuSample s;
    s.stamp = t;
    s.acc_imu.z() = 9.8;
    return s;
  };
  // 1e10 s is the year 2286, 2.5e11 s the year 9892; -1e10 s is 1653.
  ASSERT_TRUE(writeEurocImu(dir / "imu.csv", {sample(-1e10), sample(1.5), sample(9223372035.25),
                                              sample(1e10), sample(2.5e11), sample(std::nan(""))})
                  .ok());
  std::ifstream in(dir / "imu.csv");
  std::string line;
  std::vector<std::string> stamps;
  std::getline(in, line);  // header
  while (std::getline(in, line)) stamps.push_back(line.substr(0, line.find(',')));
  EXPECT_EQ(stamps, (std::vector<std::string>{"-9223372036854775808", "1500000000", "9223372035250000000",
                                              "9223372036854775807", "9223372036854775807", "0"}));

  auto w = makeDatasetWriter(DatasetFormat::kEuroc, dir / "seq", test::testRig());
  ASSERT_TRUE(w.ok()) << w.status();
  EXPECT_TRUE((*w)->writeImu(sample(1e10)).ok());
  const Status second = (*w)->writeImu(sample(2e10));
  EXPECT_EQ(second.code(), StatusCode::kInvalidArgument) << second;
}

TEST(Euroc, WriterReaderRoundTrip) {
  ScratchDir dir;
  const SensorRig rig = test::testRig();
  auto w = makeDatasetWriter(DatasetFormat::kEuroc, dir.path(), rig);
  ASSERT_TRUE(w.ok()) << w.status();
  DatasetWriter& writer = **w;
  const double t0 = 1403636580.0;
  for (int i = 0; i <= 30; ++i) {
    const double t = t0 + 0.01 * i;
    ASSERT_TRUE(writer.writeImu(test::imuAt(t)).ok());
    ASSERT_TRUE(writer.writeGroundTruth(t, test::truthPose(t, t0)).ok());
    if (i % 10 == 5) {
      ASSERT_TRUE(writer.writeImage(test::makeImage(t, 64, 48, i)).ok());
    }
    if (i % 10 == 0) {
      ASSERT_TRUE(writer.writeLidar(test::makeSweep(t, 2, 4, 0.1)).ok());
    }
  }
  ASSERT_TRUE(writer.finish().ok());
  EXPECT_EQ(writer.stats().ignored_lidar, 4u);

  auto gt = readEurocGroundTruth(dir / "mav0" / "state_groundtruth_estimate0" / "data.csv");
  ASSERT_TRUE(gt.ok()) << gt.status();
  ASSERT_EQ(gt->size(), 31u);
  for (const auto& g : *gt) EXPECT_LT((g.v_world - test::truthVelocity()).norm(), 1e-6);  // finite differences of a constant velocity

  auto src = open(DatasetFormat::kEuroc, dir.path());
  ASSERT_TRUE(src.ok()) << src.status();
  const SensorRig& r = (*src)->rig();
  test::expectPoseNear(r.T_imu_cam, rig.T_imu_cam, 1e-12, "T_imu_cam via T_BS");
  EXPECT_DOUBLE_EQ(r.camera.fx, rig.camera.fx);
  EXPECT_DOUBLE_EQ(r.camera.k2, rig.camera.k2);
  EXPECT_DOUBLE_EQ(r.camera.p1, rig.camera.p1);
  EXPECT_EQ(r.camera.width, 64);
  EXPECT_DOUBLE_EQ(r.imu_rate_hz, rig.imu_rate_hz);
  EXPECT_DOUBLE_EQ(r.imu_noise.gyro_random_walk, rig.imu_noise.gyro_random_walk);
  int imus = 0, poses = 0, images = 0;
  while (true) {
    auto ev = (*src)->next();
    ASSERT_TRUE(ev.ok()) << ev.status();
    if (!*ev) break;
    if (auto* s = std::get_if<ImuSample>(&**ev)) {
      const ImuSample e = test::imuAt(t0 + 0.01 * imus);
      EXPECT_NEAR(s->stamp, e.stamp, 1e-6);
      EXPECT_EQ(s->acc_imu, e.acc_imu);
      EXPECT_EQ(s->gyro_imu, e.gyro_imu);
      ++imus;
    } else if (auto* g = std::get_if<GroundTruthPose>(&**ev)) {
      test::expectPoseNear(g->T_world_body, test::truthPose(t0 + 0.01 * poses, t0), 1e-12);
      ++poses;
    } else if (auto* f = std::get_if<CameraFrame>(&**ev)) {
      const int i = 10 * images + 5;
      EXPECT_EQ(f->camera_id, 0);
      EXPECT_EQ(f->image.data, test::makeImage(0, 64, 48, i).data);
      EXPECT_NEAR(f->image.stamp, t0 + 0.01 * i, 1e-6);
      ++images;
    }
  }
  EXPECT_EQ(imus, 31);
  EXPECT_EQ(poses, 31);
  EXPECT_EQ(images, haveImageCodecs() ? 3 : 0);
}

// A stereo rig (SensorRig::camera1): the writer adds cam1/ (images, data.csv, sensor.yaml with
// T_BS = T_imu_cam1); open() reports camera1 and T_imu_cam1 and yields both cameras' frames.
// Without camera1, cam1 images are ignored and counted.
TEST(Euroc, StereoWriterReaderRoundTrip) {
  ScratchDir dir;
  SensorRig rig = test::testRig();
  rig.camera1 = rig.camera;
  rig.camera1.fx += 2.5;
  rig.camera1.k1 = -0.05;
  rig.T_imu_cam1 = rig.T_imu_cam * SE3d(SO3d::exp(Eigen::Vector3d(0.001, -0.002, 0.003)), Eigen::Vector3d(0.11, 0.001, 0.0));
  auto w = makeDatasetWriter(DatasetFormat::kEuroc, dir.path(), rig);
  ASSERT_TRUE(w.ok()) << w.status();
  const double t0 = 1403636580.0;
  for (int i = 0; i <= 20; ++i) {
    const double t = t0 + 0.01 * i;
    ASSERT_TRUE((*w)->writeImu(test::imuAt(t)).ok());
    if (i % 10 == 5) {
      ASSERT_TRUE((*w)->writeCameraImage(0, test::makeImage(t, 64, 48, i)).ok());
      ASSERT_TRUE((*w)->writeCameraImage(1, test::makeImage(t, 64, 48, i + 1)).ok());
    }
  }
  ASSERT_TRUE((*w)->finish().ok());
  auto y = readEurocSensorYaml(dir / "mav0" / "cam1" / "sensor.yaml");
  ASSERT_TRUE(y.ok()) << y.status();
  EXPECT_TRUE(y->has_T_BS);
  auto src = open(DatasetFormat::kEuroc, dir.path());
  ASSERT_TRUE(src.ok()) << src.status();
  const SensorRig& r = (*src)->rig();
  test::expectPoseNear(r.T_imu_cam1, rig.T_imu_cam1, 1e-12, "T_imu_cam1 via T_BS");
  EXPECT_DOUBLE_EQ(r.camera1.fx, rig.camera1.fx);
  EXPECT_DOUBLE_EQ(r.camera1.k1, rig.camera1.k1);
  EXPECT_EQ(r.camera1.width, 64);
  int per_cam[2] = {0, 0};
  while (true) {
    auto ev = (*src)->next();
    ASSERT_TRUE(ev.ok()) << ev.status();
    if (!*ev) break;
    if (auto* f = std::get_if<CameraFrame>(&**ev)) {
      ASSERT_TRUE(f->camera_id == 0 || f->camera_id == 1);
      const int i = 10 * per_cam[f->camera_id] + 5;
      EXPECT_EQ(f->image.data, test::makeImage(0, 64, 48, i + f->camera_id).data);
      EXPECT_NEAR(f->image.stamp, t0 + 0.01 * i, 1e-6);
      ++per_cam[f->camera_id];
    }
  }
  EXPECT_EQ(per_cam[0], haveImageCodecs() ? 2 : 0);
  EXPECT_EQ(per_cam[1], haveImageCodecs() ? 2 : 0);

  // Mono rig: cam1 images are counted as ignored, no cam1/ folder.
  ScratchDir mono;
  auto wm = makeDatasetWriter(DatasetFormat::kEuroc, mono.path(), test::testRig());
  ASSERT_TRUE(wm.ok()) << wm.status();
  ASSERT_TRUE((*wm)->writeCameraImage(1, test::makeImage(t0, 64, 48, 1)).ok());
  ASSERT_TRUE((*wm)->finish().ok());
  EXPECT_EQ((*wm)->stats().ignored_images, 1u);
  EXPECT_FALSE(std::filesystem::exists(mono / "mav0" / "cam1"));
}

}  // namespace
}  // namespace lvi::io
