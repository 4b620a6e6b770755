#include "lvi/sim/trajectory.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>

#include "lvi/core/assert.hpp"
#include "lvi/sim/random.hpp"

namespace lvi::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Euler pose samples and a fit; shared by all factories.
Expected<std::shared_ptr<EulerTrajectory>> fitOrError(const EulerPoseSamples& s,
                                                      const TrajectoryFitOptions& o,
                                                      const std::string& what) {
  auto traj = fitEulerTrajectory(s, o);
  if (!traj.ok()) return traj.status().withContext(what);
  return traj;
}

}  // namespace

// ------------------------------------------------------------------------------------------------
EulerTrajectory::EulerTrajectory(Curves curves, double t_start, double t_end)
    : curves_(std::move(curves)), t_start_(t_start), t_end_(t_end) {
  LVI_ASSERT(curves_.x && curves_.y && curves_.z && curves_.yaw && curves_.pitch && curves_.roll,
             "EulerTrajectory: every curve must be set");
  LVI_ASSERT(t_end > t_start, "EulerTrajectory: t_end must be after t_start");
}

double EulerTrajectory::clamp(double t) const {
  if (!(t > t_start_)) return t_start_;  // NaN → start
  return t < t_end_ ? t : t_end_;
}

Eigen::Matrix3d EulerTrajectory::rotation(double yaw, double pitch, double roll) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

// R = Rz(ψ) Ry(θ) Rx(φ):  ω_imu = [φ' − ψ' sθ,  θ' cφ + ψ' cθ sφ,  −θ' sφ + ψ' cθ cφ].
Eigen::Vector3d EulerTrajectory::bodyRate(const CurveDerivatives& yaw,
                                          const CurveDerivatives& pitch,
                                          const CurveDerivatives& roll) {
  const double sp = std::sin(pitch.value), cp = std::cos(pitch.value);
  const double sr = std::sin(roll.value), cr = std::cos(roll.value);
  return {roll.d1 - yaw.d1 * sp, pitch.d1 * cr + yaw.d1 * cp * sr,
          -pitch.d1 * sr + yaw.d1 * cp * cr};
}

// Time derivative of bodyRate (product and chain rule).
Eigen::Vector3d EulerTrajectory::bodyAcceleration(const CurveDerivatives& yaw,
                                                  const CurveDerivatives& pitch,
                                                  const CurveDerivatives& roll) {
  const double sp = std::sin(pitch.value), cp = std::cos(pitch.value);
  const double sr = std::sin(roll.value), cr = std::cos(roll.value);
  const double y1 = yaw.d1, y2 = yaw.d2, p1 = pitch.d1, p2 = pitch.d2, r1 = roll.d1,
               r2 = roll.d2;
  return {r2 - y2 * sp - y1 * p1 * cp,
          p2 * cr - p1 * r1 * sr + y2 * cp * sr - y1 * p1 * sp * sr + y1 * r1 * cp * cr,
          -p2 * sr - p1 * r1 * cr + y2 * cp * cr - y1 * p1 * sp * cr - y1 * r1 * cp * sr};
}

TrajectorySample EulerTrajectory::sample(double t_query) const {
  const double t = clamp(t_query);
  const CurveDerivatives x = curves_.x->evaluate(t), y = curves_.y->evaluate(t),
                         z = curves_.z->evaluate(t), yaw = curves_.yaw->evaluate(t),
                         pitch = curves_.pitch->evaluate(t), roll = curves_.roll->evaluate(t);
  TrajectorySample s;
  s.t = t;
  s.T_world_imu = SE3d(SO3d(Eigen::Quaterniond(rotation(yaw.value, pitch.value, roll.value))),
                       Eigen::Vector3d(x.value, y.value, z.value));
  s.v_world = {x.d1, y.d1, z.d1};
  s.a_world = {x.d2, y.d2, z.d2};
  s.omega_imu = bodyRate(yaw, pitch, roll);
  s.alpha_imu = bodyAcceleration(yaw, pitch, roll);
  return s;
}

SE3d EulerTrajectory::T_world_imu(double t_query) const {
  const double t = clamp(t_query);
  const Eigen::Matrix3d R = rotation(curves_.yaw->value(t), curves_.pitch->value(t),
                                     curves_.roll->value(t));
  return SE3d(SO3d(Eigen::Quaterniond(R)),
              Eigen::Vector3d(curves_.x->value(t), curves_.y->value(t), curves_.z->value(t)));
}

Eigen::Vector3d eulerZYX(const Eigen::Matrix3d& R) {
  const double pitch = std::atan2(-R(2, 0), std::hypot(R(2, 1), R(2, 2)));
  const double roll = std::atan2(R(2, 1), R(2, 2));
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return {yaw, pitch, roll};
}

// ------------------------------------------------------------------------------------------------
Expected<std::shared_ptr<EulerTrajectory>> fitEulerTrajectory(
    const EulerPoseSamples& s, const TrajectoryFitOptions& options) {
  const std::size_t n = s.t.size();
  if (s.p_world.size() != n || s.yaw.size() != n || s.pitch.size() != n || s.roll.size() != n)
    return Status::InvalidArgument("fitEulerTrajectory: the sample arrays differ in length");
  if (n < 2) return Status::InvalidArgument("fitEulerTrajectory: needs at least 2 samples");
  std::vector<double> c[3];
  for (auto& v : c) v.resize(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) c[k][i] = s.p_world[i][k];
  for (std::size_t i = 1; i < n; ++i)
    if (std::abs(s.yaw[i] - s.yaw[i - 1]) > kPi)
      return Status::InvalidArgument("fitEulerTrajectory: yaw jumps by more than π between "
                                     "samples " + std::to_string(i - 1) + " and " +
                                     std::to_string(i) + "; unwrap it first");
  EulerTrajectory::Curves curves;
  std::shared_ptr<const ScalarCurve>* pos[3] = {&curves.x, &curves.y, &curves.z};
  const char* names[6] = {"x", "y", "z", "yaw", "pitch", "roll"};
  for (int k = 0; k < 3; ++k) {
    auto spline = fitQuinticBSpline(s.t, c[k], options.position);
    if (!spline.ok()) return spline.status().withContext(std::string("fitting ") + names[k]);
    *pos[k] = std::make_shared<QuinticBSpline>(std::move(spline).value());
  }
  const std::vector<double>* ang[3] = {&s.yaw, &s.pitch, &s.roll};
  std::shared_ptr<const ScalarCurve>* rot[3] = {&curves.yaw, &curves.pitch, &curves.roll};
  for (int k = 0; k < 3; ++k) {
    auto spline = fitQuinticBSpline(s.t, *ang[k], options.orientation);
    if (!spline.ok()) return spline.status().withContext(std::string("fitting ") + names[3 + k]);
    *rot[k] = std::make_shared<QuinticBSpline>(std::move(spline).value());
  }
  return std::make_shared<EulerTrajectory>(std::move(curves), s.t.front(), s.t.back());
}

// ------------------------------------------------------------------------------------------------
// Vehicle: waypoints → lines joined by circular fillets → dense polyline by arc length.
namespace {

struct PathPoint {
  Eigen::Vector2d p;
  double heading;  // [rad], continuous (not wrapped)
  double s;        // [m] arc length from the start
};

std::vector<PathPoint> filletedPath(const std::vector<Eigen::Vector2d>& w, double radius) {
  constexpr double kStep = 0.05;  // [m]
  std::vector<PathPoint> out;
  auto push = [&](const Eigen::Vector2d& p, double heading) {
    const double s = out.empty() ? 0.0 : out.back().s + (p - out.back().p).norm();
    out.push_back({p, heading, s});
  };
  auto line = [&](const Eigen::Vector2d& a, const Eigen::Vector2d& b, double heading) {
    const double len = (b - a).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(len / kStep)));
    for (int i = out.empty() ? 0 : 1; i <= steps; ++i)
      push(a + (b - a) * (static_cast<double>(i) / steps), heading);
  };
  Eigen::Vector2d cursor = w.front();
  Eigen::Vector2d d0 = (w[1] - w[0]).normalized();
  double heading = std::atan2(d0.y(), d0.x());
  for (std::size_t i = 1; i + 1 < w.size(); ++i) {
    const Eigen::Vector2d din = (w[i] - w[i - 1]).normalized();
    const Eigen::Vector2d dout = (w[i + 1] - w[i]).normalized();
    const double turn = std::atan2(din.x() * dout.y() - din.y() * dout.x(), din.dot(dout));
    const double abs_turn = std::min(std::abs(turn), 170.0 * kPi / 180.0);
    if (abs_turn < 1e-6) continue;
    const double len_in = (w[i] - cursor).norm();
    const double len_out = (w[i + 1] - w[i]).norm();
    double tangent = radius * std::tan(abs_turn / 2.0);
    tangent = std::min({tangent, 0.95 * len_in, 0.5 * len_out});
    const double r = tangent / std::tan(abs_turn / 2.0);
    const Eigen::Vector2d a = w[i] - din * tangent;
    line(cursor, a, heading);
    const double sign = turn > 0.0 ? 1.0 : -1.0;
    const Eigen::Vector2d left(-din.y(), din.x());
    const Eigen::Vector2d center = a + sign * r * left;
    const double sweep = sign * abs_turn;
    const int steps = std::max(1, static_cast<int>(std::ceil(r * abs_turn / kStep)));
    const Eigen::Vector2d ra = a - center;
    for (int k = 1; k <= steps; ++k) {
      const double ang = sweep * static_cast<double>(k) / steps;
      const Eigen::Vector2d rk(std::cos(ang) * ra.x() - std::sin(ang) * ra.y(),
                               std::sin(ang) * ra.x() + std::cos(ang) * ra.y());
      push(center + rk, heading + ang);
    }
    heading += sweep;
    cursor = out.back().p;
  }
  line(cursor, w.back(), heading);
  return out;
}

// Position and heading at arc length s (linear interpolation on the dense polyline).
PathPoint pathAt(const std::vector<PathPoint>& path, double s) {
  if (s <= 0.0) return path.front();
  if (s >= path.back().s) return path.back();
  const auto it = std::lower_bound(path.begin(), path.end(), s,
                                   [](const PathPoint& p, double v) { return p.s < v; });
  const PathPoint& b = *it;
  const PathPoint& a = *(it - 1);
  const double f = (b.s > a.s) ? (s - a.s) / (b.s - a.s) : 0.0;
  return {a.p + f * (b.p - a.p), a.heading + f * (b.heading - a.heading), s};
}

}  // namespace

Status VehicleTrajectoryOptions::validate() const {
  if (waypoints_xy.size() < 2)
    return Status::InvalidArgument("VehicleTrajectoryOptions: needs at least 2 waypoints, got " +
                                   std::to_string(waypoints_xy.size()));
  for (std::size_t i = 0; i < waypoints_xy.size(); ++i) {
    if (!waypoints_xy[i].allFinite())
      return Status::InvalidArgument("VehicleTrajectoryOptions: waypoint " + std::to_string(i) +
                                     " is not finite");
    if (i > 0 && (waypoints_xy[i] - waypoints_xy[i - 1]).norm() < 1e-3)
      return Status::InvalidArgument("VehicleTrajectoryOptions: waypoints " +
                                     std::to_string(i - 1) + " and " + std::to_string(i) +
                                     " coincide");
  }
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!positive(cruise_speed)) return Status::InvalidArgument("cruise_speed must be > 0 [m/s]");
  if (!positive(corner_radius)) return Status::InvalidArgument("corner_radius must be > 0 [m]");
  if (!positive(accel_time)) return Status::InvalidArgument("accel_time must be > 0 [s]");
  if (!nonneg(rest_start) || !nonneg(rest_end))
    return Status::InvalidArgument("rest_start and rest_end must be >= 0 [s]");
  if (!std::isfinite(imu_height)) return Status::InvalidArgument("imu_height must be finite");
  if (!positive(sample_rate)) return Status::InvalidArgument("sample_rate must be > 0 [Hz]");
  LVI_RETURN_IF_ERROR(fit.position.validate());
  return fit.orientation.validate();
}

double vehiclePathLength(const VehicleTrajectoryOptions& options) {
  if (!options.validate().ok()) return 0.0;
  return filletedPath(options.waypoints_xy, options.corner_radius).back().s;
}

Expected<std::shared_ptr<EulerTrajectory>> makeVehicleTrajectory(
    const VehicleTrajectoryOptions& o) {
  LVI_RETURN_IF_ERROR(o.validate());
  const std::vector<PathPoint> path = filletedPath(o.waypoints_xy, o.corner_radius);
  const double length = path.back().s;
  // Speed profile: rest, (1 − cos) ramp up, cruise, ramp down, rest. The ramps cover V·Ta/2 each.
  const double ta = o.accel_time;
  const double v = std::min(o.cruise_speed, length / ta);
  const double cruise_time = (length - v * ta) / v;
  const double t_move = o.rest_start;
  const double t_total = o.rest_start + 2.0 * ta + cruise_time + o.rest_end;
  auto ramp = [&](double tau) { return 0.5 * v * (tau - ta / kPi * std::sin(kPi * tau / ta)); };
  auto arc = [&](double t) {
    const double tau = t - t_move;
    if (tau <= 0.0) return 0.0;
    if (tau < ta) return ramp(tau);
    if (tau < ta + cruise_time) return 0.5 * v * ta + v * (tau - ta);
    if (tau < 2.0 * ta + cruise_time) return length - ramp(2.0 * ta + cruise_time - tau);
    return length;
  };
  auto height = [&](double x, double y) {
    return o.ground_height ? o.ground_height(x, y) : 0.0;
  };
  EulerPoseSamples s;
  const auto count = static_cast<std::size_t>(std::ceil(t_total * o.sample_rate)) + 1;
  for (std::size_t k = 0; k < count; ++k) {
    const double t = std::min(t_total, static_cast<double>(k) / o.sample_rate);
    if (!s.t.empty() && t <= s.t.back()) break;
    const PathPoint pp = pathAt(path, arc(t));
    const Eigen::Vector2d fwd(std::cos(pp.heading), std::sin(pp.heading));
    const Eigen::Vector2d left(-fwd.y(), fwd.x());
    constexpr double e = 0.5;  // [m] half baseline of the slope estimate (about a wheelbase/3)
    const double h = height(pp.p.x(), pp.p.y());
    const double slope_fwd = (height(pp.p.x() + e * fwd.x(), pp.p.y() + e * fwd.y()) -
                              height(pp.p.x() - e * fwd.x(), pp.p.y() - e * fwd.y())) / (2 * e);
    const double slope_left = (height(pp.p.x() + e * left.x(), pp.p.y() + e * left.y()) -
                               height(pp.p.x() - e * left.x(), pp.p.y() - e * left.y())) / (2 * e);
    s.t.push_back(t);
    s.p_world.emplace_back(pp.p.x(), pp.p.y(), h + o.imu_height);
    s.yaw.push_back(pp.heading);
    s.pitch.push_back(-std::atan(slope_fwd));  // nose up on a climb = negative pitch (y left)
    s.roll.push_back(std::atan(slope_left));   // left side up = positive roll
  }
  return fitOrError(s, o.fit, "makeVehicleTrajectory");
}

// ------------------------------------------------------------------------------------------------
Status HandheldTrajectoryOptions::validate() const {
  if (!center_world.allFinite()) return Status::InvalidArgument("center_world must be finite");
  if (!half_extent.allFinite() || (half_extent.array() <= 0.0).any())
    return Status::InvalidArgument("half_extent must be positive [m]");
  if (!std::isfinite(duration) || duration <= rest_start + fade_in)
    return Status::InvalidArgument("HandheldTrajectoryOptions: duration must exceed rest_start + "
                                   "fade_in (" + std::to_string(rest_start + fade_in) + " s)");
  if (!(rest_start >= 0.0) || !(fade_in > 0.0))
    return Status::InvalidArgument("rest_start must be >= 0 and fade_in > 0 [s]");
  if (!(max_tilt >= 0.0 && max_tilt < 1.0))
    return Status::InvalidArgument("max_tilt must be in [0, 1) rad (Euler singularity at π/2)");
  if (!std::isfinite(yaw_amplitude) || !std::isfinite(yaw_drift_rate))
    return Status::InvalidArgument("yaw_amplitude and yaw_drift_rate must be finite");
  if (!(max_frequency > 0.1 && max_frequency <= 3.0))
    return Status::InvalidArgument("max_frequency must be in (0.1, 3] Hz");
  return Status::Ok();
}

Expected<std::shared_ptr<EulerTrajectory>> makeHandheldTrajectory(
    const HandheldTrajectoryOptions& o) {
  LVI_RETURN_IF_ERROR(o.validate());
  Rng rng(mixSeed(o.seed, 0x68616e64));
  // Three sinusoids per channel with random frequencies in [0.1, f_max] Hz and phases; the
  // amplitudes sum to the bound, so |Σ| <= bound.
  auto channel = [&](double bound) {
    std::vector<SinusoidSum::Term> terms(3);
    double wsum = 0.0;
    for (auto& term : terms) {
      term.frequency = 0.1 + (o.max_frequency - 0.1) * rng.uniform();
      term.phase = 2.0 * kPi * rng.uniform();
      term.amplitude = 0.3 + rng.uniform();
      wsum += term.amplitude;
    }
    for (auto& term : terms) term.amplitude *= bound / wsum;
    return SinusoidSum(0.0, 0.0, std::move(terms));
  };
  const SinusoidSum px = channel(o.half_extent.x()), py = channel(o.half_extent.y()),
                    pz = channel(o.half_extent.z()), yaw = channel(o.yaw_amplitude),
                    pitch = channel(o.max_tilt), roll = channel(o.max_tilt);
  // Fade-in envelope: 0 before rest_start, quintic smoothstep over fade_in, then 1.
  auto envelope = [&](double t) {
    const double u = std::clamp((t - o.rest_start) / o.fade_in, 0.0, 1.0);
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
  };
  EulerPoseSamples s;
  constexpr double kRate = 100.0;  // [Hz] samples for the fit
  const auto count = static_cast<std::size_t>(std::floor(o.duration * kRate)) + 1;
  for (std::size_t k = 0; k < count; ++k) {
    const double t = static_cast<double>(k) / kRate;
    const double e = envelope(t);
    const double moving = std::max(0.0, t - o.rest_start);
    s.t.push_back(t);
    s.p_world.push_back(o.center_world + e * Eigen::Vector3d(px.evaluate(t).value,
                                                             py.evaluate(t).value,
                                                             pz.evaluate(t).value));
    s.yaw.push_back(e * (yaw.evaluate(t).value + o.yaw_drift_rate * moving));
    s.pitch.push_back(e * pitch.evaluate(t).value);
    s.roll.push_back(e * roll.evaluate(t).value);
  }
  TrajectoryFitOptions fit{{0.1, 0.0, true, false, 1e4}, {0.1, 0.0, true, false, 1e4}};
  return fitOrError(s, fit, "makeHandheldTrajectory");
}

// ------------------------------------------------------------------------------------------------
Status KittiTrajectoryOptions::validate() const {
  if (!(nominal_rate > 0.0) || !std::isfinite(nominal_rate))
    return Status::InvalidArgument("KittiTrajectoryOptions: nominal_rate must be > 0 [Hz]");
  if (!(max_duration >= 0.0) || !std::isfinite(max_duration))
    return Status::InvalidArgument("KittiTrajectoryOptions: max_duration must be >= 0 [s]");
  if (!(time_scale > 0.0) || !std::isfinite(time_scale))
    return Status::InvalidArgument("KittiTrajectoryOptions: time_scale must be > 0");
  LVI_RETURN_IF_ERROR(fit.position.validate());
  return fit.orientation.validate();
}

namespace {

Expected<std::vector<double>> readTimes(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status::NotFound("cannot open KITTI times file '" + path + "'");
  std::vector<double> times;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ss(line);
    double t = 0.0;
    if (!(ss >> t) || !std::isfinite(t))
      return Status::ParseError(path + ":" + std::to_string(line_no) +
                                ": expected one time in seconds, got '" + line + "'");
    if (!times.empty() && !(t > times.back()))
      return Status::ParseError(path + ":" + std::to_string(line_no) + ": time " +
                                std::to_string(t) + " s does not increase");
    times.push_back(t);
  }
  return times;
}

}  // namespace

Expected<std::shared_ptr<EulerTrajectory>> loadKittiTrajectory(
    const std::string& poses_path, const KittiTrajectoryOptions& options) {
  LVI_RETURN_IF_ERROR(options.validate());
  namespace fs = std::filesystem;
  std::ifstream in(poses_path);
  if (!in)
    return Status::NotFound("cannot open KITTI pose file '" + poses_path +
                            "' (expected 12 numbers per line: a row-major 3x4 T_cam0_camk)");
  // R_v_cam: vehicle (x forward, y left, z up) from camera (x right, y down, z forward).
  Eigen::Matrix3d C;
  C << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  std::vector<Eigen::Matrix3d> R;
  std::vector<Eigen::Vector3d> p;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream ss(line);
    double m[12];
    for (int i = 0; i < 12; ++i) {
      if (!(ss >> m[i]) || !std::isfinite(m[i]))
        return Status::ParseError(poses_path + ":" + std::to_string(line_no) +
                                  ": expected 12 finite numbers (row-major 3x4 pose), value " +
                                  std::to_string(i + 1) + " is missing or not a number");
    }
    Eigen::Matrix3d Rc;
    Rc << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
    const Eigen::Vector3d tc(m[3], m[7], m[11]);
    if ((Rc.transpose() * Rc - Eigen::Matrix3d::Identity()).norm() > 1e-3)
      return Status::ParseError(poses_path + ":" + std::to_string(line_no) +
                                ": the 3x3 block is not a rotation");
    const Eigen::Matrix3d Rv = C * Rc * C.transpose();
    R.push_back(SO3d(Rv).matrix());  // re-orthonormalised
    p.push_back(C * tc);
  }
  if (R.size() < 2)
    return Status::ParseError(poses_path + ": needs at least 2 poses, found " +
                              std::to_string(R.size()));
  // Timestamps.
  std::vector<double> times;
  std::string times_path = options.times_path;
  if (times_path.empty()) {
    const fs::path pp(poses_path);
    const fs::path a = pp.parent_path() / (pp.stem().string() + "_times.txt");
    const fs::path b = pp.parent_path() / "times.txt";
    if (fs::exists(a)) times_path = a.string();
    else if (fs::exists(b)) times_path = b.string();
  }
  if (!times_path.empty()) {
    auto t = readTimes(times_path);
    if (!t.ok()) return t.status();
    times = std::move(t).value();
    if (times.size() < R.size())
      return Status::InvalidArgument("KITTI times file '" + times_path + "' has " +
                                     std::to_string(times.size()) + " stamps for " +
                                     std::to_string(R.size()) + " poses in '" + poses_path + "'");
    times.resize(R.size());
  } else {
    for (std::size_t i = 0; i < R.size(); ++i)
      times.push_back(static_cast<double>(i) / options.nominal_rate);
  }
  EulerPoseSamples s;
  const double t0 = times.front();
  for (std::size_t i = 0; i < R.size(); ++i) {
    const double t = (times[i] - t0) * options.time_scale;
    if (options.max_duration > 0.0 && t > options.max_duration) break;
    Eigen::Vector3d e = eulerZYX(R[i]);
    if (!s.yaw.empty()) {  // unwrap
      while (e[0] - s.yaw.back() > kPi) e[0] -= 2.0 * kPi;
      while (e[0] - s.yaw.back() < -kPi) e[0] += 2.0 * kPi;
    }
    s.t.push_back(t);
    s.p_world.push_back(p[i]);
    s.yaw.push_back(e[0]);
    s.pitch.push_back(e[1]);
    s.roll.push_back(e[2]);
  }
  if (s.t.size() < 2)
    return Status::InvalidArgument("loadKittiTrajectory: max_duration keeps fewer than 2 poses");
  return fitOrError(s, options.fit, "loadKittiTrajectory('" + poses_path + "')");
}

}  // namespace lvi::sim
