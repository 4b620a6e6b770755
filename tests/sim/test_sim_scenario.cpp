// Named scenarios: each builds, is deterministic from its seed, has the advertised shape (length,
// revisits, degeneracy, extent), keeps the vehicle on the ground and out of buildings, and bad
// input gives a clear Status.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "lvi/sim/scenario.hpp"
#include "lvi_test/data.hpp"

namespace lvi::sim {
namespace {

double pathLength(const Trajectory& tr) {
  double len = 0.0;
  for (double t = tr.tStart(); t < tr.tEnd(); t += 0.05) len += tr.v_world(t).norm() * 0.05;
  return len;
}

// Smallest distance between two poses at least `gap` seconds apart (a revisit: a loop).
double closestRevisit(const Trajectory& tr, double gap) {
  std::vector<std::pair<double, Eigen::Vector3d>> p;
  for (double t = tr.tStart(); t <= tr.tEnd(); t += 0.5) p.emplace_back(t, tr.T_world_imu(t).translation());
  double best = 1e9;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j)
      if (p[j].first - p[i].first > gap) best = std::min(best, (p[j].second - p[i].second).norm());
  return best;
}

TEST(Scenario, EveryNamedScenarioBuilds) {
  for (const std::string& name : scenarioNames()) {
    if (name == "from_trajectory") continue;  // needs a file (tested below)
    ScenarioOptions o;
    o.duration = 5.0;
    auto s = makeScenario(name, o);
    ASSERT_TRUE(s.ok()) << name << ": " << s.status();
    EXPECT_EQ(s->name, name);
    EXPECT_FALSE(s->description.empty());
    ASSERT_TRUE(s->world && s->world->isBuilt()) << name;
    EXPECT_GT(s->world->numPrimitives(), 5u) << name;
    ASSERT_TRUE(s->trajectory) << name;
    EXPECT_NEAR(s->duration(), 5.0, 1e-12) << name;
    EXPECT_TRUE(s->sensors.validate().ok()) << name;
    // Non-identity extrinsics.
    EXPECT_GT(s->sensors.T_imu_lidar.translation().norm(), 0.05) << name;
    EXPECT_GT(s->sensors.T_imu_lidar.so3().log().norm(), 1e-3) << name;
    EXPECT_GT(s->sensors.T_imu_cam.translation().norm(), 0.05) << name;
    EXPECT_GE(s->sensors.camera_rate_hz, 10.0);
    EXPECT_LE(s->sensors.camera_rate_hz, 30.0);
    EXPECT_GE(s->sensors.imu.rate_hz, 100.0);
    EXPECT_LE(s->sensors.imu.rate_hz, 400.0);
    // The sensor poses are the body pose times the extrinsics.
    const double t = s->t_start + 2.0;
    EXPECT_TRUE(s->T_world_lidar(t).isApprox(s->T_world_imu(t) * s->sensors.T_imu_lidar, 1e-12));
    EXPECT_TRUE(s->T_world_cam(t).isApprox(s->T_world_imu(t) * s->sensors.T_imu_cam, 1e-12));
  }
}

TEST(Scenario, ParkingIsSmallAndShort) {
  auto s = makeScenario("parking");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_GE(s->duration(), 20.0);
  EXPECT_LE(s->duration(), 30.0);
  EXPECT_LE(s->sensors.camera.width, 320);
  EXPECT_LT(closestRevisit(*s->trajectory, 15.0), 1.0);  // the lap closes
}

TEST(Scenario, CampusIsAKilometreWithLoops) {
  auto s = makeScenario("campus");
  ASSERT_TRUE(s.ok()) << s.status();
  const double len = pathLength(*s->trajectory);
  EXPECT_GT(len, 850.0);
  EXPECT_LT(len, 1200.0);
  EXPECT_LT(closestRevisit(*s->trajectory, 30.0), 1.0);
  // The hill gives pitch.
  double max_pitch = 0.0;
  for (double t = s->t_start; t < s->t_end; t += 0.1)
    max_pitch = std::max(max_pitch, std::abs(eulerZYX(s->T_world_imu(t).rotationMatrix())[1]));
  EXPECT_GT(max_pitch, 0.02);
  EXPECT_LT(max_pitch, 0.15);
}

TEST(Scenario, TunnelSpansAboutTwelveHundredByNinetyMetres) {
  auto s = makeScenario("tunnel");
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_GT(pathLength(*s->trajectory), 1000.0);
  Eigen::AlignedBox3d b;
  for (double t = s->t_start; t <= s->t_end; t += 0.5) b.extend(s->T_world_imu(t).translation());
  EXPECT_GT(b.sizes().x(), 1100.0);
  EXPECT_GT(b.sizes().y(), 60.0);
  EXPECT_LT(b.sizes().y(), 100.0);
  // Inside the tunnel: walls within 7 m on both sides everywhere.
  for (double t = s->t_start; t <= s->t_end; t += 5.0) {
    const SE3d T = s->T_world_imu(t);
    for (double side : {-1.0, 1.0}) {
      const auto hit = s->world->raycast(T.translation(), T.so3() * Eigen::Vector3d(0, side, 0), 50.0);
      ASSERT_TRUE(hit.has_value()) << "t = " << t;
      EXPECT_LT(hit->range, 7.5) << "t = " << t;
    }
  }
}

// Revisit events of a trajectory: maximal runs of poses (every `step` metres of travel) that come
// within `radius` of a pose at least `gap` seconds older; runs shorter than `min_length` metres
// (a crossing of an old junction) are not counted.
int revisitEvents(const Scenario& sc, double step, double radius, double gap, double min_length) {
  const Trajectory& tr = *sc.trajectory;
  std::vector<std::pair<double, Eigen::Vector3d>> p;
  double travelled = step;
  Eigen::Vector3d last = tr.T_world_imu(tr.tStart()).translation();
  for (double t = sc.t_start; t <= sc.t_end; t += 0.05) {
    const Eigen::Vector3d x = tr.T_world_imu(t).translation();
    travelled += (x - last).norm();
    last = x;
    if (travelled < step) continue;
    travelled = 0.0;
    p.emplace_back(t, x);
  }
  int events = 0;
  std::size_t run = 0;
  for (std::size_t i = 0; i <= p.size(); ++i) {
    bool revisit = false;
    for (std::size_t j = 0; i < p.size() && j < i && !revisit; ++j)
      revisit = p[i].first - p[j].first > gap && (p[i].second - p[j].second).norm() < radius;
    if (revisit) { ++run; continue; }
    if (static_cast<double>(run) * step >= min_length) ++events;
    run = 0;
  }
  return events;
}

TEST(Scenario, TunnelLoopRevisitsItsGalleriesSevenTimes) {
  auto s = makeScenario("tunnel_loop");
  ASSERT_TRUE(s.ok()) << s.status();
  const double len = pathLength(*s->trajectory);
  EXPECT_GT(len, 2300.0);
  EXPECT_LT(len, 2800.0);
  // The outer ring (1.38 km) first: no revisit in the first 200 s.
  ScenarioOptions first;
  first.duration = 200.0;
  auto ring = makeScenario("tunnel_loop", first);
  ASSERT_TRUE(ring.ok()) << ring.status();
  EXPECT_EQ(revisitEvents(*ring, 2.0, 3.0, 60.0, 10.0), 0);
  // Then the zig-zag: 7 revisits of ~85 m (gap 60 s = 360 m of travel), each ≥ 50 m long.
  EXPECT_EQ(revisitEvents(*s, 2.0, 3.0, 60.0, 10.0), 7);
  EXPECT_EQ(revisitEvents(*s, 2.0, 3.0, 60.0, 50.0), 7);
  // A tunnel everywhere: a ceiling above, walls within 7.5 m on both sides (in a junction, the
  // wall across the opening of a cross-gallery is 96 m away: at least one side), never a ray
  // along the horizon escaping beyond 100 m except along a gallery's axis, and no obstacle on
  // the path.
  int both_walls = 0, samples = 0;
  for (double t = s->t_start; t <= s->t_end; t += 2.0) {
    const SE3d T = s->T_world_imu(t);
    const Eigen::Vector3d p = T.translation();
    const auto roof = s->world->raycast(p, Eigen::Vector3d::UnitZ(), 50.0);
    ASSERT_TRUE(roof.has_value()) << "t = " << t;
    EXPECT_NEAR(roof->range, 7.0 - 0.9, 0.2) << "t = " << t;
    int near = 0;
    for (double side : {-1.0, 1.0}) {
      const auto hit = s->world->raycast(p, T.so3() * Eigen::Vector3d(0, side, 0), 150.0);
      ASSERT_TRUE(hit.has_value()) << "t = " << t;  // closed everywhere: a far wall at worst
      if (hit->range < 7.5) ++near;
    }
    EXPECT_GE(near, 1) << "t = " << t;
    both_walls += near == 2;
    ++samples;
    EXPECT_GT(s->world->distanceToSurface(p), 0.8) << "t = " << t;
  }
  EXPECT_GT(both_walls, 0.75 * samples);
  // Deterministic: the same options give the same world and trajectory.
  auto again = makeScenario("tunnel_loop");
  ASSERT_TRUE(again.ok());
  ASSERT_EQ(again->world->numPrimitives(), s->world->numPrimitives());
  for (std::size_t i = 0; i < s->world->numPrimitives(); ++i)
    EXPECT_EQ(again->world->primitive(static_cast<int>(i)).center,
              s->world->primitive(static_cast<int>(i)).center);
  EXPECT_EQ(again->T_world_imu(300.0).translation(), s->T_world_imu(300.0).translation());
}

TEST(Scenario, CorridorIsDegenerateAlongItsAxis) {
  auto s = makeScenario("corridor");
  ASSERT_TRUE(s.ok()) << s.status();
  const double max_range = s->sensors.lidar.max_range_m;
  for (double t = s->t_start; t <= s->t_end; t += 10.0) {
    const Eigen::Vector3d p = s->T_world_lidar(t).translation();
    // Looking along the axis, no surface within LiDAR range.
    for (double dir : {-1.0, 1.0}) {
      const auto hit = s->world->raycast(p, Eigen::Vector3d(dir, 0, 0), max_range);
      EXPECT_FALSE(hit.has_value()) << "t = " << t;
    }
    const auto wall = s->world->raycast(p, Eigen::Vector3d(0, 1, 0), max_range);
    ASSERT_TRUE(wall.has_value());
    EXPECT_LT(wall->range, 3.0);
  }
}

TEST(Scenario, VehiclesDriveOnTheGround) {
  for (const std::string name : {"parking", "campus"}) {
    auto s = makeScenario(name);
    ASSERT_TRUE(s.ok()) << s.status();
    for (double t = s->t_start; t <= s->t_end; t += 1.0) {
      const Eigen::Vector3d p = s->T_world_imu(t).translation();
      const auto hit = s->world->raycast(p, -Eigen::Vector3d::UnitZ(), 10.0);
      ASSERT_TRUE(hit.has_value()) << name << " t = " << t;
      EXPECT_NEAR(hit->range, name == std::string("parking") ? 0.8 : 0.9, 0.06)
          << name << " t = " << t;
      // Nothing closer than the ground around the vehicle (no driving through objects).
      EXPECT_GT(s->world->distanceToSurface(p), 0.7) << name << " t = " << t;
    }
  }
}

TEST(Scenario, SameSeedSameWorldOtherSeedDiffers) {
  ScenarioOptions a, b;
  a.duration = b.duration = 2.0;
  b.seed = a.seed + 1;
  auto s1 = makeScenario("campus", a), s2 = makeScenario("campus", a), s3 = makeScenario("campus", b);
  ASSERT_TRUE(s1.ok() && s2.ok() && s3.ok());
  ASSERT_EQ(s1->world->numPrimitives(), s2->world->numPrimitives());
  bool differs = s1->world->numPrimitives() != s3->world->numPrimitives();
  for (std::size_t i = 0; i < s1->world->numPrimitives(); ++i) {
    const auto id = static_cast<int>(i);
    EXPECT_EQ(s1->world->primitive(id).center, s2->world->primitive(id).center);
    EXPECT_EQ(s1->world->primitive(id).half_size, s2->world->primitive(id).half_size);
    if (!differs && i < s3->world->numPrimitives())
      differs = s1->world->primitive(id).half_size != s3->world->primitive(id).half_size;
  }
  EXPECT_TRUE(differs);
}

TEST(Scenario, OptionsOverrideTheSensors) {
  ScenarioOptions o;
  o.duration = 3.0;
  o.lidar = "os1_128";
  o.imu_rate_hz = 400.0;
  o.camera_rate_hz = 30.0;
  o.camera_width = 160;
  o.noise_free = true;
  o.camera_time_offset = 0.01;
  auto s = makeScenario("parking", o);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->sensors.lidar.name, LidarModel::os1_128().name);
  EXPECT_EQ(s->sensors.lidar.numRings(), 128u);
  EXPECT_EQ(s->sensors.imu.rate_hz, 400.0);
  EXPECT_EQ(s->sensors.camera_rate_hz, 30.0);
  EXPECT_EQ(s->sensors.camera.width, 160);
  EXPECT_EQ(s->sensors.camera.height, 120);
  EXPECT_TRUE(s->sensors.imu.noise.isNoiseFree());
  EXPECT_EQ(s->sensors.lidar.range_noise_sigma_m, 0.0);
  EXPECT_EQ(s->sensors.render.noise_sigma, 0.0);
  EXPECT_EQ(s->sensors.camera_time_offset, 0.01);
}

TEST(Scenario, BadInputGivesClearStatus) {
  auto unknown = makeScenario("parkinglot");
  ASSERT_FALSE(unknown.ok());
  EXPECT_EQ(unknown.status().code(), StatusCode::kNotFound);
  EXPECT_NE(unknown.status().message().find("parkinglot"), std::string::npos);
  EXPECT_NE(unknown.status().message().find("campus"), std::string::npos);  // lists known ones

  auto no_path = makeScenario("from_trajectory");
  ASSERT_FALSE(no_path.ok());
  EXPECT_EQ(no_path.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(no_path.status().message().find("trajectory_path"), std::string::npos);

  ScenarioOptions o;
  o.trajectory_path = "/nonexistent/poses.txt";
  auto missing = makeScenario("from_trajectory", o);
  ASSERT_FALSE(missing.ok());
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("/nonexistent/poses.txt"), std::string::npos);

  ScenarioOptions bad;
  bad.lidar = "velodyne128";
  EXPECT_EQ(makeScenario("parking", bad).status().code(), StatusCode::kNotFound);
  bad = {};
  bad.duration = -1.0;
  EXPECT_EQ(makeScenario("parking", bad).status().code(), StatusCode::kInvalidArgument);
  bad = {};
  bad.duration = NAN;
  EXPECT_EQ(makeScenario("parking", bad).status().code(), StatusCode::kInvalidArgument);
}

TEST(Scenario, FromKittiTrajectoryDrivesThroughACity) {
  const auto path = LVI_REQUIRE_DATA("trajectories/kitti_gt/00.txt");
  ScenarioOptions o;
  o.trajectory_path = path.string();
  o.duration = 60.0;
  auto s = makeScenario("from_trajectory", o);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_NEAR(s->duration(), 60.0, 1e-9);
  EXPECT_GT(s->world->numPrimitives(), 100u);
  for (double t = s->t_start; t <= s->t_end; t += 2.0) {
    const Eigen::Vector3d p = s->T_world_imu(t).translation();
    const auto road = s->world->raycast(p, -Eigen::Vector3d::UnitZ(), 10.0);
    ASSERT_TRUE(road.has_value()) << "t = " << t;
    EXPECT_NEAR(road->range, 1.65, 0.15) << "the road does not follow the path at t = " << t;
    EXPECT_GT(s->world->distanceToSurface(p), 1.4) << "t = " << t;
  }
}

}  // namespace
}  // namespace lvi::sim
