#include "lvi/sim/scenario.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <unordered_map>
#include <utility>

#include "lvi/sim/random.hpp"

namespace lvi::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

SE3d pose(double x, double y, double z, double yaw = 0.0, double pitch = 0.0, double roll = 0.0) {
  return SE3d(SO3d(Eigen::Quaterniond(EulerTrajectory::rotation(yaw, pitch, roll))),
              Eigen::Vector3d(x, y, z));
}

// R_imu_cam of a forward-looking camera: cam x (right) = imu −y, cam y (down) = imu −z,
// cam z (forward) = imu x.
Eigen::Matrix3d forwardCameraRotation() {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return R;
}

// A camera looking forward from the IMU, tilted down by `tilt_down` [rad], with a small
// mounting error, offset t_imu_cam.
SE3d forwardCamera(double tilt_down, const Eigen::Vector3d& t_imu_cam) {
  const Eigen::Matrix3d tilt =
      Eigen::AngleAxisd(-tilt_down, Eigen::Vector3d::UnitX()).toRotationMatrix();
  const Eigen::Matrix3d R = EulerTrajectory::rotation(-0.8 * kDeg, 0.4 * kDeg, 0.3 * kDeg) *
                            forwardCameraRotation() * tilt;
  return SE3d(SO3d(Eigen::Quaterniond(R)), t_imu_cam);
}

vision::CameraIntrinsics cameraOfWidth(int width) {
  const int height = width * 3 / 4;
  const double f = 0.6 * width;  // ≈ 80° horizontal field of view
  vision::CameraIntrinsics c = vision::CameraIntrinsics::pinhole(
      width, height, f, f, 0.5 * (width - 1) + 0.7, 0.5 * (height - 1) - 0.4);
  c.model = vision::DistortionModel::kRadialTangential;
  c.dist = {-0.08, 0.012, 2.0e-4, -1.5e-4};
  return c;
}

// Sensors of a ground vehicle: IMU at the trajectory, LiDAR on the roof, camera at the windscreen.
SensorSuite vehicleSuite(double lidar_height_above_imu, int camera_width, double camera_rate) {
  SensorSuite s;
  s.imu.rate_hz = 200.0;
  s.lidar = LidarModel::vlp16();
  s.T_imu_lidar = pose(0.25, -0.02, lidar_height_above_imu, 1.5 * kDeg, -0.8 * kDeg, 0.5 * kDeg);
  s.T_imu_cam = forwardCamera(4.0 * kDeg, Eigen::Vector3d(0.45, 0.06, 0.55));
  s.camera = cameraOfWidth(camera_width);
  s.camera_rate_hz = camera_rate;
  s.render.noise_sigma = 2.0;
  s.exposure_amplitude = 0.1;
  s.exposure_period = 12.0;
  return s;
}

Texture randomTexture(Rng& rng, double scale_lo, double scale_hi) {
  const double scale = scale_lo + (scale_hi - scale_lo) * rng.uniform();
  const auto seed = static_cast<std::uint32_t>(rng.engine()() & 0xffffffffu);
  const float lo = static_cast<float>(0.1 + 0.2 * rng.uniform());
  const float hi = static_cast<float>(0.6 + 0.35 * rng.uniform());
  const double k = rng.uniform();
  if (k < 0.35) return Texture::checker(scale, seed, lo, hi);
  if (k < 0.6) return Texture::stripes(scale, seed, lo, hi);
  return Texture::noise(scale, seed, lo, hi);
}

// A box building standing on z = base with footprint centre (x, y) and yaw.
void addBuilding(World* w, double x, double y, double base, double hx, double hy, double height,
                 double yaw, const Texture& tex) {
  w->addBox(pose(x, y, base + 0.5 * height, yaw), Eigen::Vector3d(hx, hy, 0.5 * height), tex);
}

// A car-sized box (4.5 × 1.8 × 1.5 m) on the ground.
void addCar(World* w, double x, double y, double yaw, Rng& rng) {
  addBuilding(w, x, y, 0.0, 2.25, 0.9, 1.5, yaw, randomTexture(rng, 0.3, 1.0));
}

// An inclined ground piece from (x0, z0) to (x1, z1) along x, |y − yc| <= half_width.
void addRampAlongX(World* w, double x0, double z0, double x1, double z1, double yc,
                   double half_width, const Texture& tex) {
  const Eigen::Vector3d a(x0, yc, z0), b(x1, yc, z1);
  const Eigen::Vector3d u = (b - a).normalized();
  const Eigen::Vector3d n = Eigen::Vector3d::UnitY().cross(u).normalized();  // upward normal
  w->addPlane(0.5 * (a + b), n, u, 0.5 * (b - a).norm(), half_width, tex);
}

Status finishWorld(World* world, const std::string& name) {
  const Status s = world->build();
  if (!s.ok()) return s.withContext("building the world of scenario '" + name + "'");
  return Status::Ok();
}

struct Built {
  std::shared_ptr<World> world;
  std::shared_ptr<const Trajectory> trajectory;
  SensorSuite sensors;
  std::string description;
};

// ------------------------------------------------------------------------------------------------
Expected<Built> buildParking(const ScenarioOptions& o) {
  Rng rng(mixSeed(o.seed, 0x7061726b));
  Built b;
  b.description = "parking lot 70 x 50 m, one lap around the central rows of cars";
  auto w = std::make_shared<World>();
  w->addGround(0.0, Texture::noise(1.5, 11, 0.25, 0.6), 300.0);
  // Central island: two rows of cars back to back, inside the lap.
  for (double x = -9.0; x <= 9.01; x += 3.0)
    for (double y : {-1.4, 1.4})
      if (rng.uniform() < 0.8)
        addCar(w.get(), x, y, 0.5 * kPi + 0.05 * (rng.uniform() - 0.5), rng);
  // Outer rows.
  for (double x = -18.0; x <= 18.01; x += 3.0)
    for (double y : {-12.0, 12.0})
      if (rng.uniform() < 0.75)
        addCar(w.get(), x, y, 0.5 * kPi + 0.05 * (rng.uniform() - 0.5), rng);
  // Buildings around the lot.
  addBuilding(w.get(), -36.0, 0.0, 0.0, 6.0, 20.0, 12.0, 0.0, randomTexture(rng, 0.8, 3.0));
  addBuilding(w.get(), 38.0, -6.0, 0.0, 7.0, 14.0, 9.0, 0.05, randomTexture(rng, 0.8, 3.0));
  addBuilding(w.get(), 4.0, 27.0, 0.0, 18.0, 5.0, 15.0, 0.0, randomTexture(rng, 0.8, 3.0));
  addBuilding(w.get(), -8.0, -28.0, 0.0, 14.0, 6.0, 7.0, -0.04, randomTexture(rng, 0.8, 3.0));
  addBuilding(w.get(), 26.0, -26.0, 0.0, 5.0, 5.0, 20.0, 0.3, randomTexture(rng, 0.8, 3.0));
  // Lamp posts and trees.
  for (double x : {-16.5, 16.5})
    for (double y : {-9.5, 9.5})
      w->addCylinder({x, y, 0.0}, 0.12, 6.0, Texture::stripes(0.4, 5));
  for (int i = 0; i < 10; ++i) {
    const double x = -24.0 + 48.0 * rng.uniform();
    const double y = (rng.uniform() < 0.5 ? -1.0 : 1.0) * (16.0 + 4.0 * rng.uniform());
    // Draws in sequence (height, then radius): the order of a call's arguments is unspecified.
    const double height = 3.0 + 3.0 * rng.uniform();
    const double radius = 0.2 + 0.2 * rng.uniform();
    w->addCylinder({x, y, 0.0}, radius, height,
                   Texture::noise(0.3, 100 + static_cast<std::uint32_t>(i), 0.1, 0.5));
  }
  LVI_RETURN_IF_ERROR(finishWorld(w.get(), "parking"));

  VehicleTrajectoryOptions v;
  v.waypoints_xy = {{-13, -7}, {13, -7}, {13, 7}, {-13, 7}, {-13, -7}, {-4, -7}};
  v.cruise_speed = 4.0;
  v.corner_radius = 5.0;
  v.accel_time = 3.0;
  v.rest_start = 2.0;
  v.rest_end = 1.0;
  v.imu_height = 0.8;
  auto traj = makeVehicleTrajectory(v);
  if (!traj.ok()) return traj.status();
  b.world = w;
  b.trajectory = traj.value();
  b.sensors = vehicleSuite(1.0, 320, 10.0);
  return b;
}

// ------------------------------------------------------------------------------------------------
// Campus: streets at x, y ∈ {0, 80, 160}; blocks [80k + 10, 80k + 70], k = −1..2.
double campusGround(double x, double y) {
  // A hill on the street y = 0: up over x ∈ [20, 35] to 0.8 m, flat to 45, down to 60.
  if (std::abs(y) > 8.0 || x < 20.0 || x > 60.0) return 0.0;
  if (x < 35.0) return 0.8 * (x - 20.0) / 15.0;
  if (x < 45.0) return 0.8;
  return 0.8 * (60.0 - x) / 15.0;
}

Expected<Built> buildCampus(const ScenarioOptions& o) {
  Rng rng(mixSeed(o.seed, 0x63616d70));
  Built b;
  b.description = "~1 km drive on a 3x3 street grid among buildings and trees, with a hill and "
                  "revisits (loops at the start street, the middle street and the far corner)";
  auto w = std::make_shared<World>();
  w->addGround(0.0, Texture::noise(2.0, 21, 0.2, 0.55), 1000.0);
  const Texture road = Texture::noise(1.0, 22, 0.25, 0.5);
  addRampAlongX(w.get(), 20.0, 0.0, 35.0, 0.8, 0.0, 8.0, road);
  w->addPlane({40.0, 0.0, 0.8}, Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), 5.0, 8.0, road);
  addRampAlongX(w.get(), 45.0, 0.8, 60.0, 0.0, 0.0, 8.0, road);
  for (int bx = -1; bx <= 2; ++bx) {
    for (int by = -1; by <= 2; ++by) {
      const double x0 = 80.0 * bx + 10.0, y0 = 80.0 * by + 10.0;  // block corner
      for (int lx = 0; lx < 2; ++lx) {
        for (int ly = 0; ly < 2; ++ly) {
          if (rng.uniform() > 0.85) continue;
          const double hx = 6.0 + 7.0 * rng.uniform(), hy = 6.0 + 7.0 * rng.uniform();
          const double cx = x0 + 15.0 + 30.0 * lx + (rng.uniform() - 0.5) * (28.0 - 2 * hx);
          const double cy = y0 + 15.0 + 30.0 * ly + (rng.uniform() - 0.5) * (28.0 - 2 * hy);
          // Draws in sequence (texture, yaw, height): the order of a call's arguments is unspecified.
          const Texture texture = randomTexture(rng, 0.8, 4.0);
          const double yaw = (rng.uniform() - 0.5) * 0.15;
          const double height = 6.0 + 22.0 * rng.uniform();
          addBuilding(w.get(), cx, cy, 0.0, std::min(hx, 14.0), std::min(hy, 14.0), height, yaw, texture);
        }
      }
    }
  }
  // Trees along the streets (7.5 m from the centre line), none near intersections.
  std::uint32_t tree = 0;
  for (int line = 0; line < 3; ++line) {
    const double c = 80.0 * line;
    for (double s = -40.0; s <= 200.0; s += 12.0) {
      const double to_cross = std::fmod(s + 800.0, 80.0);
      if (to_cross < 13.0 || to_cross > 67.0) continue;
      for (double side : {-7.5, 7.5}) {
        for (int axis = 0; axis < 2; ++axis) {
          if (rng.uniform() < 0.3) continue;
          const double x = axis == 0 ? s : c + side;
          const double y = axis == 0 ? c + side : s;
          if (campusGround(x, y) != 0.0) continue;
          const double height = 3.0 + 4.0 * rng.uniform();  // drawn before the radius
          const double radius = 0.2 + 0.2 * rng.uniform();
          w->addCylinder({x, y, 0.0}, radius, height, Texture::noise(0.25, 300 + tree++, 0.1, 0.45));
        }
      }
    }
  }
  // Lamp posts at the intersections' corners.
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      w->addCylinder({80.0 * i + 9.0, 80.0 * j + 9.0, 0.0}, 0.12, 7.0, Texture::stripes(0.5, 7));
  LVI_RETURN_IF_ERROR(finishWorld(w.get(), "campus"));

  VehicleTrajectoryOptions v;
  v.waypoints_xy = {{0, 0},   {160, 0}, {160, 160}, {0, 160},
                    {0, 0},   {80, 0},  {80, 160},  {160, 160}};
  v.cruise_speed = 7.0;
  v.corner_radius = 14.0;
  v.accel_time = 4.0;
  v.imu_height = 0.9;
  v.ground_height = campusGround;
  auto traj = makeVehicleTrajectory(v);
  if (!traj.ok()) return traj.status();
  b.world = w;
  b.trajectory = traj.value();
  b.sensors = vehicleSuite(1.0, 640, 10.0);
  return b;
}

// ------------------------------------------------------------------------------------------------
Expected<Built> buildCorridor(const ScenarioOptions& o) {
  (void)o;
  Built b;
  b.description = "500 m corridor (3 m x 3 m), 180 m driven, textured walls; its ends stay "
                  "beyond LiDAR range, so translation along the axis is unobservable from "
                  "geometry";
  auto w = std::make_shared<World>();
  const double x0 = -150.0, x1 = 350.0, half_w = 1.5, height = 3.0;
  const double xc = 0.5 * (x0 + x1), half_len = 0.5 * (x1 - x0);
  w->addGround(0.0, Texture::checker(0.6, 31, 0.2, 0.7), 400.0);
  w->addPlane({xc, 0.0, height}, -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), half_len,
              half_w, Texture::noise(0.8, 32, 0.5, 0.9));
  w->addPlane({xc, half_w, 0.5 * height}, -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
              half_len, 0.5 * height, Texture::noise(0.4, 33, 0.15, 0.85));
  w->addPlane({xc, -half_w, 0.5 * height}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(),
              half_len, 0.5 * height, Texture::stripes(0.7, 34, 0.2, 0.8));
  for (double x : {x0, x1})
    w->addPlane({x, 0.0, 0.5 * height}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), half_w,
                0.5 * height, Texture::checker(0.5, 35));
  LVI_RETURN_IF_ERROR(finishWorld(w.get(), "corridor"));

  VehicleTrajectoryOptions v;
  v.waypoints_xy = {{0.0, 0.0}, {60.0, 0.25}, {120.0, -0.25}, {180.0, 0.0}};
  v.cruise_speed = 1.5;
  v.corner_radius = 20.0;
  v.accel_time = 3.0;
  v.imu_height = 0.6;
  auto traj = makeVehicleTrajectory(v);
  if (!traj.ok()) return traj.status();
  b.world = w;
  b.trajectory = traj.value();
  b.sensors = vehicleSuite(0.5, 640, 15.0);
  b.sensors.T_imu_cam = forwardCamera(0.0, Eigen::Vector3d(0.3, 0.0, 0.3));
  return b;
}

// ------------------------------------------------------------------------------------------------
Expected<Built> buildTunnel(const ScenarioOptions& o) {
  Rng rng(mixSeed(o.seed, 0x74756e6e));
  Built b;
  b.description = "~1.15 km gently curving tunnel (12 m wide, 7 m high) spanning about "
                  "1200 m x 90 m, with ceiling lamps and wall cabinets";
  VehicleTrajectoryOptions v;
  v.waypoints_xy = {{0, 0}, {300, 15}, {600, 85}, {900, 70}, {1150, 10}};
  v.cruise_speed = 10.0;
  v.corner_radius = 150.0;
  v.accel_time = 5.0;
  v.imu_height = 0.9;
  auto traj = makeVehicleTrajectory(v);
  if (!traj.ok()) return traj.status();
  const auto& tr = *traj.value();

  auto w = std::make_shared<World>();
  const double half_w = 6.0, height = 7.0;
  w->addGround(0.0, Texture::noise(1.2, 41, 0.2, 0.5), 1500.0);
  const Texture wall = Texture::noise(1.5, 42, 0.3, 0.75);
  const Texture ceiling = Texture::noise(2.0, 43, 0.25, 0.6);
  // Centre line: the trajectory every ~10 m, extended 40 m straight beyond both ends.
  std::vector<Eigen::Vector2d> line;
  {
    const Eigen::Vector3d p0 = tr.T_world_imu(tr.tStart()).translation();
    const Eigen::Vector3d p1 = tr.T_world_imu(tr.tEnd()).translation();
    const Eigen::Vector2d d0 = Eigen::Vector2d(v.waypoints_xy[1] - v.waypoints_xy[0]).normalized();
    const Eigen::Vector2d d1 = Eigen::Vector2d(v.waypoints_xy[4] - v.waypoints_xy[3]).normalized();
    line.push_back(p0.head<2>() - 40.0 * d0);
    for (double t = tr.tStart(); t <= tr.tEnd(); t += 0.05) {
      const Eigen::Vector2d p = tr.T_world_imu(t).translation().head<2>();
      if ((p - line.back()).norm() >= 10.0) line.push_back(p);
    }
    line.push_back(p1.head<2>());
    line.push_back(p1.head<2>() + 40.0 * d1);
  }
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector2d a = line[i], c = line[i + 1];
    const Eigen::Vector2d d = (c - a).normalized(), n(-d.y(), d.x());
    const Eigen::Vector2d m = 0.5 * (a + c);
    const double half_len = 0.5 * (c - a).norm() + 0.3;  // overlap hides the joints
    const Eigen::Vector3d u(d.x(), d.y(), 0.0), n3(n.x(), n.y(), 0.0);
    for (double side : {-1.0, 1.0}) {
      const Eigen::Vector2d wc = m + side * half_w * n;
      w->addPlane({wc.x(), wc.y(), 0.5 * height}, -side * n3, u, half_len, 0.5 * height, wall);
    }
    w->addPlane({m.x(), m.y(), height}, -Eigen::Vector3d::UnitZ(), u, half_len, half_w, ceiling);
    const double yaw = std::atan2(d.y(), d.x());
    if (i % 3 == 0)  // lamps on the ceiling every ~30 m
      w->addBox(pose(m.x(), m.y(), height - 0.1, yaw), {0.6, 0.2, 0.1}, Texture::uniform(0.95f));
    if (i % 6 == 2) {  // cabinets on alternating walls every ~60 m
      const double side = (i / 6) % 2 == 0 ? 1.0 : -1.0;
      const Eigen::Vector2d cc = m + side * (half_w - 0.25) * n;
      w->addBox(pose(cc.x(), cc.y(), 1.0, yaw), {0.8, 0.25, 1.0}, randomTexture(rng, 0.2, 0.6));
    }
  }
  for (std::size_t end : {std::size_t{0}, line.size() - 1}) {  // end walls
    const Eigen::Vector2d p = line[end];
    const std::size_t a = end == 0 ? 0 : end - 1, c = end == 0 ? 1 : end;
    const Eigen::Vector2d d = (line[c] - line[a]).normalized();
    w->addPlane({p.x(), p.y(), 0.5 * height}, Eigen::Vector3d(d.x(), d.y(), 0.0),
                Eigen::Vector3d(-d.y(), d.x(), 0.0), half_w + 0.5, 0.5 * height, wall);
  }
  LVI_RETURN_IF_ERROR(finishWorld(w.get(), "tunnel"));
  b.world = w;
  b.trajectory = traj.value();
  b.sensors = vehicleSuite(1.0, 640, 10.0);
  return b;
}

// ------------------------------------------------------------------------------------------------
// tunnel_loop: a gallery network with revisits, for the loop-closure experiment of the paper's
// Table III (tunnel). Two parallel 600 m galleries (y = 0 and y = 90 m) joined by 8 cross-galleries
// at x_k = k · 600 / 7 m (a ladder, like twin bores with cross-passages). The route drives the
// outer ring once (1.38 km, no revisit), then zig-zags through the cross-galleries back along the
// ladder: every stretch of a main gallery between two cross-galleries is driven a second time,
// 7 revisit events of ~85 m each, separated by 90 m of cross-gallery not driven before.
Expected<Built> buildTunnelLoop(const ScenarioOptions& o) {
  Rng rng(mixSeed(o.seed, 0x746c6f6f));
  Rng lamp_rng(mixSeed(o.seed, 0x746c6c70));  // lamp placement only
  Built b;
  b.description = "tunnel network: two 600 m galleries 90 m apart joined by 8 cross-galleries "
                  "(12 m wide, 7 m high); one lap of the outer ring, then a zig-zag through the "
                  "cross-galleries that revisits the main galleries 7 times (~2.5 km)";
  constexpr int kCross = 8;
  constexpr double kLength = 600.0, kGap = 90.0;
  const double dx = kLength / (kCross - 1);
  auto node = [&](int k, int row) { return Eigen::Vector2d(k * dx, row * kGap); };

  VehicleTrajectoryOptions v;
  v.waypoints_xy = {node(0, 0), node(kCross - 1, 0), node(kCross - 1, 1), node(0, 1), node(0, 0)};
  for (int k = 1; k < kCross; ++k) {  // zig-zag: up at odd k, down at even k
    const int from = (k % 2 == 1) ? 0 : 1;
    v.waypoints_xy.push_back(node(k, from));
    if (k + 1 < kCross) v.waypoints_xy.push_back(node(k, 1 - from));
  }
  v.cruise_speed = 6.0;
  v.corner_radius = 8.0;  // 4.5 m/s² lateral at cruise; the fillet stays inside the 12 m junction
  v.accel_time = 4.0;
  v.imu_height = 0.9;
  auto traj = makeVehicleTrajectory(v);
  if (!traj.ok()) return traj.status();

  auto w = std::make_shared<World>();
  const double half_w = 6.0, height = 7.0;
  w->addGround(0.0, Texture::noise(1.2, 44, 0.2, 0.5), 1000.0);
  const Texture wall = Texture::noise(1.5, 45, 0.3, 0.75);
  const Texture ceiling = Texture::noise(2.0, 46, 0.25, 0.6);
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  // A straight gallery from junction a to junction c (walls stop at the junctions' edges).
  auto gallery = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& c) {
    const Eigen::Vector2d d = (c - a).normalized(), n(-d.y(), d.x());
    const Eigen::Vector2d m = 0.5 * (a + c);
    const double half_len = 0.5 * (c - a).norm() - half_w;
    const Eigen::Vector3d u(d.x(), d.y(), 0.0), n3(n.x(), n.y(), 0.0);
    for (double side : {-1.0, 1.0}) {
      const Eigen::Vector2d wc = m + side * half_w * n;
      w->addPlane({wc.x(), wc.y(), 0.5 * height}, -side * n3, u, half_len + 0.05, 0.5 * height, wall);
    }
    w->addPlane({m.x(), m.y(), height}, -up, u, half_len + 0.05, half_w, ceiling);
    const double yaw = std::atan2(d.y(), d.x());
    // Lamps on the ceiling 20–40 m apart (irregular, as installed in real tunnels, drawn from
    // their own stream so the clutter below is unchanged), up to 2 m off the axis; cabinets,
    // niches' frames and pipes at random places, so that stretches of gallery differ.
    for (double s = -half_len + 4.0 + 12.0 * lamp_rng.uniform(); s < half_len;
         s += 20.0 + 20.0 * lamp_rng.uniform()) {
      const Eigen::Vector2d p = m + s * d + (4.0 * lamp_rng.uniform() - 2.0) * n;
      w->addBox(pose(p.x(), p.y(), height - 0.1, yaw), {0.6, 0.2, 0.1}, Texture::uniform(0.95f));
    }
    for (double s = -half_len + 4.0; s < half_len - 4.0; s += 12.0 + 14.0 * rng.uniform()) {
      const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
      const double k = rng.uniform();
      if (k < 0.5) {  // a cabinet against the wall
        const double hl = 0.5 + 0.8 * rng.uniform(), hh = 0.6 + 0.8 * rng.uniform();
        const Eigen::Vector2d p = m + s * d + side * (half_w - 0.3) * n;
        w->addBox(pose(p.x(), p.y(), hh, yaw), {hl, 0.3, hh}, randomTexture(rng, 0.2, 0.6));
      } else if (k < 0.8) {  // a pillar pair framing a niche
        for (double e : {-1.5, 1.5}) {
          const Eigen::Vector2d p = m + (s + e) * d + side * (half_w - 0.4) * n;
          w->addBox(pose(p.x(), p.y(), 0.5 * height, yaw), {0.3, 0.4, 0.5 * height},
                    randomTexture(rng, 0.3, 0.8));
        }
      } else {  // a pipe along the wall at some height
        const double z = 1.5 + 3.5 * rng.uniform();
        const Eigen::Vector2d p = m + s * d + side * (half_w - 0.3) * n;
        const double hl = std::min(3.0 + 5.0 * rng.uniform(), half_len - std::abs(s));
        w->addBox(pose(p.x(), p.y(), z, yaw), {hl, 0.2, 0.2}, Texture::uniform(0.4f));
      }
    }
  };
  for (int row = 0; row < 2; ++row)
    for (int k = 0; k + 1 < kCross; ++k) gallery(node(k, row), node(k + 1, row));
  for (int k = 0; k < kCross; ++k) gallery(node(k, 0), node(k, 1));
  // Junctions: a ceiling square, and a wall on each side no gallery leaves from.
  for (int row = 0; row < 2; ++row) {
    for (int k = 0; k < kCross; ++k) {
      const Eigen::Vector2d c = node(k, row);
      w->addPlane({c.x(), c.y(), height}, -up, Eigen::Vector3d::UnitX(), half_w + 0.05,
                  half_w + 0.05, ceiling);
      const Eigen::Vector2d dirs[4] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
      for (const Eigen::Vector2d& d : dirs) {
        const bool open = (d.x() > 0 && k + 1 < kCross) || (d.x() < 0 && k > 0) ||
                          (d.y() > 0 && row == 0) || (d.y() < 0 && row == 1);
        if (open) continue;
        const Eigen::Vector2d wc = c + half_w * d;
        w->addPlane({wc.x(), wc.y(), 0.5 * height}, Eigen::Vector3d(-d.x(), -d.y(), 0.0),
                    Eigen::Vector3d(-d.y(), d.x(), 0.0), half_w + 0.05, 0.5 * height, wall);
      }
    }
  }
  LVI_RETURN_IF_ERROR(finishWorld(w.get(), "tunnel_loop"));
  b.world = w;
  b.trajectory = traj.value();
  b.sensors = vehicleSuite(1.0, 640, 10.0);
  return b;
}

// ------------------------------------------------------------------------------------------------
Expected<Built> buildHandheld(const ScenarioOptions& o) {
  Rng rng(mixSeed(o.seed, 0x68616e64));
  Built b;
  b.description = "aggressive hand-held 6-DoF motion in a furnished 12 x 9 x 3.2 m room";
  auto w = std::make_shared<World>();
  const double hx = 6.0, hy = 4.5, hz = 3.2;
  w->addGround(0.0, Texture::checker(0.5, 51, 0.2, 0.75), 50.0);
  w->addPlane({0, 0, hz}, -Eigen::Vector3d::UnitZ(), Eigen::Vector3d::UnitX(), hx, hy,
              Texture::noise(0.6, 52, 0.5, 0.9));
  w->addPlane({hx, 0, hz / 2}, -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), hy, hz / 2,
              Texture::noise(0.4, 53, 0.15, 0.85));
  w->addPlane({-hx, 0, hz / 2}, Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), hy, hz / 2,
              Texture::stripes(0.3, 54, 0.2, 0.8));
  w->addPlane({0, hy, hz / 2}, -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), hx, hz / 2,
              Texture::checker(0.4, 55, 0.2, 0.8));
  w->addPlane({0, -hy, hz / 2}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), hx, hz / 2,
              Texture::noise(0.25, 56, 0.1, 0.9));
  // Furniture along the walls (outside the motion envelope |x| < 2.5, |y| < 2).
  addBuilding(w.get(), 4.8, -2.0, 0.0, 0.6, 1.2, 0.9, 0.0, randomTexture(rng, 0.1, 0.4));   // desk
  addBuilding(w.get(), -5.5, 1.0, 0.0, 0.3, 1.5, 2.0, 0.0, randomTexture(rng, 0.1, 0.4));   // shelf
  addBuilding(w.get(), 1.0, 4.0, 0.0, 1.5, 0.4, 1.2, 0.0, randomTexture(rng, 0.1, 0.4));    // cabinet
  addBuilding(w.get(), -2.5, -3.8, 0.0, 1.0, 0.5, 0.75, 0.2, randomTexture(rng, 0.1, 0.4)); // table
  addBuilding(w.get(), 4.0, 3.2, 0.0, 0.5, 0.5, 0.5, 0.6, randomTexture(rng, 0.1, 0.4));    // box
  for (double x : {-3.2, 3.2})
    for (double y : {-2.6, 2.6})
      w->addCylinder({x, y, 0.0}, 0.25, hz, Texture::stripes(0.2, 57));
  LVI_RETURN_IF_ERROR(finishWorld(w.get(), "handheld"));

  HandheldTrajectoryOptions h;
  h.center_world = {0.0, 0.0, 1.4};
  h.half_extent = {1.0, 0.8, 0.3};  // peak speed ≈ 3 m/s: a person swinging a rig
  h.duration = 40.0;
  h.seed = mixSeed(o.seed, 0x6864);
  auto traj = makeHandheldTrajectory(h);
  if (!traj.ok()) return traj.status();
  b.world = w;
  b.trajectory = traj.value();
  SensorSuite s;
  s.imu.rate_hz = 400.0;
  s.lidar = LidarModel::livoxAvia();
  s.T_imu_lidar = pose(0.06, 0.01, 0.09, 0.5 * kDeg, 1.0 * kDeg, -0.7 * kDeg);
  s.T_imu_cam = forwardCamera(0.0, Eigen::Vector3d(0.07, -0.03, -0.04));
  s.camera = cameraOfWidth(480);
  s.camera_rate_hz = 20.0;
  s.render.noise_sigma = 2.0;
  s.exposure_amplitude = 0.1;
  s.exposure_period = 8.0;
  b.sensors = s;
  return b;
}

// ------------------------------------------------------------------------------------------------
// from_trajectory: a city generated around a recorded path. The road is a ribbon of planes that
// follows the path's height; building lots on a 30 m grid are kept only where they are at least
// 9 m from the path.
Expected<Built> buildFromTrajectory(const ScenarioOptions& o) {
  if (o.trajectory_path.empty())
    return Status::InvalidArgument("scenario 'from_trajectory' needs ScenarioOptions::"
                                   "trajectory_path (a KITTI pose file such as "
                                   "data/trajectories/kitti_gt/00.txt)");
  KittiTrajectoryOptions k;
  // Fit only what is simulated (plus a margin), so a short run of a long file is quick.
  if (o.duration > 0.0) k.max_duration = o.duration + 2.0;
  auto traj = loadKittiTrajectory(o.trajectory_path, k);
  if (!traj.ok()) return traj.status().withContext("scenario 'from_trajectory'");
  const auto& tr = *traj.value();
  Rng rng(mixSeed(o.seed, 0x66726f6d));
  Built b;
  b.description = "KITTI-format path '" + o.trajectory_path + "' through a generated city";
  constexpr double kCameraHeight = 1.65;  // [m] KITTI's camera above the road
  // Path samples every ~2 m, hashed on a 10 m grid for distance queries.
  std::vector<Eigen::Vector3d> path;
  for (double t = tr.tStart(); t <= tr.tEnd(); t += 0.02) {
    const Eigen::Vector3d p = tr.T_world_imu(t).translation();
    if (path.empty() || (p - path.back()).norm() >= 2.0) path.push_back(p);
  }
  path.push_back(tr.T_world_imu(tr.tEnd()).translation());
  constexpr double kCell = 10.0;
  auto key = [](double x, double y) {
    const auto ix = static_cast<std::int64_t>(std::floor(x / kCell));
    const auto iy = static_cast<std::int64_t>(std::floor(y / kCell));
    // In unsigned arithmetic: shifting a negative int64 left is undefined before C++20.
    return static_cast<std::int64_t>((static_cast<std::uint64_t>(ix) << 32) ^
                                     (static_cast<std::uint64_t>(iy) & 0xffffffffu));
  };
  std::unordered_map<std::int64_t, std::vector<std::size_t>> grid;
  Eigen::AlignedBox2d box;
  for (std::size_t i = 0; i < path.size(); ++i) {
    grid[key(path[i].x(), path[i].y())].push_back(i);
    box.extend(path[i].head<2>());
  }
  // Nearest path sample within `radius` (<= 3 cells); returns its index or -1.
  auto nearest = [&](double x, double y, double radius) -> long {
    long best = -1;
    double best_d = radius;
    const int r = static_cast<int>(std::ceil(radius / kCell));
    for (int dx = -r; dx <= r; ++dx)
      for (int dy = -r; dy <= r; ++dy) {
        auto it = grid.find(key(x + dx * kCell, y + dy * kCell));
        if (it == grid.end()) continue;
        for (std::size_t i : it->second) {
          const double d = std::hypot(path[i].x() - x, path[i].y() - y);
          if (d < best_d) { best_d = d; best = static_cast<long>(i); }
        }
      }
    return best;
  };
  double z_min = path.front().z();
  for (const auto& p : path) z_min = std::min(z_min, p.z());
  auto w = std::make_shared<World>();
  w->addGround(z_min - kCameraHeight - 0.3, Texture::noise(2.0, 61, 0.2, 0.5), 2000.0);
  const Texture road = Texture::noise(1.0, 62, 0.25, 0.55);
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector3d a = path[i] - Eigen::Vector3d(0, 0, kCameraHeight);
    const Eigen::Vector3d c = path[i + 1] - Eigen::Vector3d(0, 0, kCameraHeight);
    if ((c - a).norm() < 0.5) continue;
    const Eigen::Vector3d u = (c - a).normalized();
    Eigen::Vector3d lateral = Eigen::Vector3d::UnitZ().cross(u);
    if (lateral.norm() < 1e-6) continue;
    lateral.normalize();
    const Eigen::Vector3d n = u.cross(lateral).normalized();
    w->addPlane(0.5 * (a + c), n, u, 0.5 * (c - a).norm() + 0.05, 9.0, road);
  }
  // Buildings on a 30 m lot grid around the path's bounding box.
  const double margin = 60.0;
  for (double x = box.min().x() - margin; x <= box.max().x() + margin; x += 30.0) {
    for (double y = box.min().y() - margin; y <= box.max().y() + margin; y += 30.0) {
      const double hx = 5.0 + 6.0 * rng.uniform(), hy = 5.0 + 6.0 * rng.uniform();
      const double cx = x + (rng.uniform() - 0.5) * 6.0, cy = y + (rng.uniform() - 0.5) * 6.0;
      const double height = 6.0 + 24.0 * rng.uniform();
      const double yaw = (rng.uniform() - 0.5) * 0.3;
      const Texture tex = randomTexture(rng, 0.8, 4.0);
      const double reach = std::hypot(hx, hy) + 9.0;
      if (nearest(cx, cy, reach) >= 0) continue;  // too close to the road
      const long near = nearest(cx, cy, 200.0);
      const double base = (near >= 0 ? path[static_cast<std::size_t>(near)].z() : z_min) -
                          kCameraHeight - 8.0;  // founded below the road: no gap on slopes
      if (near < 0 && rng.uniform() < 0.7) continue;  // sparse far from the path
      addBuilding(w.get(), cx, cy, base, hx, hy, height + 8.0, yaw, tex);
    }
  }
  // Poles and trees along the path, alternating sides, about every 15 m.
  std::uint32_t k_tree = 0;
  for (std::size_t i = 0; i + 1 < path.size(); i += 7) {
    const Eigen::Vector3d d = (path[i + 1] - path[i]).normalized();
    Eigen::Vector3d lateral = Eigen::Vector3d::UnitZ().cross(d);
    if (lateral.norm() < 1e-6) continue;
    lateral.normalize();
    const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
    const Eigen::Vector3d p = path[i] + side * (7.0 + 1.5 * rng.uniform()) * lateral;
    const long near = nearest(p.x(), p.y(), 6.5);
    if (near >= 0) continue;  // a curve brings the road too close
    const double base = p.z() - kCameraHeight - 1.0;
    if (rng.uniform() < 0.5)
      w->addCylinder({p.x(), p.y(), base}, 0.12, 7.0, Texture::stripes(0.5, 63));
    else {
      const double height = 4.0 + 4.0 * rng.uniform();  // drawn before the radius
      const double radius = 0.2 + 0.2 * rng.uniform();
      w->addCylinder({p.x(), p.y(), base}, radius, height, Texture::noise(0.25, 400 + k_tree++, 0.1, 0.45));
    }
  }
  LVI_RETURN_IF_ERROR(finishWorld(w.get(), "from_trajectory"));
  b.world = w;
  b.trajectory = traj.value();
  // The trajectory is the KITTI camera origin (1.65 m above the road): the IMU sits there.
  b.sensors = vehicleSuite(0.08, 640, 10.0);
  b.sensors.lidar = LidarModel::hdl64e();
  b.sensors.T_imu_cam = forwardCamera(0.0, Eigen::Vector3d(0.27, 0.0, -0.08));
  return b;
}

using Builder = Expected<Built> (*)(const ScenarioOptions&);

// The table of scenarios, in documentation order (built per call: no static state).
std::vector<std::pair<std::string, Builder>> builders() {
  return {{"parking", &buildParking},   {"campus", &buildCampus},
          {"corridor", &buildCorridor}, {"tunnel", &buildTunnel},
          {"handheld", &buildHandheld}, {"from_trajectory", &buildFromTrajectory},
          {"tunnel_loop", &buildTunnelLoop}};
}

std::string joinedNames() {
  std::string s;
  for (const auto& n : scenarioNames()) s += (s.empty() ? "" : ", ") + n;
  return s;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
Status SensorSuite::validate() const {
  if (!enable_imu && !enable_lidar && !enable_camera)
    return Status::InvalidArgument("SensorSuite: every sensor is disabled");
  if (enable_imu) LVI_RETURN_IF_ERROR(imu.validate());
  if (enable_lidar) LVI_RETURN_IF_ERROR(lidar.validate());
  if (enable_camera) {
    LVI_RETURN_IF_ERROR(camera.validate());
    LVI_RETURN_IF_ERROR(render.validate());
    if (!(camera_rate_hz > 0.0 && camera_rate_hz <= 1000.0))
      return Status::InvalidArgument("SensorSuite: camera_rate_hz must be in (0, 1000] Hz");
    if (!(std::abs(exposure_amplitude) < 1.0) || !(exposure_period > 0.0))
      return Status::InvalidArgument("SensorSuite: exposure_amplitude must be in (-1, 1) and "
                                     "exposure_period > 0");
  }
  if (!T_imu_lidar.isFinite() || !T_imu_cam.isFinite())
    return Status::InvalidArgument("SensorSuite: extrinsics must be finite");
  if (!std::isfinite(lidar_time_offset) || !std::isfinite(camera_time_offset))
    return Status::InvalidArgument("SensorSuite: time offsets must be finite");
  return Status::Ok();
}

Status ScenarioOptions::validate() const {
  if (!(duration >= 0.0) || !std::isfinite(duration))
    return Status::InvalidArgument("ScenarioOptions: duration must be >= 0 s (0: whole scenario)");
  if (!(imu_rate_hz >= 0.0) || !(camera_rate_hz >= 0.0))
    return Status::InvalidArgument("ScenarioOptions: rates must be >= 0 (0: the scenario's)");
  if (camera_width < 0 || (camera_width > 0 && camera_width < 16))
    return Status::InvalidArgument("ScenarioOptions: camera_width must be 0 or >= 16 px");
  if (!std::isfinite(lidar_time_offset) || !std::isfinite(camera_time_offset) ||
      !std::isfinite(imu_time_offset))
    return Status::InvalidArgument("ScenarioOptions: time offsets must be finite");
  if (!lidar.empty() && !lidarModelByName(lidar).ok()) return lidarModelByName(lidar).status();
  return Status::Ok();
}

std::vector<std::string> scenarioNames() {
  std::vector<std::string> names;
  for (const auto& b : builders()) names.push_back(b.first);
  return names;
}

Expected<LidarModel> lidarModelByName(const std::string& name) {
  if (name == "vlp16") return LidarModel::vlp16();
  if (name == "hdl64e") return LidarModel::hdl64e();
  if (name == "os1_64") return LidarModel::os1_64();
  if (name == "os1_128") return LidarModel::os1_128();
  if (name == "avia" || name == "livox_avia") return LidarModel::livoxAvia();
  return Status::NotFound("unknown LiDAR model '" + name +
                          "'; known: vlp16, hdl64e, os1_64, os1_128, avia");
}

Expected<Scenario> makeScenario(const std::string& name, const ScenarioOptions& options) {
  LVI_RETURN_IF_ERROR(options.validate());
  Builder builder = nullptr;
  for (const auto& b : builders())
    if (b.first == name) builder = b.second;
  if (builder == nullptr)
    return Status::NotFound("unknown scenario '" + name + "'; known scenarios: " + joinedNames());
  auto built = builder(options);
  if (!built.ok()) return built.status();
  Built& b = built.value();

  SensorSuite& s = b.sensors;
  if (!options.lidar.empty()) s.lidar = lidarModelByName(options.lidar).value();
  if (options.imu_rate_hz > 0.0) s.imu.rate_hz = options.imu_rate_hz;
  if (options.camera_rate_hz > 0.0) s.camera_rate_hz = options.camera_rate_hz;
  if (options.camera_width > 0) {
    const auto old = s.camera;
    s.camera = cameraOfWidth(options.camera_width);
    s.camera.model = old.model;
    s.camera.dist = old.dist;
  }
  s.lidar_time_offset += options.lidar_time_offset;
  s.camera_time_offset += options.camera_time_offset;
  s.imu.time_offset += options.imu_time_offset;
  if (options.noise_free) {
    s.imu.noise = ImuNoise::noiseFree();
    s.lidar.range_noise_sigma_m = 0.0;
    s.lidar.dropout_probability = 0.0;
    s.lidar.intensity_noise_sigma = 0.0;
    s.render.noise_sigma = 0.0;
  }
  LVI_RETURN_IF_ERROR(s.validate().withContext("scenario '" + name + "'"));

  Scenario sc;
  sc.name = name;
  sc.description = std::move(b.description);
  sc.seed = options.seed;
  sc.world = std::move(b.world);
  sc.trajectory = std::move(b.trajectory);
  sc.sensors = std::move(b.sensors);
  sc.t_start = sc.trajectory->tStart();
  sc.t_end = sc.trajectory->tEnd();
  if (options.duration > 0.0) sc.t_end = std::min(sc.t_end, sc.t_start + options.duration);
  return sc;
}

}  // namespace lvi::sim
