// The examples' shared code: the YAML run configuration (every shipped file parses to what it
// says; bad input is an error naming the key, never an exception), the ground-truth track, the
// summary's numbers against hand-computed ones, and the KITTI flat-folder mapping.
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "lvi_example/kitti_layout.hpp"
#include "lvi_example/run_config.hpp"
#include "lvi_example/summary.hpp"
#include "lvi_test/data.hpp"

namespace {

namespace fs = std::filesystem;
using lvi::StatusCode;
using lvi::example::parseRunConfigYaml;

const fs::path kConfigDir = LVI_EXAMPLE_CONFIG_DIR;

TEST(RunConfigYaml, EveryShippedConfigParsesAndValidates) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(kConfigDir)) {
    if (e.path().extension() != ".yaml") continue;
    auto cfg = lvi::example::loadRunConfigFile(e.path());
    ASSERT_TRUE(cfg.ok()) << e.path() << ": " << cfg.status().toString();
    EXPECT_FALSE(cfg->name.empty()) << e.path();
    ++n;
  }
  EXPECT_GE(n, 5);  // VLP-16, HDL-64E/KITTI, Ouster/MulRan, Livox, EuRoC
}

TEST(RunConfigYaml, ShippedValuesReachTheLibraryStructs) {
  auto vlp = lvi::example::loadRunConfigFile(kConfigDir / "vlp16.yaml");
  ASSERT_TRUE(vlp.ok()) << vlp.status().toString();
  EXPECT_EQ(vlp->lio.preprocess.voxel_size, 0.3);
  EXPECT_EQ(vlp->lio.scan_to_map.point_sigma, 0.1);
  EXPECT_EQ(vlp->lio.preprocess.max_range, 100.0);
  EXPECT_EQ(vlp->lidar_model, "vlp16");
  EXPECT_TRUE(vlp->has_imu_noise);
  EXPECT_FALSE(vlp->has_T_imu_lidar);

  auto kitti = lvi::example::loadRunConfigFile(kConfigDir / "hdl64e_kitti.yaml");
  ASSERT_TRUE(kitti.ok());
  EXPECT_TRUE(kitti->lio.preprocess.kitti_vertical_correction);
  EXPECT_EQ(kitti->lio.preprocess.min_range, 3.0);

  // MulRan's published extrinsic: yaw 179.6654 deg, translation (1.7042, -0.021, 1.8047) m.
  auto mulran = lvi::example::loadRunConfigFile(kConfigDir / "ouster_mulran.yaml");
  ASSERT_TRUE(mulran.ok());
  ASSERT_TRUE(mulran->has_T_imu_lidar);
  EXPECT_NEAR((mulran->lio.T_imu_lidar.translation() - Eigen::Vector3d(1.7042, -0.021, 1.8047)).norm(), 0.0, 1e-12);
  const Eigen::Matrix3d R = mulran->lio.T_imu_lidar.rotationMatrix();
  EXPECT_NEAR(std::atan2(R(1, 0), R(0, 0)) * 180.0 / M_PI, 179.6654, 1e-6);

  // EuRoC: cam0's T_BS row-major; the translation is the last column.
  auto euroc = lvi::example::loadRunConfigFile(kConfigDir / "euroc.yaml");
  ASSERT_TRUE(euroc.ok());
  EXPECT_FALSE(euroc->modules.lidar);
  ASSERT_TRUE(euroc->has_T_imu_cam);
  EXPECT_NEAR((euroc->T_imu_cam.translation() - Eigen::Vector3d(-0.0216401454975, -0.064676986768, 0.00981073058949)).norm(),
              0.0, 1e-12);
}

TEST(RunConfigYaml, EmptyDocumentKeepsTheBase) {
  lvi::example::RunConfig base;
  base.lio.preprocess.voxel_size = 0.77;
  auto cfg = parseRunConfigYaml("", base);
  ASSERT_TRUE(cfg.ok()) << cfg.status().toString();
  EXPECT_EQ(cfg->lio.preprocess.voxel_size, 0.77);
  auto partial = parseRunConfigYaml("map: {voxel_size: 0.25}\n", base);
  ASSERT_TRUE(partial.ok());
  EXPECT_EQ(partial->lio.map.voxel_size, 0.25);
  EXPECT_EQ(partial->lio.preprocess.voxel_size, 0.77);
}

TEST(RunConfigYaml, TransformForms) {
  auto q = parseRunConfigYaml("extrinsics:\n  T_imu_lidar: {translation: [1, 2, 3], quaternion_wxyz: [0, 0, 0, 1]}\n");
  ASSERT_TRUE(q.ok()) << q.status().toString();
  // 180 deg about z maps x to -x.
  EXPECT_NEAR((q->lio.T_imu_lidar.rotationMatrix() * Eigen::Vector3d::UnitX() + Eigen::Vector3d::UnitX()).norm(), 0.0, 1e-12);
  auto rpy = parseRunConfigYaml("extrinsics:\n  T_imu_lidar: {rpy_deg: [0, 0, 90]}\n");
  ASSERT_TRUE(rpy.ok());
  EXPECT_NEAR((rpy->lio.T_imu_lidar.rotationMatrix() * Eigen::Vector3d::UnitX() - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-12);
  auto m12 = parseRunConfigYaml("extrinsics:\n  T_imu_lidar: {matrix: [1,0,0,5, 0,1,0,6, 0,0,1,7]}\n");
  ASSERT_TRUE(m12.ok());
  EXPECT_EQ(m12->lio.T_imu_lidar.translation(), Eigen::Vector3d(5, 6, 7));
}

struct BadCase {
  const char* yaml;
  const char* mentions;  // the message must name this
};

TEST(RunConfigYaml, BadInputIsAnErrorNamingTheKey) {
  const BadCase cases[] = {
      {"registration: {point_sigma: abc}", "registration.point_sigma"},
      {"registration: {point_sigma: .nan}", "registration.point_sigma"},
      {"registration: {point_sigma: -1}", "registration.point_sigma"},
      {"registration: {max_iterations: 2.5}", "registration.max_iterations"},
      {"lidar: {voxl_size: 0.3}", "lidar.voxl_size"},
      {"lidr: {voxel_size: 0.3}", "lidr"},
      {"lidar: {time_mode: sometimes}", "lidar.time_mode"},
      {"lidar: {deskew: maybe}", "lidar.deskew"},
      {"lidar: 3", "lidar"},
      {"imu: {gravity: [0, 0]}", "imu.gravity"},
      {"extrinsics: {T_imu_lidar: {matrix: [1, 2, 3]}}", "extrinsics.T_imu_lidar.matrix"},
      {"extrinsics: {T_imu_lidar: {matrix: [2,0,0,0, 0,1,0,0, 0,0,1,0]}}", "not a rotation"},
      {"extrinsics: {T_imu_lidar: {quaternion_wxyz: [0, 0, 0, 0]}}", "quaternion_wxyz"},
      {"extrinsics: {T_imu_lidar: {rpy_deg: [0,0,0], quaternion_wxyz: [1,0,0,0]}}", "one of"},
      {"modules: {imu: false, lidar: false}", "both off"},
      {"- a\n- b\n", "map of sections"},
      {"map: {voxel_size: [1, 2}", "YAML"},
      {"map: {max_points_per_voxel: 0}", "map.max_points_per_voxel"},
  };
  for (const auto& c : cases) {
    auto cfg = parseRunConfigYaml(c.yaml);
    ASSERT_FALSE(cfg.ok()) << c.yaml;
    EXPECT_NE(cfg.status().message().find(c.mentions), std::string::npos)
        << c.yaml << " -> " << cfg.status().toString();
  }
}

// The camera section: intrinsics (all six numbers, distortion), time offset and the update's
// parameters reach lio.vision; a missing number or a bad model is an error naming the key.
TEST(RunConfigYaml, CameraSection) {
  auto c = parseRunConfigYaml(
      "camera:\n  intrinsics: {width: 752, height: 480, fx: 458.654, fy: 457.296, cx: 367.215, cy: 248.375,\n"
      "               distortion: [-0.2834, 0.0740, 0.00019, 1.76e-05]}\n"
      "  time_offset: 0.004\n  max_points_per_frame: 300\n  photometric_sigma: 6\n  sim_width: 400\n");
  ASSERT_TRUE(c.ok()) << c.status().toString();
  EXPECT_TRUE(c->has_camera_intrinsics);
  EXPECT_TRUE(c->has_camera_time_offset);
  EXPECT_EQ(c->lio.vision.camera.width, 752);
  EXPECT_EQ(c->lio.vision.camera.fx, 458.654);
  EXPECT_EQ(c->lio.vision.camera.model, lvi::vision::DistortionModel::kRadialTangential);
  EXPECT_EQ(c->lio.vision.camera.dist[3], 1.76e-05);
  EXPECT_EQ(c->lio.vision.time_offset, 0.004);
  EXPECT_EQ(c->lio.vision.max_points_per_frame, 300u);
  EXPECT_EQ(c->lio.vision.photometric.sigma, 6.0);
  EXPECT_EQ(c->sim_camera_width, 400);

  auto none = parseRunConfigYaml("camera: {time_offset: 0}\n");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_camera_intrinsics);
  EXPECT_EQ(none->lio.vision.camera.width, 0);  // from the source's calibration later

  const std::pair<const char*, const char*> bad[] = {
      {"camera: {intrinsics: {width: 320, height: 240, fy: 200, cx: 160, cy: 120}}", "camera.intrinsics.fx: missing"},
      {"camera: {intrinsics: {width: 320, height: 240, fx: 200, fy: 200, cx: 160, cy: 120, distortion_model: radtan}}",
       "camera.intrinsics.distortion: missing"},
      {"camera: {intrinsics: {width: 320, height: 240, fx: 200, fy: 200, cx: 160, cy: 120, distortion_model: kb9, distortion: [0, 0, 0, 0]}}",
       "camera.intrinsics.distortion_model"},
      {"camera: {intrinsics: {width: 320, height: 240, fx: -1, fy: 200, cx: 160, cy: 120}}", "camera.intrinsics.fx"},
      {"camera: {focal: 3}", "camera.focal: unknown key"},
      {"camera: {sim_width: 8}", "camera.sim_width"},
  };
  for (const auto& [text, what] : bad) {
    auto r = parseRunConfigYaml(text);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.status().code(), StatusCode::kParseError) << text;
    EXPECT_NE(r.status().message().find(what), std::string::npos) << text << " -> " << r.status().toString();
  }
}

TEST(RunConfigYaml, InvalidCombinationIsReportedByValidate) {
  // Every value is in the schema's range, but the combination is refused by
  // PreprocessConfig::validate (through LioConfig::validate): min_range above max_range.
  auto cfg = parseRunConfigYaml("lidar: {min_range: 50, max_range: 10}");
  ASSERT_FALSE(cfg.ok());
  EXPECT_EQ(cfg.status().code(), StatusCode::kInvalidArgument) << cfg.status().toString();
}

TEST(RunConfigYaml, GarbageNeverThrows) {
  std::mt19937 rng(7);
  const std::string alphabet = "{}[]:,-&*!|>'\"#%@`? \n\tabcxyz0123456789.e+";
  for (int i = 0; i < 2000; ++i) {
    std::string s(static_cast<std::size_t>(rng() % 80), ' ');
    for (char& ch : s) ch = alphabet[rng() % alphabet.size()];
    EXPECT_NO_THROW({ auto r = parseRunConfigYaml(s); (void)r; }) << s;
  }
  std::string deep(5000, '[');
  EXPECT_NO_THROW({ auto r = parseRunConfigYaml(deep); EXPECT_FALSE(r.ok()); });
  EXPECT_FALSE(parseRunConfigYaml(std::string((1 << 20) + 1, ' ')).ok());
}

TEST(RunConfigYaml, MissingFileIsIoError) {
  auto cfg = lvi::example::loadRunConfigFile("/nonexistent/run.yaml");
  ASSERT_FALSE(cfg.ok());
  EXPECT_EQ(cfg.status().code(), StatusCode::kIoError);
}

TEST(GroundTruthTrack, InterpolatesAndRefusesGaps) {
  lvi::example::GroundTruthTrack t;
  t.add(0.0, lvi::SE3d(lvi::SO3d(), Eigen::Vector3d(0, 0, 0)));
  t.add(0.1, lvi::SE3d(lvi::SO3d(), Eigen::Vector3d(1, 0, 0)));
  t.add(1.0, lvi::SE3d(lvi::SO3d(), Eigen::Vector3d(2, 0, 0)));
  t.add(0.5, lvi::SE3d());  // out of order: ignored
  EXPECT_EQ(t.size(), 3u);
  auto mid = t.at(0.025);
  ASSERT_TRUE(mid.has_value());
  EXPECT_NEAR(mid->translation().x(), 0.25, 1e-12);
  EXPECT_FALSE(t.at(0.5).has_value());   // inside a 0.9 s gap
  EXPECT_FALSE(t.at(-0.5).has_value());  // before the track
  EXPECT_TRUE(t.at(1.01).has_value());   // within the extrapolation tolerance
}

TEST(Summary, NumbersFromAKnownRun) {
  // A straight 10 m path; the estimate is the truth shifted by 0.3 m in y and rotated by 90 deg
  // about z as a whole (SE(3) alignment removes both) plus 0.1 m along x at every other frame.
  lvi::example::RunRecord run;
  const lvi::SE3d T_off(lvi::SO3d(Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()))),
                        Eigen::Vector3d(0, 0.3, 0));
  for (int i = 0; i <= 100; ++i) {
    const lvi::SE3d gt(lvi::SO3d(), Eigen::Vector3d(0.1 * i, 0, 0));
    const lvi::SE3d noise(lvi::SO3d(), Eigen::Vector3d(0, (i % 2) ? 0.1 : -0.1, 0));
    run.est.push_back({0.1 * i, T_off * gt * noise});
    run.gt.push_back(gt);
    run.ms.push_back(i < 95 ? 10.0 : 100.0);
  }
  const auto s = lvi::example::summarize(run, "test", "mode");
  EXPECT_EQ(s.frames, 101u);
  EXPECT_DOUBLE_EQ(s.ms_median, 10.0);
  EXPECT_DOUBLE_EQ(s.ms_p95, 100.0);  // rank round(0.95 * 100) = 95
  EXPECT_NEAR(s.gt_length_m, 10.0, 1e-9);
  ASSERT_TRUE(s.ate_rmse_m.has_value());
  EXPECT_NEAR(*s.ate_rmse_m, 0.1, 2e-3);  // ±0.1 m lateral noise
  ASSERT_TRUE(s.rel_t_percent.has_value());
  EXPECT_GT(*s.rel_t_percent, 0.0);
}

TEST(Summary, WritesParseableJson) {
  lvi::example::RunSummary s;
  s.source = "a \"quoted\" source";
  s.frames = 3;
  s.ate_rmse_m = 0.125;
  const fs::path p = fs::temp_directory_path() / "lvi_example_summary_test.json";
  ASSERT_TRUE(lvi::example::writeSummaryJson(p, s).ok());
  std::ifstream in(p);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"ate_rmse_m\": 0.125"), std::string::npos) << text;
  EXPECT_NE(text.find("\"rel_t_percent\": null"), std::string::npos) << text;
  EXPECT_NE(text.find("a \\\"quoted\\\" source"), std::string::npos) << text;
  fs::remove(p);
}

TEST(KittiLayout, FlatSharedFolderIsMapped) {
  const auto dir = LVI_REQUIRE_DATA("kitti_00_first6");
  const fs::path scratch = fs::temp_directory_path() / "lvi_example_kitti_layout_test";
  fs::remove_all(scratch);
  auto layout = lvi::example::resolveKittiLayout(dir, "00", scratch);
  ASSERT_TRUE(layout.ok()) << layout.status().toString();
  EXPECT_TRUE(layout->mapped);
  EXPECT_TRUE(fs::exists(scratch / "sequences/00/velodyne/000005.bin"));
  EXPECT_TRUE(fs::exists(scratch / "sequences/00/calib.txt"));
  EXPECT_TRUE(fs::exists(scratch / "sequences/00/times.txt"));
  EXPECT_TRUE(fs::exists(scratch / "poses/00.txt"));
  // A standard layout is returned as is.
  auto again = lvi::example::resolveKittiLayout(scratch, "00", scratch / "unused");
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->mapped);
  EXPECT_EQ(again->root, scratch);
  fs::remove_all(scratch);
}

TEST(KittiLayout, NotAKittiFolder) {
  const fs::path d = fs::temp_directory_path() / "lvi_example_kitti_empty";
  fs::create_directories(d);
  auto layout = lvi::example::resolveKittiLayout(d, "00", d / "scratch");
  ASSERT_FALSE(layout.ok());
  EXPECT_EQ(layout.status().code(), StatusCode::kNotFound);
  fs::remove_all(d);
}

}  // namespace
