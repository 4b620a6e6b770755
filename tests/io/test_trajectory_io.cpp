// TUM and KITTI trajectory files: round trips, the real files under trajectories/, bad input.
#include <gtest/gtest.h>

#include <random>

#include "io_test_util.hpp"
#include "lvi/io/trajectory_io.hpp"
#include "lvi_test/data.hpp"

namespace lvi::io {
namespace {

using test::ScratchDir;
using test::writeText;

std::vector<StampedPose> randomTrajectory(std::size_t n) {
  std::mt19937 rng(7);
  std::vector<StampedPose> out;
  for (std::size_t i = 0; i < n; ++i) out.push_back({1403636580.0 + 0.005 * i, SE3d::sampleUniform(rng, 100.0)});
  return out;
}

TEST(TumTrajectory, RoundTripIsExact) {
  ScratchDir dir;
  const auto poses = randomTrajectory(50);
  ASSERT_TRUE(writeTumTrajectory(dir / "t.txt", poses).ok());
  auto back = readTumTrajectory(dir / "t.txt");
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ((*back)[i].stamp, poses[i].stamp);
    test::expectPoseNear((*back)[i].T_world_body, poses[i].T_world_body, 1e-12);
  }
}

TEST(KittiPoses, RoundTripWithAndWithoutIndex) {
  ScratchDir dir;
  std::vector<SE3d> poses;
  for (const auto& p : randomTrajectory(20)) poses.push_back(p.T_world_body);
  ASSERT_TRUE(writeKittiPoses(dir / "a.txt", poses).ok());
  std::vector<std::size_t> idx;
  auto back = readKittiPoses(dir / "a.txt", &idx);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->size(), poses.size());
  for (std::size_t i = 0; i < poses.size(); ++i) {
    EXPECT_EQ(idx[i], i);
    test::expectPoseNear((*back)[i], poses[i], 1e-9);
  }
  std::vector<std::size_t> frames;
  for (std::size_t i = 0; i < poses.size(); ++i) frames.push_back(3 * i + 2);
  ASSERT_TRUE(writeKittiPoses(dir / "b.txt", poses, &frames).ok());
  auto back2 = readKittiPoses(dir / "b.txt", &idx);
  ASSERT_TRUE(back2.ok()) << back2.status();
  EXPECT_EQ(idx, frames);
  test::expectPoseNear(back2->back(), poses.back(), 1e-9);
}

TEST(KittiPoses, RealGroundTruthAndEstimates) {
  const auto dir = LVI_REQUIRE_DATA("trajectories");
  std::vector<std::size_t> idx;
  auto gt = readKittiPoses(dir / "kitti_gt" / "00.txt");
  ASSERT_TRUE(gt.ok()) << gt.status();
  EXPECT_EQ(gt->size(), 4541u);
  // Row 2 of 00.txt: "... 2.066324e-03 1.155958e-03 9.999971e-01 8.586941e-01"
  EXPECT_NEAR((*gt)[1].translation().z(), 0.8586941, 1e-7);
  EXPECT_NEAR((*gt)[1].translation().x(), -0.04690294, 1e-8);
  auto times = readTimesFile(dir / "kitti_gt" / "00_times.txt");
  ASSERT_TRUE(times.ok()) << times.status();
  EXPECT_EQ(times->size(), 4541u);
  EXPECT_NEAR((*times)[1], 0.1037359, 1e-9);
  auto stamped = stampPoses(*gt, *times);
  ASSERT_TRUE(stamped.ok());

  auto orb = readKittiPoses(dir / "estimates" / "KITTI_00_ORB.txt");
  ASSERT_TRUE(orb.ok()) << orb.status();
  EXPECT_EQ(orb->size(), 4541u);
  EXPECT_NEAR((*orb)[1].translation().z(), 0.666445315, 1e-9);
  auto sptam = readKittiPoses(dir / "estimates" / "KITTI_00_SPTAM.txt");  // trailing spaces
  ASSERT_TRUE(sptam.ok()) << sptam.status();
  EXPECT_EQ(sptam->size(), 4541u);

  auto ex = readKittiPoses(dir / "estimates" / "kitti_odom_eval_example_0" / "09.txt", &idx);
  ASSERT_TRUE(ex.ok()) << ex.status();
  EXPECT_EQ(ex->size(), 1589u);
  EXPECT_EQ(idx[0], 2u);
  EXPECT_EQ(idx[1], 3u);
}

TEST(TumTrajectory, RealFiles) {
  const auto dir = LVI_REQUIRE_DATA("trajectories/estimates");
  auto gt = readTumTrajectory(dir / "freiburg1_xyz-groundtruth.txt");
  ASSERT_TRUE(gt.ok()) << gt.status();
  EXPECT_EQ(gt->size(), 3000u);  // 3003 lines, 3 comments
  // "1305031098.6659 1.3563 0.6305 1.6380 0.6132 0.5962 -0.3311 -0.3986"
  EXPECT_DOUBLE_EQ(gt->front().stamp, 1305031098.6659);
  EXPECT_DOUBLE_EQ(gt->front().T_world_body.translation().x(), 1.3563);
  const Eigen::Quaterniond q(-0.3986, 0.6132, 0.5962, -0.3311);
  EXPECT_NEAR(std::abs(gt->front().T_world_body.so3().quaternion().dot(q.normalized())), 1.0, 1e-12);
  TrajectoryReadStats st;
  auto v102 = readTumTrajectory(dir / "V102.txt", &st);
  ASSERT_TRUE(v102.ok()) << v102.status();
  EXPECT_EQ(st.dropped_non_increasing, 4u);  // the file repeats 4 stamps (line 433 repeats 432)
  EXPECT_EQ(st.dropped_line_numbers.front(), 433u);
  EXPECT_EQ(v102->size(), 807u - 4u);
  auto orb = readTumTrajectory(dir / "freiburg1_xyz-ORB_kf_mono.txt");
  ASSERT_TRUE(orb.ok()) << orb.status();
  EXPECT_EQ(orb->size(), 32u);
  auto rgbd = readTumTrajectory(dir / "freiburg1_xyz-rgbdslam.txt");
  ASSERT_TRUE(rgbd.ok()) << rgbd.status();
  EXPECT_EQ(rgbd->size(), 788u);
  const auto euroc = LVI_REQUIRE_DATA("euroc_mh01/groundtruth_MH_01_easy_openvins_tum.txt");
  auto eg = readTumTrajectory(euroc);
  ASSERT_TRUE(eg.ok()) << eg.status();
  EXPECT_EQ(eg->size(), 36382u);
}

TEST(TrajectoryBadInput, ErrorsNameFileAndLine) {
  ScratchDir dir;
  {
    // A frame index that is an integer-valued double too large for size_t (found by
    // fuzz_kitti_poses): a ParseError, not undefined behaviour.
    writeText(dir / "huge_index.txt", "1e200 1 0 0 0 0 1 0 0 0 0 1 0\n");
    std::vector<std::size_t> idx;
    auto r = readKittiPoses(dir / "huge_index.txt", &idx);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("frame index"), std::string::npos) << r.status();
  }
  writeText(dir / "short.txt", "# c\n1 0 0 0 0 0 0 1\n2 0 0 0 0 0 1\n");
  auto a = readTumTrajectory(dir / "short.txt");
  ASSERT_FALSE(a.ok());
  EXPECT_EQ(a.status().code(), StatusCode::kParseError);
  EXPECT_NE(a.status().message().find("short.txt:3"), std::string::npos) << a.status();

  writeText(dir / "nan.txt", "1 0 0 0 0 0 0 1\n2 nan 0 0 0 0 0 1\n");
  auto b = readTumTrajectory(dir / "nan.txt");
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.status().message().find("nan.txt:2"), std::string::npos) << b.status();

  writeText(dir / "back.txt", "2 0 0 0 0 0 0 1\n1 0 0 0 0 0 0 1\n3 0 0 0 0 0 0 1\n");
  TrajectoryReadStats st;
  auto c = readTumTrajectory(dir / "back.txt", &st);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->size(), 2u);  // backwards row dropped and counted
  EXPECT_EQ(st.dropped_non_increasing, 1u);
  EXPECT_EQ(st.dropped_line_numbers, std::vector<std::size_t>{2});

  writeText(dir / "zeroq.txt", "1 0 0 0 0 0 0 0\n");
  EXPECT_FALSE(readTumTrajectory(dir / "zeroq.txt").ok());

  writeText(dir / "k11.txt", "1 0 0 0 0 1 0 0 0 0 1\n");
  auto d = readKittiPoses(dir / "k11.txt");
  ASSERT_FALSE(d.ok());
  EXPECT_NE(d.status().message().find("k11.txt:1"), std::string::npos) << d.status();

  writeText(dir / "mixed.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n5 1 0 0 0 0 1 0 0 0 0 1 0\n");
  auto e = readKittiPoses(dir / "mixed.txt");
  ASSERT_FALSE(e.ok());
  EXPECT_NE(e.status().message().find("mixed.txt:2"), std::string::npos) << e.status();

  writeText(dir / "times.txt", "0.0\n0.1\n0.1\n");
  auto f = readTimesFile(dir / "times.txt");
  ASSERT_FALSE(f.ok());
  EXPECT_NE(f.status().message().find("times.txt:3"), std::string::npos) << f.status();

  auto g = readTumTrajectory(dir / "missing.txt");
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace lvi::io
