#include "lvi/io/kitti_raw.hpp"

#include <cmath>
#include <deque>
#include <fstream>
#include <map>

#include "function_source.hpp"
#include "lvi/io/image_io.hpp"
#include "lvi/io/kitti.hpp"
#include "pose_buffer.hpp"
#include "text.hpp"

namespace lvi::io {

namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kEarthRadius = 6378137.0;  // [m], the devkit's Mercator radius

// Days since 1970-01-01 of a proleptic Gregorian date (H. Hinnant's civil-calendar algorithm).
std::int64_t daysFromCivil(std::int64_t y, unsigned m, unsigned d) {
  y -= m <= 2;
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const auto yoe = static_cast<unsigned>(y - era * 400);
  const unsigned doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
  const unsigned doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + static_cast<std::int64_t>(doe) - 719468;
}

void civilFromDays(std::int64_t z, std::int64_t& y, unsigned& m, unsigned& d) {
  z += 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const auto doe = static_cast<unsigned>(z - era * 146097);
  const unsigned yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  y = static_cast<std::int64_t>(yoe) + era * 400;
  const unsigned doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const unsigned mp = (5 * doy + 2) / 153;
  d = doy - (153 * mp + 2) / 5 + 1;
  m = mp < 10 ? mp + 3 : mp - 9;
  y += m <= 2;
}

std::string frameName(std::size_t i, const char* ext) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%010zu%s", i, ext);
  return buf;
}

Eigen::Matrix3d rotZYX(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

void rollPitchYaw(const Eigen::Matrix3d& R, double& roll, double& pitch, double& yaw) {
  pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  roll = std::atan2(R(2, 1), R(2, 2));
  yaw = std::atan2(R(1, 0), R(0, 0));
}

// "key: v v v" lines; values that are not numbers (calib_time) are kept as text only.
struct KeyValues {
  std::map<std::string, std::vector<double>> values;
  std::map<std::string, std::size_t> line_of;
  fs::path path;
  std::size_t lines = 0;
  Expected<std::vector<double>> get(const std::string& key, std::size_t n) const {
    const auto it = values.find(key);
    if (it == values.end())
      return Status::ParseError(path.string() + ":" + std::to_string(lines) + ": missing calibration key '" +
                                key + ":' (" + std::to_string(lines) + " lines read)");
    if (it->second.size() != n)
      return Status::ParseError(detail::where(path, line_of.at(key)) + ": '" + key + "' needs " +
                                std::to_string(n) + " values, got " + std::to_string(it->second.size()));
    return it->second;
  }
};

Expected<KeyValues> readKeyValues(const fs::path& path) {
  detail::LineReader in;
  LVI_RETURN_IF_ERROR(in.open(path));
  KeyValues kv;
  kv.path = path;
  std::string line;
  std::vector<double> v;
  while (in.next(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty()) continue;
    const std::size_t colon = t.find(':');
    if (colon == std::string_view::npos)
      return Status::ParseError(in.where() + ": expected 'key: values', got '" + std::string(t) + "'");
    const std::string key(detail::trim(t.substr(0, colon)));
    const auto f = detail::splitWhitespace(t.substr(colon + 1));
    if (key == "calib_time") continue;
    std::size_t bad = 0;
    if (!detail::parseDoubles(f, v, &bad))
      return Status::ParseError(in.where() + ": value " + std::to_string(bad + 1) + " of '" + key + "' ('" +
                                std::string(f[bad]) + "') is not a finite number");
    kv.values[key] = v;
    kv.line_of[key] = in.lineNumber();
  }
  kv.lines = in.lineNumber();
  return kv;
}

Eigen::Matrix3d mat3(const std::vector<double>& v) {
  Eigen::Matrix3d M;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) M(r, c) = v[static_cast<std::size_t>(3 * r + c)];
  return M;
}

}  // namespace

Expected<double> parseKittiTimestamp(std::string_view text) {
  const std::string_view t = detail::trim(text);
  // YYYY-MM-DD HH:MM:SS[.fffffffff]
  if (t.size() < 19 || t[4] != '-' || t[7] != '-' || (t[10] != ' ' && t[10] != 'T') || t[13] != ':' || t[16] != ':')
    return Status::ParseError("'" + std::string(t) + "' is not 'YYYY-MM-DD HH:MM:SS.fffffffff'");
  std::int64_t Y = 0, M = 0, D = 0, h = 0, m = 0, s = 0;
  if (!detail::parseInt64(t.substr(0, 4), Y) || !detail::parseInt64(t.substr(5, 2), M) ||
      !detail::parseInt64(t.substr(8, 2), D) || !detail::parseInt64(t.substr(11, 2), h) ||
      !detail::parseInt64(t.substr(14, 2), m) || !detail::parseInt64(t.substr(17, 2), s) || M < 1 || M > 12 ||
      D < 1 || D > 31 || h > 23 || m > 59 || s > 60 || h < 0 || m < 0 || s < 0)
    return Status::ParseError("'" + std::string(t) + "' is not a valid date and time");
  double frac = 0.0;
  if (t.size() > 19) {
    if (t[19] != '.') return Status::ParseError("'" + std::string(t) + "': expected '.' after the seconds");
    const std::string_view digits = t.substr(20);
    if (digits.empty() || digits.size() > 9) return Status::ParseError("'" + std::string(t) + "': bad fraction");
    std::int64_t f = 0;
    if (!detail::parseInt64(digits, f) || f < 0) return Status::ParseError("'" + std::string(t) + "': bad fraction");
    frac = static_cast<double>(f) / std::pow(10.0, static_cast<double>(digits.size()));
  }
  const std::int64_t days = daysFromCivil(Y, static_cast<unsigned>(M), static_cast<unsigned>(D));
  return static_cast<double>(days * 86400 + h * 3600 + m * 60 + s) + frac;
}

std::string formatKittiTimestamp(double t) {
  // Whole seconds and nanoseconds apart: int64 nanoseconds overflow after the year 2262, and a
  // parsed stamp may be up to the year 9999. Clamped to +-1e15 s; NaN prints as the epoch.
  if (!(t > -1e15)) t = std::isnan(t) ? 0.0 : -1e15;
  if (t > 1e15) t = 1e15;
  const double whole = std::floor(t);
  std::int64_t sec = static_cast<std::int64_t>(whole);
  std::int64_t frac = std::llround((t - whole) * 1e9);
  if (frac >= 1000000000LL) {
    frac -= 1000000000LL;
    ++sec;
  }
  std::int64_t days = sec >= 0 ? sec / 86400 : -((-sec + 86399) / 86400);
  const std::int64_t rem = sec - days * 86400;
  std::int64_t y = 0;
  unsigned mo = 0, d = 0;
  civilFromDays(days, y, mo, d);
  char buf[128];  // room for any int64 fields (the compiler cannot bound them)
  std::snprintf(buf, sizeof(buf), "%04lld-%02u-%02u %02lld:%02lld:%02lld.%09lld", static_cast<long long>(y), mo, d,
                static_cast<long long>(rem / 3600), static_cast<long long>((rem / 60) % 60),
                static_cast<long long>(rem % 60), static_cast<long long>(frac));
  return buf;
}

Expected<std::vector<double>> readKittiTimestamps(const fs::path& path) {
  detail::LineReader in;
  LVI_RETURN_IF_ERROR(in.open(path));
  std::vector<double> out;
  std::string line;
  while (in.next(line)) {
    if (detail::trim(line).empty()) continue;
    auto t = parseKittiTimestamp(line);
    if (!t) return Status::ParseError(in.where() + ": " + t.status().message());
    if (!out.empty() && *t < out.back())
      return Status::ParseError(in.where() + ": timestamp " + std::string(detail::trim(line)) +
                                " goes backwards (previous " + formatKittiTimestamp(out.back()) + ")");
    out.push_back(*t);
  }
  return out;
}

Expected<OxtsPacket> readOxtsFile(const fs::path& path) {
  detail::LineReader in;
  LVI_RETURN_IF_ERROR(in.open(path));
  std::string line;
  while (in.next(line) && detail::trim(line).empty()) {
  }
  const auto f = detail::splitWhitespace(line);
  if (f.size() != 30)
    return Status::ParseError(in.where() + ": an oxts line needs 30 values, got " + std::to_string(f.size()));
  std::vector<double> v;
  std::size_t bad = 0;
  if (!detail::parseDoubles(f, v, &bad))
    return Status::ParseError(in.where() + ": value " + std::to_string(bad + 1) + " ('" + std::string(f[bad]) +
                              "') is not a finite number");
  OxtsPacket p;
  double* d[25] = {&p.lat, &p.lon, &p.alt, &p.roll, &p.pitch, &p.yaw, &p.vn, &p.ve, &p.vf,
                   &p.vl,  &p.vu,  &p.ax,  &p.ay,   &p.az,    &p.af,  &p.al, &p.au, &p.wx,
                   &p.wy,  &p.wz,  &p.wf,  &p.wl,   &p.wu,    &p.posacc, &p.velacc};
  for (std::size_t i = 0; i < 25; ++i) *d[i] = v[i];
  p.navstat = static_cast<int>(v[25]);
  p.numsats = static_cast<int>(v[26]);
  p.posmode = static_cast<int>(v[27]);
  p.velmode = static_cast<int>(v[28]);
  p.orimode = static_cast<int>(v[29]);
  return p;
}

Status writeOxtsFile(const fs::path& path, const OxtsPacket& p) {
  std::ofstream out;
  LVI_RETURN_IF_ERROR(detail::openForWrite(path, out));
  const double d[25] = {p.lat, p.lon, p.alt, p.roll, p.pitch, p.yaw, p.vn, p.ve, p.vf, p.vl, p.vu, p.ax, p.ay,
                        p.az,  p.af,  p.al,  p.au,   p.wx,    p.wy,  p.wz, p.wf, p.wl, p.wu, p.posacc, p.velacc};
  for (double x : d) out << detail::fmt(x) << ' ';
  out << p.navstat << ' ' << p.numsats << ' ' << p.posmode << ' ' << p.velmode << ' ' << p.orimode << '\n';
  return detail::checkWritten(path, out);
}

ImuSample oxtsToImu(const OxtsPacket& p, double stamp) {
  ImuSample s;
  s.stamp = stamp;
  s.gyro_imu = Eigen::Vector3d(p.wx, p.wy, p.wz);
  s.acc_imu = Eigen::Vector3d(p.ax, p.ay, p.az);
  return s;
}

SE3d oxtsToMercatorPose(const OxtsPacket& p, double scale) {
  const double x = scale * p.lon * kPi * kEarthRadius / 180.0;
  const double y = scale * kEarthRadius * std::log(std::tan((90.0 + p.lat) * kPi / 360.0));
  return SE3d(SO3d(rotZYX(p.roll, p.pitch, p.yaw)), Eigen::Vector3d(x, y, p.alt));
}

void mercatorToLatLon(double x, double y, double scale, double& lat_deg, double& lon_deg) {
  lon_deg = x * 180.0 / (kPi * kEarthRadius * scale);
  lat_deg = 360.0 * std::atan(std::exp(y / (kEarthRadius * scale))) / kPi - 90.0;
}

Expected<SE3d> readKittiRigidCalib(const fs::path& path) {
  auto kv = readKeyValues(path);
  if (!kv) return kv.status();
  auto R = kv->get("R", 9);
  if (!R) return R.status();
  auto T = kv->get("T", 3);
  if (!T) return T.status();
  const Eigen::Matrix3d M = mat3(*R);
  if (!(M.determinant() > 0.5)) return Status::ParseError(path.string() + ": 'R' is not a rotation matrix");
  return SE3d(SO3d(M), Eigen::Vector3d((*T)[0], (*T)[1], (*T)[2]));
}

Status writeKittiRigidCalib(const fs::path& path, const SE3d& T) {
  std::ofstream out;
  LVI_RETURN_IF_ERROR(detail::openForWrite(path, out));
  const Eigen::Matrix3d R = T.rotationMatrix();
  out << "calib_time: written by lvi_slam\nR:";
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out << ' ' << detail::fmt(R(r, c));
  out << "\nT:";
  for (int i = 0; i < 3; ++i) out << ' ' << detail::fmt(T.translation()[i]);
  out << "\ndelta_f: 0 0\ndelta_c: 0 0\n";
  return detail::checkWritten(path, out);
}

Expected<KittiCamToCam> readKittiCamToCam(const fs::path& path) {
  auto kv = readKeyValues(path);
  if (!kv) return kv.status();
  KittiCamToCam c;
  auto K = kv->get("K_00", 9);
  if (!K) return K.status();
  c.K = mat3(*K);
  auto D = kv->get("D_00", 5);
  if (!D) return D.status();
  for (int i = 0; i < 5; ++i) c.D[i] = (*D)[static_cast<std::size_t>(i)];
  auto S = kv->get("S_00", 2);
  if (!S) return S.status();
  c.S = Eigen::Vector2d((*S)[0], (*S)[1]);
  auto Rr = kv->get("R_rect_00", 9);
  if (!Rr) return Rr.status();
  c.R_rect = mat3(*Rr);
  auto P = kv->get("P_rect_00", 12);
  if (!P) return P.status();
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 4; ++k) c.P_rect(r, k) = (*P)[static_cast<std::size_t>(4 * r + k)];
  auto Sr = kv->get("S_rect_00", 2);
  if (!Sr) return Sr.status();
  c.S_rect = Eigen::Vector2d((*Sr)[0], (*Sr)[1]);
  return c;
}

void assignKittiRawPointTimes(PointCloud& cloud, double t_start, double t_end, double t_trigger,
                              bool counter_clockwise) {
  cloud.stamp = t_start;
  const double duration = t_end - t_start;
  if (!(duration > 0.0)) {
    for (auto& pt : cloud) pt.time = 0.0f;
    return;
  }
  const double frac_trigger = std::clamp((t_trigger - t_start) / duration, 0.0, 1.0);
  const double sign = counter_clockwise ? 1.0 : -1.0;
  const double az0 = -2.0 * kPi * frac_trigger;  // in the spin's own direction
  for (auto& pt : cloud) {
    const double az = sign * std::atan2(static_cast<double>(pt.p.y()), static_cast<double>(pt.p.x()));
    double d = std::fmod(az - az0, 2.0 * kPi);
    if (d < 0.0) d += 2.0 * kPi;
    // A point within 1e-4 of a turn before the start azimuth is the sweep's first, not its last
    // (timestamp rounding moves az0 by ~1e-5 rad).
    if (d > 2.0 * kPi * (1.0 - 1e-4)) d = 0.0;
    pt.time = static_cast<float>(d / (2.0 * kPi) * duration);
  }
}

// ---------------------------------------------------------------------------------------------
namespace {

bool isDrive(const fs::path& d) {
  return fs::is_directory(d / "velodyne_points") || fs::is_directory(d / "oxts") || fs::is_directory(d / "image_00");
}

Expected<fs::path> findDrive(const fs::path& dir) {
  if (isDrive(dir)) return dir;
  std::vector<fs::path> found;
  std::error_code ec;
  for (const auto& a : fs::directory_iterator(dir, ec)) {
    if (!a.is_directory()) continue;
    if (isDrive(a.path())) found.push_back(a.path());
    for (const auto& b : fs::directory_iterator(a.path(), ec))
      if (b.is_directory() && isDrive(b.path())) found.push_back(b.path());
  }
  if (found.size() == 1) return found.front();
  if (found.empty())
    return Status::NotFound(dir.string() + ": no KITTI raw drive (a folder with velodyne_points/, oxts/ or image_00/)");
  return Status::InvalidArgument(dir.string() + ": holds " + std::to_string(found.size()) +
                                 " KITTI raw drives; open one of them");
}

}  // namespace

Expected<std::unique_ptr<DatasetSource>> openKittiRaw(const fs::path& dir, const OpenOptions& options) {
  auto drive_or = findDrive(dir);
  if (!drive_or) return drive_or.status();
  const fs::path drive = *drive_or;
  const fs::path calib_dir = fs::exists(drive / "calib_velo_to_cam.txt") ? drive : drive.parent_path();
  const std::string ctx = "KITTI raw drive " + drive.string();

  SensorRig rig;
  auto T_velo_imu = readKittiRigidCalib(calib_dir / "calib_imu_to_velo.txt");
  if (!T_velo_imu) return T_velo_imu.status().withContext(ctx);
  auto T_cam0_velo = readKittiRigidCalib(calib_dir / "calib_velo_to_cam.txt");
  if (!T_cam0_velo) return T_cam0_velo.status().withContext(ctx);
  rig.T_imu_lidar = T_velo_imu->inverse();
  const bool has_images = fs::is_directory(drive / "image_00");
  SE3d T_cam0_camrect = SE3d::identity();
  if (has_images || fs::exists(calib_dir / "calib_cam_to_cam.txt")) {
    auto cc = readKittiCamToCam(calib_dir / "calib_cam_to_cam.txt");
    if (!cc) return cc.status().withContext(ctx);
    if (options.kitti_raw_rectified) {
      // p_rect = R_rect * p_cam0  →  T_cam0_camrect = R_rect^-1
      T_cam0_camrect = SE3d(SO3d(Eigen::Matrix3d(cc->R_rect.transpose())), Eigen::Vector3d::Zero());
      rig.camera.fx = cc->P_rect(0, 0);
      rig.camera.fy = cc->P_rect(1, 1);
      rig.camera.cx = cc->P_rect(0, 2);
      rig.camera.cy = cc->P_rect(1, 2);
      rig.camera.width = static_cast<int>(cc->S_rect[0]);
      rig.camera.height = static_cast<int>(cc->S_rect[1]);
    } else {
      rig.camera.fx = cc->K(0, 0);
      rig.camera.fy = cc->K(1, 1);
      rig.camera.cx = cc->K(0, 2);
      rig.camera.cy = cc->K(1, 2);
      rig.camera.k1 = cc->D[0];
      rig.camera.k2 = cc->D[1];
      rig.camera.p1 = cc->D[2];
      rig.camera.p2 = cc->D[3];
      rig.camera.width = static_cast<int>(cc->S[0]);
      rig.camera.height = static_cast<int>(cc->S[1]);
    }
  }
  rig.T_imu_cam = rig.T_imu_lidar * T_cam0_velo->inverse() * T_cam0_camrect;

  std::vector<std::unique_ptr<DatasetSource>> streams;
  std::vector<std::string> names;
  std::vector<std::string> notes;

  if (options.lidar && fs::is_directory(drive / "velodyne_points")) {
    const fs::path vd = drive / "velodyne_points";
    auto trig = readKittiTimestamps(vd / "timestamps.txt");
    if (!trig) return trig.status().withContext(ctx);
    auto start = readKittiTimestamps(vd / "timestamps_start.txt");
    auto end = readKittiTimestamps(vd / "timestamps_end.txt");
    struct State {
      std::vector<double> trig, start, end;
      std::size_t i = 0, dropped = 0;
    };
    auto st = std::make_shared<State>();
    st->trig = std::move(*trig);
    if (start && end && start->size() == st->trig.size() && end->size() == st->trig.size()) {
      st->start = std::move(*start);
      st->end = std::move(*end);
    } else {
      if (!start && start.status().code() != StatusCode::kNotFound) return start.status().withContext(ctx);
      if (!end && end.status().code() != StatusCode::kNotFound) return end.status().withContext(ctx);
      notes.push_back("velodyne_points: timestamps_start/end.txt missing or of another length; sweeps "
                      "assumed to span trigger -/+ 0.05 s");
      for (double t : st->trig) {
        st->start.push_back(t - 0.05);
        st->end.push_back(t + 0.05);
      }
    }
    // Spin direction: our writer's note if present, else the option (README: counter-clockwise).
    bool ccw = options.kitti_raw_counter_clockwise;
    if (fs::exists(vd / "lvi_spin_direction.txt")) {
      detail::LineReader in;
      LVI_RETURN_IF_ERROR(in.open(vd / "lvi_spin_direction.txt"));
      std::string line;
      in.next(line);
      const std::string_view t = detail::trim(line);
      if (t == "clockwise") ccw = false;
      else if (t == "counter_clockwise") ccw = true;
      else return Status::ParseError(in.where() + ": expected 'clockwise' or 'counter_clockwise'");
    }
    streams.push_back(detail::makeSource(
        [st, vd, ccw]() -> Expected<std::optional<SensorEvent>> {
          if (st->i >= st->trig.size()) return detail::endOfStream();
          const std::size_t i = st->i;
          if (!(st->end[i] >= st->start[i]))
            return Status::ParseError(detail::where(vd / "timestamps_end.txt", i + 1) +
                                      ": sweep ends before it starts");
          CloudReadStats cs;
          auto cloud = readKittiBin(vd / "data" / frameName(i, ".bin"), st->start[i], &cs);
          if (!cloud) return cloud.status();
          st->dropped += cs.dropped_non_finite;
          assignKittiRawPointTimes(*cloud, st->start[i], st->end[i], st->trig[i], ccw);
          ++st->i;
          return detail::yield(std::move(*cloud));
        },
        [st]() {
          DatasetStats s;
          s.dropped_points = st->dropped;
          return s;
        }));
    names.push_back(vd.string());
  }

  if (options.images && has_images) {
    if (!haveImageCodecs()) {
      notes.push_back("image_00 skipped: lvi_slam was built without OpenCV");
    } else {
      const fs::path id = drive / "image_00";
      auto stamps = readKittiTimestamps(id / "timestamps.txt");
      if (!stamps) return stamps.status().withContext(ctx);
      auto ts = std::make_shared<std::vector<double>>(std::move(*stamps));
      auto i = std::make_shared<std::size_t>(0);
      streams.push_back(detail::makeSource([i, ts, id]() -> Expected<std::optional<SensorEvent>> {
        if (*i >= ts->size()) return detail::endOfStream();
        auto img = readGrayImage(id / "data" / frameName(*i, ".png"), (*ts)[*i]);
        if (!img) return img.status();
        ++*i;
        return detail::yield(CameraFrame{0, std::move(*img)});
      }));
      names.push_back(id.string());
    }
  }

  if ((options.imu || options.ground_truth) && fs::is_directory(drive / "oxts")) {
    const fs::path od = drive / "oxts";
    auto stamps = readKittiTimestamps(od / "timestamps.txt");
    if (!stamps) return stamps.status().withContext(ctx);
    auto ts = std::make_shared<std::vector<double>>(std::move(*stamps));
    if (options.imu) {
      auto i = std::make_shared<std::size_t>(0);
      streams.push_back(detail::makeSource([i, ts, od]() -> Expected<std::optional<SensorEvent>> {
        while (*i < ts->size() && *i > 0 && !((*ts)[*i] > (*ts)[*i - 1])) ++*i;  // repeated stamps
        if (*i >= ts->size()) return detail::endOfStream();
        auto p = readOxtsFile(od / "data" / frameName(*i, ".txt"));
        if (!p) return p.status();
        const double t = (*ts)[*i];
        ++*i;
        return detail::yield(oxtsToImu(*p, t));
      }));
      names.push_back(od.string() + " (imu)");
    }
    if (options.ground_truth && !ts->empty()) {
      auto first = readOxtsFile(od / "data" / frameName(0, ".txt"));
      if (!first) return first.status().withContext(ctx);
      const double scale = std::cos(first->lat * kPi / 180.0);
      const Eigen::Vector3d origin = oxtsToMercatorPose(*first, scale).translation();
      auto i = std::make_shared<std::size_t>(0);
      streams.push_back(detail::makeSource([i, ts, od, scale, origin]() -> Expected<std::optional<SensorEvent>> {
        while (*i < ts->size() && *i > 0 && !((*ts)[*i] > (*ts)[*i - 1])) ++*i;
        if (*i >= ts->size()) return detail::endOfStream();
        auto p = readOxtsFile(od / "data" / frameName(*i, ".txt"));
        if (!p) return p.status();
        SE3d T = oxtsToMercatorPose(*p, scale);
        T.translation() -= origin;
        const double t = (*ts)[*i];
        ++*i;
        return detail::yield(GroundTruthPose{t, T});
      }));
      names.push_back(od.string() + " (pose)");
    }
    if (ts->size() >= 2) rig.imu_rate_hz = static_cast<double>(ts->size() - 1) / (ts->back() - ts->front());
  }
  auto merged = std::make_unique<MergedSource>(std::move(streams), rig, std::move(names));
  for (auto& n : notes) {
    log(options.log, LogLevel::kWarning, n);
    merged->addNote(std::move(n));
  }
  return std::unique_ptr<DatasetSource>(std::move(merged));
}

// ---------------------------------------------------------------------------------------------
namespace {

constexpr double kOriginLat = 49.0, kOriginLon = 8.4, kOriginAlt = 110.0;

class KittiRawWriter final : public DatasetWriter {
 public:
  KittiRawWriter(fs::path root, SensorRig rig) : root_(std::move(root)), rig_(std::move(rig)) {}

  Status writeImu(const ImuSample& s) override {
    LVI_RETURN_IF_ERROR(begin(s.stamp));
    if (!s.isFinite()) return Status::InvalidArgument("KITTI raw writer: non-finite IMU sample");
    if (!pending_imu_.empty() && !(s.stamp > pending_imu_.back().stamp))
      return Status::InvalidArgument("KITTI raw writer: IMU stamp does not increase");
    if (pending_imu_.empty() && !oxts_stamps_.empty() && !(s.stamp > oxts_stamps_.back()))
      return Status::InvalidArgument("KITTI raw writer: IMU stamp does not increase");
    pending_imu_.push_back(s);
    return flushImu(false);
  }
  Status writeLidar(const PointCloud& cloud) override {
    LVI_RETURN_IF_ERROR(begin(cloud.stamp));
    if (!velo_start_.empty() && !(cloud.stamp > velo_start_.back()))
      return Status::InvalidArgument("KITTI raw writer: sweep stamp does not increase");
    LVI_RETURN_IF_ERROR(writeKittiBin(drive_ / "velodyne_points" / "data" / frameName(stats_.lidar, ".bin"), cloud));
    const double period = 1.0 / rig_.lidar_rate_hz;
    const double duration = std::max(period, static_cast<double>(cloud.maxTime()));
    // Spin direction: the sign of the azimuth change between points close in time.
    double turn = 0.0;
    for (std::size_t i = 1; i < cloud.size(); ++i) {
      const double dt = static_cast<double>(cloud[i].time - cloud[i - 1].time);
      if (!(dt > 0.0) || dt > 0.1 * period) continue;
      double d = std::atan2(static_cast<double>(cloud[i].p.y()), static_cast<double>(cloud[i].p.x())) -
                 std::atan2(static_cast<double>(cloud[i - 1].p.y()), static_cast<double>(cloud[i - 1].p.x()));
      d = std::remainder(d, 2.0 * kPi);
      turn += d;
    }
    const double sign = turn < 0.0 ? -1.0 : 1.0;  // +1: counter-clockwise
    if (turn != 0.0 && spin_sign_ == 0.0) spin_sign_ = sign;
    // Trigger: the time the sweep faces forward, from the point nearest azimuth 0, corrected by
    // its own azimuth.
    double trigger = cloud.stamp;
    double best = 1e9;
    for (const auto& pt : cloud) {
      const double az = std::atan2(static_cast<double>(pt.p.y()), static_cast<double>(pt.p.x()));
      if (std::abs(az) < best) {
        best = std::abs(az);
        trigger = cloud.stamp + static_cast<double>(pt.time) - sign * az / (2.0 * kPi) * period;
      }
    }
    velo_start_.push_back(cloud.stamp);
    velo_end_.push_back(cloud.stamp + duration);
    velo_trigger_.push_back(std::clamp(trigger, cloud.stamp, cloud.stamp + duration));
    ++stats_.lidar;
    return Status::Ok();
  }
  Status writeImage(const GrayImage& image) override {
    LVI_RETURN_IF_ERROR(begin(image.stamp));
    if (!haveImageCodecs()) {
      ++stats_.ignored_images;
      return Status::Ok();
    }
    if (!image_stamps_.empty() && !(image.stamp > image_stamps_.back()))
      return Status::InvalidArgument("KITTI raw writer: image stamp does not increase");
    LVI_RETURN_IF_ERROR(writeGrayPng(drive_ / "image_00" / "data" / frameName(stats_.images, ".png"), image));
    image_stamps_.push_back(image.stamp);
    if (rig_.camera.width == 0) {
      rig_.camera.width = image.width;
      rig_.camera.height = image.height;
    }
    ++stats_.images;
    return Status::Ok();
  }
  Status writeGroundTruth(double stamp, const SE3d& T_world_imu) override {
    LVI_RETURN_IF_ERROR(begin(stamp));
    LVI_RETURN_IF_ERROR(gt_.add(stamp, T_world_imu));
    ++stats_.ground_truth;
    return flushImu(false);
  }
  Status finish() override {
    if (finished_) return Status::Ok();
    if (!started_) LVI_RETURN_IF_ERROR(begin(0.0));
    LVI_RETURN_IF_ERROR(flushImu(true));
    finished_ = true;
    LVI_RETURN_IF_ERROR(writeStamps(drive_ / "velodyne_points" / "timestamps.txt", velo_trigger_));
    LVI_RETURN_IF_ERROR(writeStamps(drive_ / "velodyne_points" / "timestamps_start.txt", velo_start_));
    LVI_RETURN_IF_ERROR(writeStamps(drive_ / "velodyne_points" / "timestamps_end.txt", velo_end_));
    {
      // Our addition: the spin direction the per-point times were written for (the reader
      // defaults to the README's counter-clockwise without it).
      std::ofstream out;
      const fs::path p = drive_ / "velodyne_points" / "lvi_spin_direction.txt";
      LVI_RETURN_IF_ERROR(detail::openForWrite(p, out));
      out << (spin_sign_ < 0.0 ? "clockwise" : "counter_clockwise") << '\n';
      LVI_RETURN_IF_ERROR(detail::checkWritten(p, out));
    }
    LVI_RETURN_IF_ERROR(writeStamps(drive_ / "image_00" / "timestamps.txt", image_stamps_));
    LVI_RETURN_IF_ERROR(writeStamps(drive_ / "oxts" / "timestamps.txt", oxts_stamps_));
    LVI_RETURN_IF_ERROR(writeKittiRigidCalib(date_dir_ / "calib_imu_to_velo.txt", rig_.T_imu_lidar.inverse()));
    LVI_RETURN_IF_ERROR(writeKittiRigidCalib(date_dir_ / "calib_velo_to_cam.txt",
                                             rig_.T_imu_cam.inverse() * rig_.T_imu_lidar));
    return writeCamToCam();
  }

 private:
  Status begin(double stamp) {
    if (finished_) return Status::FailedPrecondition("KITTI raw writer: write after finish()");
    if (!std::isfinite(stamp)) return Status::InvalidArgument("KITTI raw writer: non-finite stamp");
    if (started_) return Status::Ok();
    std::string date = formatKittiTimestamp(stamp).substr(0, 10);
    for (auto& c : date)
      if (c == '-') c = '_';
    date_dir_ = root_ / date;
    drive_ = date_dir_ / (date + "_drive_0001_sync");
    for (const char* sub : {"velodyne_points/data", "image_00/data", "oxts/data"})
      LVI_RETURN_IF_ERROR(detail::ensureDirectory(drive_ / sub));
    started_ = true;
    return Status::Ok();
  }
  Status writeStamps(const fs::path& path, const std::vector<double>& stamps) {
    std::ofstream out;
    LVI_RETURN_IF_ERROR(detail::openForWrite(path, out));
    for (double t : stamps) out << formatKittiTimestamp(t) << '\n';
    return detail::checkWritten(path, out);
  }
  Status writeCamToCam() {
    const fs::path path = date_dir_ / "calib_cam_to_cam.txt";
    std::ofstream out;
    LVI_RETURN_IF_ERROR(detail::openForWrite(path, out));
    const auto& c = rig_.camera;
    auto list = [&](const char* key, std::initializer_list<double> v) {
      out << key << ':';
      for (double x : v) out << ' ' << detail::fmt(x);
      out << '\n';
    };
    out << "calib_time: written by lvi_slam\n";
    list("corner_dist", {0.0});
    list("S_00", {double(c.width), double(c.height)});
    list("K_00", {c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0});
    list("D_00", {c.k1, c.k2, c.p1, c.p2, 0.0});
    list("R_00", {1, 0, 0, 0, 1, 0, 0, 0, 1});
    list("T_00", {0, 0, 0});
    list("S_rect_00", {double(c.width), double(c.height)});
    list("R_rect_00", {1, 0, 0, 0, 1, 0, 0, 0, 1});
    list("P_rect_00", {c.fx, 0.0, c.cx, 0.0, 0.0, c.fy, c.cy, 0.0, 0.0, 0.0, 1.0, 0.0});
    return detail::checkWritten(path, out);
  }
  Status flushImu(bool final) {
    while (!pending_imu_.empty()) {
      const ImuSample s = pending_imu_.front();
      if (!final && !(!gt_.empty() && gt_.lastStamp() >= s.stamp)) break;
      OxtsPacket p;
      SE3d T = SE3d::identity();
      if (const auto Tg = gt_.at(s.stamp)) T = *Tg;
      if (!gt_.covers(s.stamp)) ++stats_.poses_extrapolated;
      if (!have_origin_) {
        // The first packet sits at the fixed origin; later ones are offset from it, so that a
        // reader's Mercator scale (from the first packet's latitude) matches ours exactly.
        scale_ = std::cos(kOriginLat * kPi / 180.0);
        OxtsPacket o;
        o.lat = kOriginLat;
        o.lon = kOriginLon;
        origin_xy_ = oxtsToMercatorPose(o, scale_).translation().head<2>() - T.translation().head<2>();
        have_origin_ = true;
      }
      const Eigen::Vector3d t = T.translation();
      mercatorToLatLon(origin_xy_.x() + t.x(), origin_xy_.y() + t.y(), scale_, p.lat, p.lon);
      p.alt = kOriginAlt + t.z();
      const Eigen::Matrix3d R = T.rotationMatrix();
      rollPitchYaw(R, p.roll, p.pitch, p.yaw);
      const Eigen::Vector3d v = gt_.velocity(s.stamp);
      p.ve = v.x();
      p.vn = v.y();
      const Eigen::Vector3d v_body = R.transpose() * v;
      p.vf = v_body.x();
      p.vl = v_body.y();
      p.vu = v_body.z();
      p.ax = s.acc_imu.x();
      p.ay = s.acc_imu.y();
      p.az = s.acc_imu.z();
      p.wx = s.gyro_imu.x();
      p.wy = s.gyro_imu.y();
      p.wz = s.gyro_imu.z();
      const Eigen::Matrix3d R_ep = Eigen::AngleAxisd(p.yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Eigen::Vector3d a_ep = R_ep.transpose() * R * s.acc_imu;
      const Eigen::Vector3d w_ep = R_ep.transpose() * R * s.gyro_imu;
      p.af = a_ep.x();
      p.al = a_ep.y();
      p.au = a_ep.z();
      p.wf = w_ep.x();
      p.wl = w_ep.y();
      p.wu = w_ep.z();
      p.navstat = 4;
      p.numsats = 10;
      p.posmode = p.velmode = p.orimode = 6;
      LVI_RETURN_IF_ERROR(writeOxtsFile(drive_ / "oxts" / "data" / frameName(stats_.imu, ".txt"), p));
      oxts_stamps_.push_back(s.stamp);
      ++stats_.imu;
      gt_.trimBefore(s.stamp);
      pending_imu_.pop_front();
    }
    return Status::Ok();
  }

  fs::path root_, date_dir_, drive_;
  SensorRig rig_;
  detail::PoseBuffer gt_;
  std::deque<ImuSample> pending_imu_;
  std::vector<double> velo_start_, velo_end_, velo_trigger_, image_stamps_, oxts_stamps_;
  bool started_ = false, finished_ = false, have_origin_ = false;
  double scale_ = 1.0;
  double spin_sign_ = 0.0;  // +1 counter-clockwise, -1 clockwise, 0 not seen yet
  Eigen::Vector2d origin_xy_ = Eigen::Vector2d::Zero();
};

}  // namespace

Expected<std::unique_ptr<DatasetWriter>> makeKittiRawWriter(const fs::path& dir, const SensorRig& rig) {
  LVI_RETURN_IF_ERROR(rig.validate());
  LVI_RETURN_IF_ERROR(detail::ensureDirectory(dir));
  return std::unique_ptr<DatasetWriter>(std::make_unique<KittiRawWriter>(dir, rig));
}

}  // namespace lvi::io
