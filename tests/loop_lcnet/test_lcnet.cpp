// LC-Net detector: the C++ (OpenCV DNN) outputs equal PyTorch's on the stored reference sample,
// yaw recovery, overlap on simulator scans, bad model files, database save/load.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "lvi/loop/lcnet_detector.hpp"
#include "lvi/loop/polar_bev.hpp"
#include "lvi/sim/lidar_model.hpp"
#include "lvi/sim/scenario.hpp"

namespace lvi::loop {
namespace {

namespace fs = std::filesystem;

std::vector<float> readF32(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::vector<float> v;
  if (!f) return v;
  f.seekg(0, std::ios::end);
  v.resize(static_cast<std::size_t>(f.tellg()) / sizeof(float));
  f.seekg(0);
  f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
  return v;
}

std::unique_ptr<LcNetDetector> makeDetector(LcNetConfig cfg = {}) {
  auto d = LcNetDetector::create(cfg);
  EXPECT_TRUE(d.ok()) << d.status().toString();
  return d.ok() ? std::move(d).value() : nullptr;
}

double wrapAngle(double a) { return std::remainder(a, 2.0 * M_PI); }

// Deskewed sweeps of the campus scenario (default seed: the evaluation world, never trained on).
class CampusScans {
 public:
  CampusScans() {
    auto sc = sim::makeScenario("campus");
    EXPECT_TRUE(sc.ok()) << sc.status().toString();
    scenario_ = std::make_shared<sim::Scenario>(*sc);
    auto l = sim::LidarSimulator::create(scenario_->sensors.lidar);
    EXPECT_TRUE(l.ok());
    lidar_ = std::make_unique<sim::LidarSimulator>(std::move(l).value());
  }
  SE3d pose(double t) const { return scenario_->T_world_lidar(scenario_->t_start + t); }
  PointCloud scan(double t, std::uint64_t seed = 1) const {
    const SE3d T = pose(t);
    std::mt19937_64 rng(seed);
    return lidar_->simulate(*scenario_->world, [T](double) { return T; }, scenario_->t_start + t, &rng);
  }

 private:
  std::shared_ptr<sim::Scenario> scenario_;
  std::unique_ptr<sim::LidarSimulator> lidar_;
};

PointCloud rotateZ(const PointCloud& c, double yaw) {
  PointCloud out = c;
  const Eigen::Matrix3f R = Eigen::AngleAxisf(static_cast<float>(yaw), Eigen::Vector3f::UnitZ()).toRotationMatrix();
  for (auto& p : out) p.p = R * p.p;
  return out;
}

TEST(LcNetModel, OnnxOutputsMatchPyTorchReference) {
  auto det = makeDetector();
  ASSERT_TRUE(det);
  const fs::path ref = fs::path(defaultLcNetModelDir()) / "reference";
  const auto bev = readF32(ref / "bev_pair.f32");
  const auto local = readF32(ref / "local_pair.f32");
  const auto global = readF32(ref / "global_pair.f32");
  const auto head = readF32(ref / "head_out.f32");
  const std::size_t n_in = det->config().projection.size();
  const std::size_t n_l = det->localChannels() * det->localWidth(), n_g = det->globalDim();
  ASSERT_EQ(bev.size(), 2 * n_in) << "reference sample missing or of another size: " << ref;
  ASSERT_EQ(local.size(), 2 * n_l);
  ASSERT_EQ(global.size(), 2 * n_g);
  ASSERT_EQ(head.size(), 3u);
  LcNetDescriptor d[2];
  for (int k = 0; k < 2; ++k) {
    const std::vector<float> img(bev.begin() + k * n_in, bev.begin() + (k + 1) * n_in);
    auto raw = det->describeImage(img, /*raw=*/true);
    ASSERT_TRUE(raw.ok()) << raw.status().toString();
    for (std::size_t i = 0; i < n_l; ++i) ASSERT_NEAR(raw->local[i], local[k * n_l + i], 1e-4f) << "local " << i;
    for (std::size_t i = 0; i < n_g; ++i) ASSERT_NEAR(raw->global[i], global[k * n_g + i], 1e-4f) << "global " << i;
    auto norm = det->describeImage(img);
    ASSERT_TRUE(norm.ok());
    d[k] = *norm;
  }
  auto s = det->compare(d[0], d[1]);
  ASSERT_TRUE(s.ok()) << s.status().toString();
  EXPECT_NEAR(s->logit, head[0], 1e-4);
  EXPECT_NEAR(s->cos_yaw, head[1], 1e-4);
  EXPECT_NEAR(s->sin_yaw, head[2], 1e-4);
  EXPECT_NEAR(s->yaw, std::atan2(head[2], head[1]), 1e-3);
}

TEST(LcNetDetector, RecoversYawOfRotatedScan) {
  auto det = makeDetector();
  ASSERT_TRUE(det);
  CampusScans campus;
  for (double t : {12.0, 47.0}) {
    const PointCloud base = campus.scan(t);
    auto d0 = det->describe(base);
    ASSERT_TRUE(d0.ok()) << d0.status().toString();
    for (double deg : {25.0, 100.0, -140.0, 180.0}) {
      const double theta = deg * M_PI / 180.0;
      auto dq = det->describe(rotateZ(base, theta));  // p_query = Rz(θ) p_candidate
      ASSERT_TRUE(dq.ok());
      auto s = det->compare(*dq, *d0);
      ASSERT_TRUE(s.ok());
      // yaw takes query to candidate coordinates: −θ. Tolerance: 3 input sectors (9°).
      EXPECT_LT(std::abs(wrapAngle(s->yaw + theta)), 9.0 * M_PI / 180.0)
          << "t " << t << " s, rotation " << deg << " deg, estimated " << s->yaw * 180.0 / M_PI;
      EXPECT_GT(s->overlap, 0.5) << "rotated copy of the same scan, t " << t << ", " << deg << " deg";
    }
  }
}

TEST(LcNetDetector, OverlapHighForSamePlaceLowForFarPlaces) {
  auto det = makeDetector();
  ASSERT_TRUE(det);
  CampusScans campus;
  int same_hi = 0, far_lo = 0, n_same = 0, n_far = 0;
  for (double t : {8.0, 30.0, 55.0, 80.0, 110.0}) {
    auto a = det->describe(campus.scan(t, 1));
    // Same place: 0.2 s later (≈ 1–2 m), another noise draw, rotated by 70°.
    auto b = det->describe(rotateZ(campus.scan(t + 0.2, 2), 70.0 * M_PI / 180.0));
    ASSERT_TRUE(a.ok() && b.ok());
    ASSERT_LT((campus.pose(t).translation() - campus.pose(t + 0.2).translation()).norm(), 4.0);
    auto s = det->compare(*a, *b);
    ASSERT_TRUE(s.ok());
    ++n_same;
    same_hi += s->overlap > 0.5;
    for (double u : {8.0, 30.0, 55.0, 80.0, 110.0}) {
      if ((campus.pose(t).translation() - campus.pose(u).translation()).norm() < 30.0) continue;
      auto c = det->describe(campus.scan(u, 3));
      ASSERT_TRUE(c.ok());
      auto f = det->compare(*a, *c);
      ASSERT_TRUE(f.ok());
      ++n_far;
      far_lo += f->overlap < 0.5;
      EXPECT_LT(f->overlap, s->overlap) << "far place scored above the same place, t " << t << " u " << u;
    }
  }
  ASSERT_GT(n_far, 5);
  EXPECT_EQ(same_hi, n_same) << "same-place pairs with overlap > 0.5";
  EXPECT_GE(far_lo, n_far - 1) << "far pairs (> 30 m) with overlap < 0.5, of " << n_far;
}

TEST(LcNetDetector, MissingOrCorruptModelIsAnError) {
  LcNetConfig cfg;
  cfg.encoder_path = "/nonexistent/lcnet_encoder.onnx";
  auto d = LcNetDetector::create(cfg);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), StatusCode::kIoError);
  EXPECT_NE(d.status().message().find("/nonexistent/lcnet_encoder.onnx"), std::string::npos);

  const fs::path dir = fs::temp_directory_path() / "lvi_test_lcnet_models";
  fs::create_directories(dir);
  // Random bytes.
  {
    std::ofstream f(dir / "garbage.onnx", std::ios::binary);
    std::mt19937 rng(3);
    for (int i = 0; i < 4096; ++i) f.put(static_cast<char>(rng() & 0xff));
  }
  cfg = {};
  cfg.encoder_path = (dir / "garbage.onnx").string();
  d = LcNetDetector::create(cfg);
  ASSERT_FALSE(d.ok());
  EXPECT_FALSE(d.status().message().empty());
  // The real encoder, truncated to half.
  {
    std::ifstream in(fs::path(defaultLcNetModelDir()) / "lcnet_encoder.onnx", std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 1000u);
    std::ofstream f(dir / "truncated.onnx", std::ios::binary);
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  cfg.encoder_path = (dir / "truncated.onnx").string();
  EXPECT_FALSE(LcNetDetector::create(cfg).ok());
  // Empty file.
  { std::ofstream f(dir / "empty.onnx"); }
  cfg.encoder_path = (dir / "empty.onnx").string();
  EXPECT_FALSE(LcNetDetector::create(cfg).ok());
  // Encoder and head swapped.
  cfg = {};
  cfg.encoder_path = defaultLcNetModelDir() + "/lcnet_head.onnx";
  cfg.head_path = defaultLcNetModelDir() + "/lcnet_encoder.onnx";
  EXPECT_FALSE(LcNetDetector::create(cfg).ok());
  // A projection the model was not trained on.
  cfg = {};
  cfg.projection.sectors = 90;
  d = LcNetDetector::create(cfg);
  ASSERT_FALSE(d.ok());
  EXPECT_EQ(d.status().code(), StatusCode::kFailedPrecondition);
  // Bad config.
  cfg = {};
  cfg.retrieval_candidates = 0;
  EXPECT_EQ(LcNetDetector::create(cfg).status().code(), StatusCode::kInvalidArgument);
  fs::remove_all(dir);
}

TEST(LcNetDetector, EmptyCloudIsRefused) {
  auto det = makeDetector();
  ASSERT_TRUE(det);
  PointCloud empty;
  LoopKeyframe kf;
  kf.id = 1;
  kf.cloud = &empty;
  EXPECT_EQ(det->addKeyframe(kf).code(), StatusCode::kInvalidArgument);
  EXPECT_FALSE(det->query(kf, {}).ok());
  kf.cloud = nullptr;
  EXPECT_FALSE(det->addKeyframe(kf).ok());
  EXPECT_EQ(det->size(), 0u);
}

TEST(LcNetDetector, FindsRevisitAndSaveLoadRoundTrip) {
  auto det = makeDetector();
  ASSERT_TRUE(det);
  CampusScans campus;
  std::vector<PointCloud> clouds;
  for (int i = 0; i < 30; ++i) {
    clouds.push_back(campus.scan(2.0 + 3.0 * i));
    LoopKeyframe kf;
    kf.id = static_cast<KeyframeId>(10 + i);
    kf.stamp = 3.0 * i;
    kf.T_world_lidar = campus.pose(2.0 + 3.0 * i);
    kf.cloud = &clouds.back();
    ASSERT_TRUE(det->addKeyframe(kf).ok());
  }
  LoopKeyframe dup;
  dup.id = 5;  // not increasing
  dup.cloud = &clouds[0];
  EXPECT_FALSE(det->addKeyframe(dup).ok());
  ASSERT_EQ(det->size(), 30u);

  // Query: a new noise draw of keyframe 7's place, rotated; nothing excluded.
  const PointCloud q = rotateZ(campus.scan(2.0 + 3.0 * 7, 99), 0.8);
  LoopKeyframe qk;
  qk.id = 1000;
  qk.stamp = 1000.0;
  qk.cloud = &q;
  LoopQueryOptions opt;
  opt.exclude_recent_keyframes = 0;
  opt.exclude_recent_seconds = 0.0;
  opt.max_candidates = 3;
  auto c1 = det->query(qk, opt);
  ASSERT_TRUE(c1.ok()) << c1.status().toString();
  ASSERT_FALSE(c1->empty());
  EXPECT_EQ((*c1)[0].match_id, 17u);
  EXPECT_LT(std::abs(wrapAngle((*c1)[0].yaw + 0.8)), 0.15);
  for (std::size_t i = 1; i < c1->size(); ++i) EXPECT_LE((*c1)[i].score, (*c1)[i - 1].score);
  // Exclusion: the last 25 keyframes (ids 15..39) cannot be returned.
  opt.exclude_recent_keyframes = 25;
  auto cx = det->query(qk, opt);
  ASSERT_TRUE(cx.ok());
  for (const auto& c : *cx) EXPECT_LT(c.match_id, 15u);

  opt.exclude_recent_keyframes = 0;
  std::vector<std::uint8_t> blob;
  ASSERT_TRUE(det->save(&blob).ok());
  auto det2 = makeDetector();
  ASSERT_TRUE(det2);
  ASSERT_TRUE(det2->load(blob).ok());
  EXPECT_EQ(det2->size(), 30u);
  auto c2 = det2->query(qk, opt);
  ASSERT_TRUE(c2.ok());
  ASSERT_EQ(c2->size(), c1->size());
  for (std::size_t i = 0; i < c1->size(); ++i) {
    EXPECT_EQ((*c2)[i].match_id, (*c1)[i].match_id);
    EXPECT_DOUBLE_EQ((*c2)[i].score, (*c1)[i].score);
    EXPECT_DOUBLE_EQ((*c2)[i].yaw, (*c1)[i].yaw);
  }
  std::vector<std::uint8_t> blob2;
  ASSERT_TRUE(det2->save(&blob2).ok());
  EXPECT_EQ(blob2, blob);

  // Corrupt blobs: DataLoss (or another error), and the database is left as it was.
  auto bad = blob;
  bad.resize(bad.size() - 7);
  EXPECT_EQ(det2->load(bad).code(), StatusCode::kDataLoss);
  bad = blob;
  bad[0] = 'X';
  EXPECT_FALSE(det2->load(bad).ok());
  bad = blob;
  bad.push_back(0);
  EXPECT_FALSE(det2->load(bad).ok());
  EXPECT_FALSE(det2->load({}).ok());
  EXPECT_EQ(det2->size(), 30u);
  det2->clear();
  EXPECT_EQ(det2->size(), 0u);
}

TEST(PolarBev, YawIsAColumnShiftAndBadInputIsRefused) {
  PolarBevConfig cfg;
  CampusScans campus;
  const PointCloud c = campus.scan(20.0);
  const double step = 2.0 * M_PI / cfg.sectors;
  // The simulated firings fall exactly on the 3° sector edges: nudge both off them by 0.1°.
  const double nudge = 0.1 * M_PI / 180.0;
  auto a = projectPolarBev(rotateZ(c, nudge), cfg);
  // A further rotation by exactly 5 sectors shifts the columns by 5.
  auto b = projectPolarBev(rotateZ(c, nudge + 5 * step), cfg);
  ASSERT_TRUE(a.ok() && b.ok());
  std::size_t same = 0, total = 0;
  for (int ch = 0; ch < 2; ++ch)
    for (int r = 0; r < cfg.rings; ++r)
      for (int s = 0; s < cfg.sectors; ++s) {
        const float va = (*a)[(ch * cfg.rings + r) * cfg.sectors + s];
        const float vb = (*b)[(ch * cfg.rings + r) * cfg.sectors + (s + 5) % cfg.sectors];
        if (va == 0.0f && vb == 0.0f) continue;
        ++total;
        same += std::abs(va - vb) < 1e-5f;
      }
  ASSERT_GT(total, 100u);
  EXPECT_GT(static_cast<double>(same) / total, 0.99);
  for (float v : *a) ASSERT_TRUE(v >= 0.0f && v <= 1.0f);
  EXPECT_FALSE(projectPolarBev(PointCloud{}, cfg).ok());
  PointCloud far;
  LidarPoint p;
  p.p = Eigen::Vector3f(500.0f, 0.0f, 0.0f);
  far.push_back(p);
  EXPECT_FALSE(projectPolarBev(far, cfg).ok());
  cfg.rings = 0;
  EXPECT_FALSE(projectPolarBev(c, cfg).ok());
}

}  // namespace
}  // namespace lvi::loop
