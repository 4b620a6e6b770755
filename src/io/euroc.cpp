#include "lvi/io/euroc.hpp"

#include <cmath>
#include <fstream>
#include <optional>

#include "csv_stream.hpp"
#include "function_source.hpp"
#include "lvi/io/image_io.hpp"
#include "text.hpp"

namespace lvi::io {

namespace fs = std::filesystem;

namespace {

// "ns, wx, wy, wz, ax, ay, az": 7 fields, a valid timestamp and 6 finite numbers.
bool parseImuLine(std::string_view t, ImuSample& s) {
  const auto f = detail::split(t, ",", false);
  if (f.size() != 7) return false;
  if (!detail::parseNanosecondsToSeconds(f[0], s.stamp)) return false;
  double v[6];
  for (int i = 0; i < 6; ++i)
    if (!detail::parseDouble(f[static_cast<std::size_t>(i + 1)], v[i]) || !std::isfinite(v[i])) return false;
  s.gyro_imu = Eigen::Vector3d(v[0], v[1], v[2]);
  s.acc_imu = Eigen::Vector3d(v[3], v[4], v[5]);
  return true;
}

bool parseGroundTruthLine(std::string_view t, EurocGroundTruth& g) {
  const auto f = detail::split(t, ",", false);
  if (f.size() != 17) return false;
  if (!detail::parseNanosecondsToSeconds(f[0], g.stamp)) return false;
  std::vector<double> v;
  if (!detail::parseDoubles({f.begin() + 1, f.end()}, v)) return false;
  const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
  if (q.norm() < 1e-9) return false;
  g.T_world_body = SE3d(q, Eigen::Vector3d(v[0], v[1], v[2]));
  g.v_world = Eigen::Vector3d(v[7], v[8], v[9]);
  g.gyro_bias = Eigen::Vector3d(v[10], v[11], v[12]);
  g.acc_bias = Eigen::Vector3d(v[13], v[14], v[15]);
  return true;
}

std::string lineList(const std::vector<std::size_t>& lines) {
  std::string s;
  for (std::size_t i = 0; i < lines.size() && i < 12; ++i) s += (i ? ", " : "") + std::to_string(lines[i]);
  if (lines.size() > 12) s += ", ...";
  return s;
}

// A camera sensor.yaml's pinhole intrinsics [fx fy cx cy], size and radial-tangential
// coefficients [k1 k2 p1 p2] into `camera` (fields the file does not give are left as they are).
void applyCameraYaml(const EurocSensorYaml& y, CameraCalib& camera) {
  if (y.intrinsics.size() == 4) {
    camera.fx = y.intrinsics[0];
    camera.fy = y.intrinsics[1];
    camera.cx = y.intrinsics[2];
    camera.cy = y.intrinsics[3];
  }
  camera.width = y.width;
  camera.height = y.height;
  if (y.distortion.size() >= 4) {
    camera.k1 = y.distortion[0];
    camera.k2 = y.distortion[1];
    camera.p1 = y.distortion[2];
    camera.p2 = y.distortion[3];
  }
}

}  // namespace

std::string EurocImuLog::report() const {
  std::string s = std::to_string(samples.size()) + " IMU samples";
  if (malformed_lines > 0)
    s += "; dropped " + std::to_string(malformed_lines) + " malformed lines (" + lineList(malformed_line_numbers) + ")";
  if (out_of_order_lines > 0)
    s += "; dropped " + std::to_string(out_of_order_lines) + " lines whose time did not increase (" +
         lineList(out_of_order_line_numbers) + ")";
  return s;
}

Expected<EurocImuLog> readEurocImu(const fs::path& csv, LogSink* sink) {
  detail::LineReader in;
  LVI_RETURN_IF_ERROR(in.open(csv));
  EurocImuLog log_out;
  std::string line;
  while (in.next(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty() || t.front() == '#') continue;
    ImuSample s;
    if (!parseImuLine(t, s)) {
      ++log_out.malformed_lines;
      log_out.malformed_line_numbers.push_back(in.lineNumber());
      continue;
    }
    if (!log_out.samples.empty() && !(s.stamp > log_out.samples.back().stamp)) {
      ++log_out.out_of_order_lines;
      log_out.out_of_order_line_numbers.push_back(in.lineNumber());
      continue;
    }
    log_out.samples.push_back(s);
  }
  if (in.bad()) return Status::IoError(csv.string() + ": read error");
  if (log_out.samples.empty())
    return Status::ParseError(csv.string() + ": no valid IMU sample in " + std::to_string(in.lineNumber()) +
                              " lines (expected 'timestamp_ns,wx,wy,wz,ax,ay,az')");
  if (log_out.malformed_lines > 0 || log_out.out_of_order_lines > 0)
    log(sink, LogLevel::kWarning, csv.string() + ": " + log_out.report());
  return log_out;
}

Status writeEurocImu(const fs::path& csv, const std::vector<ImuSample>& samples) {
  std::ofstream out;
  LVI_RETURN_IF_ERROR(detail::openForWrite(csv, out));
  out << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
         "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
  for (const auto& s : samples) {
    out << detail::secondsToNanoseconds(s.stamp);
    for (int i = 0; i < 3; ++i) out << ',' << detail::fmt(s.gyro_imu[i]);
    for (int i = 0; i < 3; ++i) out << ',' << detail::fmt(s.acc_imu[i]);
    out << '\n';
  }
  return detail::checkWritten(csv, out);
}

Expected<std::vector<EurocGroundTruth>> readEurocGroundTruth(const fs::path& csv) {
  detail::LineReader in;
  LVI_RETURN_IF_ERROR(in.open(csv));
  std::vector<EurocGroundTruth> out;
  std::string line;
  while (in.next(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty() || t.front() == '#') continue;
    EurocGroundTruth g;
    if (!parseGroundTruthLine(t, g))
      return Status::ParseError(in.where() + ": expected 17 finite values 'ns, p xyz, q wxyz, v xyz, bw xyz, ba xyz'");
    if (!out.empty() && !(g.stamp > out.back().stamp))
      return Status::ParseError(in.where() + ": time does not increase");
    out.push_back(g);
  }
  return out;
}

Expected<std::vector<StampedPosition>> readEurocLeica(const fs::path& csv) {
  detail::LineReader in;
  LVI_RETURN_IF_ERROR(in.open(csv));
  std::vector<StampedPosition> out;
  std::string line;
  std::vector<double> v;
  while (in.next(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty() || t.front() == '#') continue;
    const auto f = detail::split(t, ",", false);
    StampedPosition p;
    if (f.size() != 4 || !detail::parseNanosecondsToSeconds(f[0], p.stamp) ||
        !detail::parseDoubles({f.begin() + 1, f.end()}, v))
      return Status::ParseError(in.where() + ": expected 4 finite values 'ns, x, y, z'");
    if (!out.empty() && !(p.stamp > out.back().stamp)) return Status::ParseError(in.where() + ": time does not increase");
    p.p_world = Eigen::Vector3d(v[0], v[1], v[2]);
    out.push_back(p);
  }
  return out;
}

Expected<std::vector<EurocImageEntry>> readEurocImageList(const fs::path& csv) {
  detail::LineReader in;
  LVI_RETURN_IF_ERROR(in.open(csv));
  std::vector<EurocImageEntry> out;
  std::string line;
  while (in.next(line)) {
    const std::string_view t = detail::trim(line);
    if (t.empty() || t.front() == '#') continue;
    const auto f = detail::split(t, ",", false);
    EurocImageEntry e;
    if (f.size() != 2 || f[1].empty() || !detail::parseNanosecondsToSeconds(f[0], e.stamp))
      return Status::ParseError(in.where() + ": expected 'timestamp_ns,filename'");
    if (!out.empty() && !(e.stamp > out.back().stamp)) return Status::ParseError(in.where() + ": time does not increase");
    e.filename = std::string(f[1]);
    out.push_back(e);
  }
  return out;
}

Expected<std::unique_ptr<DatasetSource>> openEuroc(const fs::path& dir, const OpenOptions& options) {
  fs::path mav;
  if (fs::is_directory(dir / "mav0")) mav = dir / "mav0";
  else if (fs::is_directory(dir / "imu0") || fs::is_directory(dir / "cam0")) mav = dir;
  else return Status::NotFound(dir.string() + ": no mav0/ (or imu0/, cam0/) folder: not an EuRoC sequence");

  SensorRig rig;
  SE3d T_body_imu = SE3d::identity();
  if (fs::exists(mav / "imu0" / "sensor.yaml")) {
    auto y = readEurocSensorYaml(mav / "imu0" / "sensor.yaml");
    if (!y) return y.status();
    T_body_imu = y->T_body_sensor;
    if (y->rate_hz > 0) rig.imu_rate_hz = y->rate_hz;
    if (y->has_noise) {
      rig.imu_noise.gyro_noise_density = y->gyroscope_noise_density;
      rig.imu_noise.gyro_random_walk = y->gyroscope_random_walk;
      rig.imu_noise.acc_noise_density = y->accelerometer_noise_density;
      rig.imu_noise.acc_random_walk = y->accelerometer_random_walk;
    }
  }
  if (fs::exists(mav / "cam0" / "sensor.yaml")) {
    auto y = readEurocSensorYaml(mav / "cam0" / "sensor.yaml");
    if (!y) return y.status();
    rig.T_imu_cam = T_body_imu.inverse() * y->T_body_sensor;
    if (y->rate_hz > 0) rig.camera_rate_hz = y->rate_hz;
    applyCameraYaml(*y, rig.camera);
  }

  if (fs::exists(mav / "cam1" / "sensor.yaml")) {
    auto y = readEurocSensorYaml(mav / "cam1" / "sensor.yaml");
    if (!y) return y.status();
    rig.T_imu_cam1 = T_body_imu.inverse() * y->T_body_sensor;
    applyCameraYaml(*y, rig.camera1);
  }

  std::vector<std::unique_ptr<DatasetSource>> streams;
  std::vector<std::string> names;
  std::vector<std::string> notes;
  if (options.imu && fs::exists(mav / "imu0" / "data.csv")) {
    auto st = std::make_shared<detail::CsvStreamState>();
    LVI_RETURN_IF_ERROR(st->reader.open(mav / "imu0" / "data.csv"));
    streams.push_back(detail::makeCsvStream(
        st,
        [](std::string_view t, SensorEvent& ev) {
          ImuSample s;
          if (!parseImuLine(t, s)) return false;
          ev = s;
          return true;
        },
        [](std::string_view t, std::size_t) { return !t.empty() && t.front() == '#'; }, false));
    names.push_back((mav / "imu0" / "data.csv").string());
  }
  if (options.images) {
    for (int cam = 0; cam < 2; ++cam) {
      const fs::path cd = mav / ("cam" + std::to_string(cam));
      if (!fs::exists(cd / "data.csv")) continue;
      if (!haveImageCodecs()) {
        notes.push_back(cd.filename().string() + " skipped: lvi_slam was built without OpenCV");
        continue;
      }
      auto list = readEurocImageList(cd / "data.csv");
      if (!list) return list.status();
      auto entries = std::make_shared<std::vector<EurocImageEntry>>(std::move(*list));
      auto i = std::make_shared<std::size_t>(0);
      streams.push_back(detail::makeSource([entries, i, cd, cam]() -> Expected<std::optional<SensorEvent>> {
        if (*i >= entries->size()) return detail::endOfStream();
        const auto& e = (*entries)[(*i)++];
        auto img = readGrayImage(cd / "data" / e.filename, e.stamp);
        if (!img) return img.status();
        return detail::yield(CameraFrame{cam, std::move(*img)});
      }));
      names.push_back((cd / "data.csv").string());
    }
  }
  if (options.ground_truth && fs::exists(mav / "state_groundtruth_estimate0" / "data.csv")) {
    auto st = std::make_shared<detail::CsvStreamState>();
    LVI_RETURN_IF_ERROR(st->reader.open(mav / "state_groundtruth_estimate0" / "data.csv"));
    streams.push_back(detail::makeCsvStream(
        st,
        [](std::string_view t, SensorEvent& ev) {
          EurocGroundTruth g;
          if (!parseGroundTruthLine(t, g)) return false;
          ev = GroundTruthPose{g.stamp, g.T_world_body};
          return true;
        },
        [](std::string_view t, std::size_t) { return !t.empty() && t.front() == '#'; }, true));
    names.push_back((mav / "state_groundtruth_estimate0" / "data.csv").string());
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

void writeMatrixYaml(std::ostream& out, const SE3d& T) {
  const Eigen::Matrix4d M = T.matrix();
  out << "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) out << detail::fmt(M(r, c)) << (r == 3 && c == 3 ? "]\n" : ", ");
    if (r < 3) out << "\n         ";
  }
}

class EurocWriter final : public DatasetWriter {
 public:
  EurocWriter(fs::path root, SensorRig rig)
      : mav_(std::move(root) / "mav0"), rig_(std::move(rig)), stereo_(rig_.camera1.fx != 0.0) {}
  Status init() {
    LVI_RETURN_IF_ERROR(detail::ensureDirectory(mav_ / "imu0"));
    LVI_RETURN_IF_ERROR(detail::ensureDirectory(mav_ / "cam0" / "data"));
    if (stereo_) {
      LVI_RETURN_IF_ERROR(detail::ensureDirectory(mav_ / "cam1" / "data"));
      LVI_RETURN_IF_ERROR(detail::openForWrite(mav_ / "cam1" / "data.csv", cam1_));
      cam1_ << "#timestamp [ns],filename\n";
    }
    LVI_RETURN_IF_ERROR(detail::ensureDirectory(mav_ / "state_groundtruth_estimate0"));
    LVI_RETURN_IF_ERROR(detail::openForWrite(mav_ / "imu0" / "data.csv", imu_));
    LVI_RETURN_IF_ERROR(detail::openForWrite(mav_ / "cam0" / "data.csv", cam_));
    LVI_RETURN_IF_ERROR(detail::openForWrite(mav_ / "state_groundtruth_estimate0" / "data.csv", gt_));
    imu_ << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
            "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]\n";
    cam_ << "#timestamp [ns],filename\n";
    gt_ << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
           "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
           "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
    return Status::Ok();
  }
  Status writeImu(const ImuSample& s) override {
    if (finished_) return Status::FailedPrecondition("EuRoC writer: write after finish()");
    if (!s.isFinite()) return Status::InvalidArgument("EuRoC writer: non-finite IMU sample");
    const std::int64_t ns = detail::secondsToNanoseconds(s.stamp);
    if (stats_.imu > 0 && ns <= last_imu_ns_) return Status::InvalidArgument("EuRoC writer: IMU stamp does not increase");
    imu_ << ns;
    for (int i = 0; i < 3; ++i) imu_ << ',' << detail::fmt(s.gyro_imu[i]);
    for (int i = 0; i < 3; ++i) imu_ << ',' << detail::fmt(s.acc_imu[i]);
    imu_ << '\n';
    last_imu_ns_ = ns;
    ++stats_.imu;
    return Status::Ok();
  }
  Status writeLidar(const PointCloud&) override {
    ++stats_.ignored_lidar;  // EuRoC has no LiDAR
    return Status::Ok();
  }
  // Camera 1 (cam1/data/<ns>.png) when the rig has camera1; otherwise ignored (counted).
  Status writeCameraImage(int camera_id, const GrayImage& image) override {
    if (camera_id == 0) return writeImage(image);
    if (finished_) return Status::FailedPrecondition("EuRoC writer: write after finish()");
    if (camera_id != 1 || !stereo_ || !haveImageCodecs()) {
      ++stats_.ignored_images;
      return Status::Ok();
    }
    const std::int64_t ns = detail::secondsToNanoseconds(image.stamp);
    if (images1_ > 0 && ns <= last_img1_ns_) return Status::InvalidArgument("EuRoC writer: cam1 image stamp does not increase");
    const std::string name = std::to_string(ns) + ".png";
    LVI_RETURN_IF_ERROR(writeGrayPng(mav_ / "cam1" / "data" / name, image));
    cam1_ << ns << ',' << name << '\n';
    last_img1_ns_ = ns;
    ++images1_;
    ++stats_.images;
    return Status::Ok();
  }
  Status writeImage(const GrayImage& image) override {
    if (finished_) return Status::FailedPrecondition("EuRoC writer: write after finish()");
    if (!haveImageCodecs()) {
      ++stats_.ignored_images;
      return Status::Ok();
    }
    const std::int64_t ns = detail::secondsToNanoseconds(image.stamp);
    if (images0_ > 0 && ns <= last_img_ns_) return Status::InvalidArgument("EuRoC writer: image stamp does not increase");
    const std::string name = std::to_string(ns) + ".png";
    LVI_RETURN_IF_ERROR(writeGrayPng(mav_ / "cam0" / "data" / name, image));
    cam_ << ns << ',' << name << '\n';
    if (rig_.camera.width == 0) {
      rig_.camera.width = image.width;
      rig_.camera.height = image.height;
    }
    last_img_ns_ = ns;
    ++images0_;
    ++stats_.images;
    return Status::Ok();
  }
  Status writeGroundTruth(double stamp, const SE3d& T) override {
    if (finished_) return Status::FailedPrecondition("EuRoC writer: write after finish()");
    if (!std::isfinite(stamp) || !T.isFinite()) return Status::InvalidArgument("EuRoC writer: non-finite ground truth");
    if (cur_ && !(stamp > cur_->stamp)) return Status::InvalidArgument("EuRoC writer: ground-truth stamp does not increase");
    if (cur_) {
      // Central difference for the current row, one-sided at the first.
      const Entry& a = prev_ ? *prev_ : *cur_;
      writeGtRow(*cur_, (T.translation() - a.T.translation()) / (stamp - a.stamp));
      prev_ = cur_;
    }
    cur_ = Entry{stamp, T};
    ++stats_.ground_truth;
    return Status::Ok();
  }
  Status finish() override {
    if (finished_) return Status::Ok();
    finished_ = true;
    if (cur_) {
      Eigen::Vector3d v = Eigen::Vector3d::Zero();
      if (prev_) v = (cur_->T.translation() - prev_->T.translation()) / (cur_->stamp - prev_->stamp);
      writeGtRow(*cur_, v);
    }
    LVI_RETURN_IF_ERROR(detail::checkWritten(mav_ / "imu0" / "data.csv", imu_));
    LVI_RETURN_IF_ERROR(detail::checkWritten(mav_ / "cam0" / "data.csv", cam_));
    if (stereo_) LVI_RETURN_IF_ERROR(detail::checkWritten(mav_ / "cam1" / "data.csv", cam1_));
    LVI_RETURN_IF_ERROR(detail::checkWritten(mav_ / "state_groundtruth_estimate0" / "data.csv", gt_));
    {
      std::ofstream y;
      const fs::path p = mav_ / "imu0" / "sensor.yaml";
      LVI_RETURN_IF_ERROR(detail::openForWrite(p, y));
      y << "#Default imu sensor yaml file (written by lvi_slam)\nsensor_type: imu\ncomment: lvi_slam IMU\n\n"
           "# Sensor extrinsics wrt. the body-frame.\n";
      writeMatrixYaml(y, SE3d::identity());
      const auto& n = rig_.imu_noise;
      y << "rate_hz: " << detail::fmt(rig_.imu_rate_hz) << "\n\n# inertial sensor noise model parameters (static)\n"
        << "gyroscope_noise_density: " << detail::fmt(n.gyro_noise_density) << "     # [ rad / s / sqrt(Hz) ]\n"
        << "gyroscope_random_walk: " << detail::fmt(n.gyro_random_walk) << "       # [ rad / s^2 / sqrt(Hz) ]\n"
        << "accelerometer_noise_density: " << detail::fmt(n.acc_noise_density) << "  # [ m / s^2 / sqrt(Hz) ]\n"
        << "accelerometer_random_walk: " << detail::fmt(n.acc_random_walk) << "    # [ m / s^3 / sqrt(Hz) ]\n";
      LVI_RETURN_IF_ERROR(detail::checkWritten(p, y));
    }
    LVI_RETURN_IF_ERROR(writeCameraYaml(mav_ / "cam0" / "sensor.yaml", rig_.camera, rig_.T_imu_cam, "camera"));
    if (stereo_)
      LVI_RETURN_IF_ERROR(writeCameraYaml(mav_ / "cam1" / "sensor.yaml", rig_.camera1, rig_.T_imu_cam1, "camera 1 (stereo)"));
    {
      std::ofstream y;
      const fs::path p = mav_ / "state_groundtruth_estimate0" / "sensor.yaml";
      LVI_RETURN_IF_ERROR(detail::openForWrite(p, y));
      y << "# General sensor definitions.\nsensor_type: visual-inertial\ncomment: lvi_slam simulator ground truth\n\n";
      writeMatrixYaml(y, SE3d::identity());
      LVI_RETURN_IF_ERROR(detail::checkWritten(p, y));
    }
    std::ofstream b;
    LVI_RETURN_IF_ERROR(detail::openForWrite(mav_ / "body.yaml", b));
    b << "comment: lvi_slam simulated body (body frame = imu0)\n";
    return detail::checkWritten(mav_ / "body.yaml", b);
  }

 private:
  struct Entry {
    double stamp;
    SE3d T;
  };
  void writeGtRow(const Entry& e, const Eigen::Vector3d& v) {
    const auto& q = e.T.so3().quaternion();
    const auto& t = e.T.translation();
    gt_ << detail::secondsToNanoseconds(e.stamp) << ',' << detail::fmt(t.x()) << ',' << detail::fmt(t.y()) << ','
        << detail::fmt(t.z()) << ',' << detail::fmt(q.w()) << ',' << detail::fmt(q.x()) << ',' << detail::fmt(q.y())
        << ',' << detail::fmt(q.z()) << ',' << detail::fmt(v.x()) << ',' << detail::fmt(v.y()) << ','
        << detail::fmt(v.z()) << ",0,0,0,0,0,0\n";
  }

  Status writeCameraYaml(const fs::path& p, const CameraCalib& c, const SE3d& T_imu_cam, const char* comment) const {
    std::ofstream y;
    LVI_RETURN_IF_ERROR(detail::openForWrite(p, y));
    y << "# General sensor definitions.\nsensor_type: camera\ncomment: lvi_slam " << comment << "\n\n"
         "# Sensor extrinsics wrt. the body-frame.\n";
    writeMatrixYaml(y, T_imu_cam);
    y << "\n# Camera specific definitions.\nrate_hz: " << detail::fmt(rig_.camera_rate_hz) << "\nresolution: ["
      << c.width << ", " << c.height << "]\ncamera_model: pinhole\nintrinsics: [" << detail::fmt(c.fx) << ", "
      << detail::fmt(c.fy) << ", " << detail::fmt(c.cx) << ", " << detail::fmt(c.cy)
      << "] #fu, fv, cu, cv\ndistortion_model: radial-tangential\ndistortion_coefficients: [" << detail::fmt(c.k1)
      << ", " << detail::fmt(c.k2) << ", " << detail::fmt(c.p1) << ", " << detail::fmt(c.p2) << "]\n";
    return detail::checkWritten(p, y);
  }

  fs::path mav_;
  SensorRig rig_;
  bool stereo_ = false;
  std::ofstream imu_, cam_, cam1_, gt_;
  std::size_t images0_ = 0, images1_ = 0;
  std::int64_t last_img1_ns_ = 0;
  std::optional<Entry> prev_, cur_;
  std::int64_t last_imu_ns_ = 0, last_img_ns_ = 0;
  bool finished_ = false;
};

}  // namespace

Expected<std::unique_ptr<DatasetWriter>> makeEurocWriter(const fs::path& dir, const SensorRig& rig) {
  LVI_RETURN_IF_ERROR(rig.validate());
  auto w = std::make_unique<EurocWriter>(dir, rig);
  LVI_RETURN_IF_ERROR(w->init());
  return std::unique_ptr<DatasetWriter>(std::move(w));
}

}  // namespace lvi::io
