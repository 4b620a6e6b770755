// YAML → RunConfig. Every key is checked against the schema (unknown keys are errors, so a typo
// never silently falls back to a default); every number must be finite.
#include "lvi_example/run_config.hpp"

#include <cmath>
#include <exception>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace lvi::example {
namespace {

constexpr std::size_t kMaxYamlBytes = 1 << 20;
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

std::string scalarText(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  if (n.IsSequence()) return "a sequence";
  if (n.IsMap()) return "a map";
  return "null";
}

// A map of the document with the keys that were read, so that unknown keys can be reported.
class Section {
 public:
  Section(YAML::Node node, std::string path) : node_(std::move(node)), path_(std::move(path)) {}

  const std::string& path() const { return path_; }
  std::string where(const char* key) const { return path_.empty() ? key : path_ + "." + key; }

  // The child `key`, or an undefined node when absent (null values count as absent).
  YAML::Node get(const char* key) {
    seen_.insert(key);
    const YAML::Node& cn = node_;  // const access never inserts the key
    YAML::Node c = cn[key];
    if (!c.IsDefined() || c.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
    return c;
  }

  bool has(const char* key) const {
    const YAML::Node& cn = node_;
    YAML::Node c = cn[key];
    return c.IsDefined() && !c.IsNull();
  }

  Status number(const char* key, double* out, double lo = -HUGE_VAL, double hi = HUGE_VAL) {
    YAML::Node c = get(key);
    if (!c.IsDefined()) return Status::Ok();
    return toNumber(c, where(key), out, lo, hi);
  }

  Status integer(const char* key, int* out, int lo, int hi) {
    double d = 0.0;
    YAML::Node c = get(key);
    if (!c.IsDefined()) return Status::Ok();
    LVI_RETURN_IF_ERROR(toNumber(c, where(key), &d, lo, hi));
    if (d != std::floor(d)) return Status::ParseError(where(key) + ": expects an integer, got " + c.Scalar());
    *out = static_cast<int>(d);
    return Status::Ok();
  }

  Status size(const char* key, std::size_t* out, double hi) {
    int v = static_cast<int>(*out);
    LVI_RETURN_IF_ERROR(integer(key, &v, 0, static_cast<int>(hi)));
    *out = static_cast<std::size_t>(v);
    return Status::Ok();
  }

  Status boolean(const char* key, bool* out) {
    YAML::Node c = get(key);
    if (!c.IsDefined()) return Status::Ok();
    bool b = false;
    if (!c.IsScalar() || !YAML::convert<bool>::decode(c, b))
      return Status::ParseError(where(key) + ": expects true or false, got " + scalarText(c));
    *out = b;
    return Status::Ok();
  }

  Status text(const char* key, std::string* out) {
    YAML::Node c = get(key);
    if (!c.IsDefined()) return Status::Ok();
    if (!c.IsScalar()) return Status::ParseError(where(key) + ": expects a string, got " + scalarText(c));
    *out = c.Scalar();
    return Status::Ok();
  }

  // A fixed-length list of finite numbers.
  Status numbers(const char* key, std::size_t n, std::vector<double>* out, bool* present) {
    YAML::Node c = get(key);
    *present = c.IsDefined();
    if (!*present) return Status::Ok();
    return toNumbers(c, where(key), n, out);
  }

  Status vec3(const char* key, Eigen::Vector3d* out) {
    std::vector<double> v;
    bool present = false;
    LVI_RETURN_IF_ERROR(numbers(key, 3, &v, &present));
    if (present) *out = Eigen::Vector3d(v[0], v[1], v[2]);
    return Status::Ok();
  }

  // An optional sub-map; *present tells whether it was there.
  Status child(const char* key, Section* out, bool* present) {
    YAML::Node c = get(key);
    *present = c.IsDefined();
    if (!*present) return Status::Ok();
    if (!c.IsMap()) return Status::ParseError(where(key) + ": expects a map, got " + scalarText(c));
    *out = Section(c, where(key));
    return Status::Ok();
  }

  // Unknown keys are errors (listing the known ones).
  Status finish() const {
    for (auto it = node_.begin(); it != node_.end(); ++it) {
      if (!it->first.IsScalar())
        return Status::ParseError((path_.empty() ? std::string("top level") : path_) + ": a key must be a string");
      const std::string k = it->first.Scalar();
      if (seen_.count(k) == 0) {
        std::string known;
        for (const auto& s : seen_) known += (known.empty() ? "" : ", ") + s;
        return Status::ParseError(where(k.c_str()) + ": unknown key (known here: " + known + ")");
      }
    }
    return Status::Ok();
  }

  static Status toNumber(const YAML::Node& c, const std::string& where, double* out, double lo, double hi) {
    double d = 0.0;
    if (!c.IsScalar() || !YAML::convert<double>::decode(c, d))
      return Status::ParseError(where + ": expects a number, got " + scalarText(c));
    if (!std::isfinite(d)) return Status::ParseError(where + ": expects a finite number, got " + c.Scalar());
    if (d < lo || d > hi) {
      std::ostringstream s;
      s << where << ": " << d << " is outside [" << lo << ", " << hi << "]";
      return Status::ParseError(s.str());
    }
    *out = d;
    return Status::Ok();
  }

  static Status toNumbers(const YAML::Node& c, const std::string& where, std::size_t n,
                          std::vector<double>* out) {
    if (!c.IsSequence() || c.size() != n)
      return Status::ParseError(where + ": expects a list of " + std::to_string(n) + " numbers");
    out->assign(n, 0.0);
    for (std::size_t i = 0; i < n; ++i)
      LVI_RETURN_IF_ERROR(toNumber(c[i], where + "[" + std::to_string(i) + "]", &(*out)[i], -HUGE_VAL, HUGE_VAL));
    return Status::Ok();
  }

 private:
  YAML::Node node_;
  std::string path_;
  std::set<std::string> seen_;
};

// A rigid transform: {translation: [x,y,z], rpy_deg: [roll,pitch,yaw]} (R = Rz(yaw) Ry(pitch)
// Rx(roll)), {translation, quaternion_wxyz: [w,x,y,z]}, or {matrix: [12 or 16 numbers, row-major]}.
Status parseTransform(Section s, SE3d* out) {
  std::vector<double> t, rpy, q, m;
  bool has_t = false, has_rpy = false, has_q = false, has_m = false;
  LVI_RETURN_IF_ERROR(s.numbers("translation", 3, &t, &has_t));
  LVI_RETURN_IF_ERROR(s.numbers("rpy_deg", 3, &rpy, &has_rpy));
  LVI_RETURN_IF_ERROR(s.numbers("quaternion_wxyz", 4, &q, &has_q));
  YAML::Node mat = s.get("matrix");
  has_m = mat.IsDefined();
  if (has_m) {
    const std::size_t n = mat.IsSequence() ? mat.size() : 0;
    if (n != 12 && n != 16) return Status::ParseError(s.where("matrix") + ": expects 12 or 16 numbers (row-major)");
    LVI_RETURN_IF_ERROR(Section::toNumbers(mat, s.where("matrix"), n, &m));
  }
  LVI_RETURN_IF_ERROR(s.finish());
  if (static_cast<int>(has_rpy) + static_cast<int>(has_q) + static_cast<int>(has_m) > 1)
    return Status::ParseError(s.where("rpy_deg") + ": give one of rpy_deg, quaternion_wxyz or matrix");
  if (has_m && has_t) return Status::ParseError(s.where("matrix") + ": give either matrix or translation");
  if (has_m) {
    Eigen::Matrix3d R;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R(r, c) = m[static_cast<std::size_t>(4 * r + c)];
    if (m.size() == 16 && (m[12] != 0.0 || m[13] != 0.0 || m[14] != 0.0 || m[15] != 1.0))
      return Status::ParseError(s.where("matrix") + ": the last row must be 0 0 0 1");
    if (!((R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-4) || !(R.determinant() > 0.0))
      return Status::ParseError(s.where("matrix") + ": the rotation block is not a rotation (RᵀR ≠ I or det ≤ 0)");
    *out = SE3d(SO3d(R), Eigen::Vector3d(m[3], m[7], m[11]));
    return Status::Ok();
  }
  Eigen::Quaterniond rot = Eigen::Quaterniond::Identity();
  if (has_rpy) {
    rot = Eigen::AngleAxisd(rpy[2] * kDegToRad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(rpy[1] * kDegToRad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy[0] * kDegToRad, Eigen::Vector3d::UnitX());
  } else if (has_q) {
    auto so3 = SO3d::fromQuaternion(Eigen::Quaterniond(q[0], q[1], q[2], q[3]), 1e-3);
    if (!so3) return Status::ParseError(s.where("quaternion_wxyz") + ": " + so3.status().message());
    rot = so3->quaternion();
  }
  const Eigen::Vector3d trans = has_t ? Eigen::Vector3d(t[0], t[1], t[2]) : Eigen::Vector3d::Zero();
  *out = SE3d(rot, trans);
  return Status::Ok();
}

Status parseModules(Section s, ModuleSwitches* m) {
  LVI_RETURN_IF_ERROR(s.boolean("imu", &m->imu));
  LVI_RETURN_IF_ERROR(s.boolean("lidar", &m->lidar));
  LVI_RETURN_IF_ERROR(s.boolean("vision", &m->vision));
  LVI_RETURN_IF_ERROR(s.boolean("backend", &m->backend));
  LVI_RETURN_IF_ERROR(s.boolean("loop_closure", &m->loop_closure));
  return s.finish();
}

Status parseImu(Section s, RunConfig* cfg) {
  imu::ImuParams& p = cfg->lio.imu;
  // Any of the four densities given (even at the default value): the dataset's are not used.
  for (const char* k : {"gyro_noise_density", "acc_noise_density", "gyro_bias_random_walk", "acc_bias_random_walk"})
    cfg->has_imu_noise = cfg->has_imu_noise || s.has(k);
  LVI_RETURN_IF_ERROR(s.number("gyro_noise_density", &p.gyro_noise_density, 0.0));
  LVI_RETURN_IF_ERROR(s.number("acc_noise_density", &p.acc_noise_density, 0.0));
  LVI_RETURN_IF_ERROR(s.number("gyro_bias_random_walk", &p.gyro_bias_random_walk, 0.0));
  LVI_RETURN_IF_ERROR(s.number("acc_bias_random_walk", &p.acc_bias_random_walk, 0.0));
  LVI_RETURN_IF_ERROR(s.number("integration_noise_density", &p.integration_noise_density, 0.0));
  LVI_RETURN_IF_ERROR(s.vec3("gravity", &p.gravity_world));
  LVI_RETURN_IF_ERROR(s.number("max_dt", &p.max_dt, 0.0));
  LVI_RETURN_IF_ERROR(s.number("gyro_saturation", &p.gyro_saturation, 0.0));
  LVI_RETURN_IF_ERROR(s.number("acc_saturation", &p.acc_saturation, 0.0));
  LVI_RETURN_IF_ERROR(s.number("init_window", &cfg->lio.init_window, 0.0));
  return s.finish();
}

Status parseExtrinsics(Section s, RunConfig* cfg) {
  Section t({}, "");
  bool present = false;
  LVI_RETURN_IF_ERROR(s.child("T_imu_lidar", &t, &present));
  if (present) {
    LVI_RETURN_IF_ERROR(parseTransform(t, &cfg->lio.T_imu_lidar));
    cfg->has_T_imu_lidar = true;
  }
  LVI_RETURN_IF_ERROR(s.child("T_imu_cam", &t, &present));
  if (present) {
    LVI_RETURN_IF_ERROR(parseTransform(t, &cfg->T_imu_cam));
    cfg->has_T_imu_cam = true;
  }
  return s.finish();
}

Status parseLidar(Section s, RunConfig* cfg) {
  PreprocessConfig& p = cfg->lio.preprocess;
  LVI_RETURN_IF_ERROR(s.text("model", &cfg->lidar_model));
  LVI_RETURN_IF_ERROR(s.boolean("deskew", &cfg->lio.deskew));
  LVI_RETURN_IF_ERROR(s.number("min_range", &p.min_range, 0.0));
  LVI_RETURN_IF_ERROR(s.number("max_range", &p.max_range, 0.0));
  LVI_RETURN_IF_ERROR(s.number("voxel_size", &p.voxel_size, 0.0));
  LVI_RETURN_IF_ERROR(s.number("scan_period", &p.scan_period, 0.0));
  LVI_RETURN_IF_ERROR(s.number("max_time_offset", &p.max_time_offset, 0.0));
  LVI_RETURN_IF_ERROR(s.boolean("kitti_vertical_correction", &p.kitti_vertical_correction));
  LVI_RETURN_IF_ERROR(s.number("kitti_correction_deg", &p.kitti_correction_deg, -10.0, 10.0));
  std::string v;
  LVI_RETURN_IF_ERROR(s.text("time_mode", &v));
  if (!v.empty()) {
    if (v == "keep") p.time_mode = PointTimeMode::kKeep;
    else if (v == "from_azimuth") p.time_mode = PointTimeMode::kFromAzimuth;
    else if (v == "from_index") p.time_mode = PointTimeMode::kFromIndex;
    else if (v == "auto") p.time_mode = PointTimeMode::kAuto;
    else return Status::ParseError(s.where("time_mode") + ": '" + v + "' is not keep, from_azimuth, from_index or auto");
  }
  v.clear();
  LVI_RETURN_IF_ERROR(s.text("spin_direction", &v));
  if (!v.empty()) {
    if (v == "ccw" || v == "counter_clockwise") p.spin_direction = SpinDirection::kCounterClockwise;
    else if (v == "cw" || v == "clockwise") p.spin_direction = SpinDirection::kClockwise;
    else return Status::ParseError(s.where("spin_direction") + ": '" + v + "' is not ccw or cw");
  }
  return s.finish();
}

Status parseMap(Section s, RunConfig* cfg) {
  VoxelMapConfig& m = cfg->lio.map;
  LVI_RETURN_IF_ERROR(s.number("voxel_size", &m.voxel_size, 0.0));
  LVI_RETURN_IF_ERROR(s.integer("max_points_per_voxel", &m.max_points_per_voxel, 1, 100000));
  LVI_RETURN_IF_ERROR(s.number("min_point_distance", &m.min_point_distance, 0.0));
  LVI_RETURN_IF_ERROR(s.number("max_distance", &m.max_distance, 0.0));
  LVI_RETURN_IF_ERROR(s.integer("neighbour_layers", &m.neighbour_layers, 0, 16));
  LVI_RETURN_IF_ERROR(s.number("insert_voxel", &cfg->lio.map_insert_voxel, 0.0));
  return s.finish();
}

Status parseRegistration(Section s, RunConfig* cfg) {
  ScanToMapConfig& r = cfg->lio.scan_to_map;
  LVI_RETURN_IF_ERROR(s.integer("num_neighbours", &r.num_neighbours, 1, 1000));
  LVI_RETURN_IF_ERROR(s.number("max_neighbour_distance", &r.max_neighbour_distance, 0.0));
  LVI_RETURN_IF_ERROR(s.number("max_residual", &r.max_residual, 0.0));
  LVI_RETURN_IF_ERROR(s.number("point_sigma", &r.point_sigma, 0.0));
  LVI_RETURN_IF_ERROR(s.boolean("range_bearing_noise", &r.range_bearing_noise));
  LVI_RETURN_IF_ERROR(s.number("sigma_range", &r.sigma_range, 0.0));
  LVI_RETURN_IF_ERROR(s.number("sigma_bearing", &r.sigma_bearing, 0.0));
  LVI_RETURN_IF_ERROR(s.number("sigma_plane", &r.sigma_plane, 0.0));
  LVI_RETURN_IF_ERROR(s.size("min_matched_points", &cfg->lio.min_matched_points, 1e9));
  LVI_RETURN_IF_ERROR(s.integer("max_iterations", &cfg->lio.filter.max_iterations, 1, 1000));
  LVI_RETURN_IF_ERROR(s.number("convergence_eps", &cfg->lio.filter.convergence_eps, 0.0));
  return s.finish();
}

Status parseOdometry(Section s, RunConfig* cfg) {
  LioConfig& c = cfg->lio;
  LVI_RETURN_IF_ERROR(s.number("init_velocity_std", &c.init_velocity_std, 0.0));
  LVI_RETURN_IF_ERROR(s.number("init_gyro_bias_std", &c.init_gyro_bias_std, 0.0));
  LVI_RETURN_IF_ERROR(s.number("init_acc_bias_std", &c.init_acc_bias_std, 0.0));
  LVI_RETURN_IF_ERROR(s.number("init_gravity_std", &c.init_gravity_std, 0.0));
  LVI_RETURN_IF_ERROR(s.number("init_attitude_std", &c.init_attitude_std, 0.0));
  LVI_RETURN_IF_ERROR(s.number("cv_rotation_std", &c.cv_rotation_std, 0.0));
  LVI_RETURN_IF_ERROR(s.number("cv_position_std", &c.cv_position_std, 0.0));
  return s.finish();
}

// camera.intrinsics: all of width height fx fy cx cy, optional distortion_model + distortion.
Status parseIntrinsics(Section s, vision::CameraIntrinsics* c) {
  vision::CameraIntrinsics k;
  const char* required[] = {"width", "height", "fx", "fy", "cx", "cy"};
  for (const char* key : required)
    if (!s.has(key))
      return Status::ParseError(s.where(key) + ": missing (the intrinsics need all of width, height, fx, fy, cx, cy)");
  LVI_RETURN_IF_ERROR(s.integer("width", &k.width, 1, 100000));
  LVI_RETURN_IF_ERROR(s.integer("height", &k.height, 1, 100000));
  LVI_RETURN_IF_ERROR(s.number("fx", &k.fx, 1e-9));
  LVI_RETURN_IF_ERROR(s.number("fy", &k.fy, 1e-9));
  LVI_RETURN_IF_ERROR(s.number("cx", &k.cx));
  LVI_RETURN_IF_ERROR(s.number("cy", &k.cy));
  std::string model;
  LVI_RETURN_IF_ERROR(s.text("distortion_model", &model));
  std::vector<double> d;
  bool has_d = false;
  LVI_RETURN_IF_ERROR(s.numbers("distortion", 4, &d, &has_d));
  if (model.empty()) model = has_d ? "radtan" : "none";
  if (model == "none") k.model = vision::DistortionModel::kNone;
  else if (model == "radtan" || model == "radial-tangential" || model == "plumb_bob") k.model = vision::DistortionModel::kRadialTangential;
  else if (model == "equidistant" || model == "fisheye") k.model = vision::DistortionModel::kEquidistant;
  else return Status::ParseError(s.where("distortion_model") + ": '" + model + "' is not none, radtan or equidistant");
  if (k.model != vision::DistortionModel::kNone && !has_d)
    return Status::ParseError(s.where("distortion") + ": missing ([k1, k2, p1, p2] or [k1, k2, k3, k4]) for model " + model);
  if (has_d) k.dist = {d[0], d[1], d[2], d[3]};
  LVI_RETURN_IF_ERROR(s.finish());
  const Status v = k.validate();
  if (!v.ok()) return Status::ParseError(s.path() + ": " + v.message());
  *c = k;
  return Status::Ok();
}

Status parseCamera(Section s, RunConfig* cfg) {
  vision::VisualUpdateConfig& v = cfg->lio.vision;
  Section in({}, "");
  bool present = false;
  LVI_RETURN_IF_ERROR(s.child("intrinsics", &in, &present));
  if (present) {
    LVI_RETURN_IF_ERROR(parseIntrinsics(std::move(in), &v.camera));
    cfg->has_camera_intrinsics = true;
  }
  cfg->has_camera_time_offset = s.has("time_offset");
  LVI_RETURN_IF_ERROR(s.number("time_offset", &v.time_offset, -10.0, 10.0));
  LVI_RETURN_IF_ERROR(s.integer("pyramid_levels", &v.pyramid_levels, 1, 6));
  LVI_RETURN_IF_ERROR(s.integer("iterations_per_level", &v.iterations_per_level, 1, 100));
  LVI_RETURN_IF_ERROR(s.integer("max_iterations", &v.max_iterations, 1, 100));
  LVI_RETURN_IF_ERROR(s.size("max_points_per_frame", &v.max_points_per_frame, 100000));
  LVI_RETURN_IF_ERROR(s.size("min_points", &v.min_points, 100000));
  LVI_RETURN_IF_ERROR(s.number("photometric_sigma", &v.photometric.sigma, 1e-9));
  LVI_RETURN_IF_ERROR(s.number("huber_delta", &v.photometric.huber_delta));
  LVI_RETURN_IF_ERROR(s.integer("grid_cell", &v.grid_cell, 4, 10000));
  LVI_RETURN_IF_ERROR(s.number("min_patch_gradient", &v.min_patch_gradient, 0.0));
  LVI_RETURN_IF_ERROR(s.number("min_depth", &v.min_depth, 1e-9));
  LVI_RETURN_IF_ERROR(s.number("max_depth", &v.max_depth, 1e-9));
  // Online calibration (docs/vision.md §8), off by default.
  LVI_RETURN_IF_ERROR(s.boolean("estimate_extrinsic", &v.estimate_extrinsic));
  LVI_RETURN_IF_ERROR(s.boolean("estimate_time_offset", &v.estimate_time_offset));
  LVI_RETURN_IF_ERROR(s.number("extrinsic_rotation_std", &v.extrinsic_rotation_std, 1e-12, 3.2));
  LVI_RETURN_IF_ERROR(s.number("extrinsic_translation_std", &v.extrinsic_translation_std, 1e-12, 100.0));
  LVI_RETURN_IF_ERROR(s.number("time_offset_std", &v.time_offset_std, 1e-12, 10.0));
  LVI_RETURN_IF_ERROR(s.number("extrinsic_rotation_walk", &v.extrinsic_rotation_walk, 0.0, 10.0));
  LVI_RETURN_IF_ERROR(s.number("extrinsic_translation_walk", &v.extrinsic_translation_walk, 0.0, 10.0));
  LVI_RETURN_IF_ERROR(s.number("time_offset_walk", &v.time_offset_walk, 0.0, 10.0));
  LVI_RETURN_IF_ERROR(s.integer("sim_width", &cfg->sim_camera_width, 0, 10000));
  LVI_RETURN_IF_ERROR(s.number("sim_rate_hz", &cfg->sim_camera_rate_hz, 0.0, 1000.0));
  if (cfg->sim_camera_width > 0 && cfg->sim_camera_width < 16)
    return Status::ParseError(s.where("sim_width") + ": must be 0 or >= 16 px");
  return s.finish();
}

Status parseDocument(const YAML::Node& root, RunConfig* cfg) {
  if (!root.IsDefined() || root.IsNull()) return Status::Ok();  // an empty document: all defaults
  if (!root.IsMap()) return Status::ParseError("the document must be a map of sections, got " + scalarText(root));
  Section top(root, "");
  LVI_RETURN_IF_ERROR(top.text("name", &cfg->name));
  struct Part {
    const char* key;
    Status (*parse)(Section, RunConfig*);
  };
  const Part parts[] = {
      {"modules", [](Section s, RunConfig* c) { return parseModules(std::move(s), &c->modules); }},
      {"imu", parseImu},
      {"extrinsics", parseExtrinsics},
      {"lidar", parseLidar},
      {"map", parseMap},
      {"registration", parseRegistration},
      {"odometry", parseOdometry},
      {"camera", parseCamera},
  };
  for (const Part& part : parts) {
    Section s({}, "");
    bool present = false;
    LVI_RETURN_IF_ERROR(top.child(part.key, &s, &present));
    if (present) LVI_RETURN_IF_ERROR(part.parse(std::move(s), cfg));
  }
  return top.finish();
}

}  // namespace

Status RunConfig::validate() const {
  if (!modules.imu && !modules.lidar)
    return Status::InvalidArgument("RunConfig: modules.imu and modules.lidar are both off");
  if (modules.loop_closure && !modules.backend) {
    // Loop closure needs the pose graph: not an error, the binaries switch it off and say so.
  }
  const Status s = lio.validate();
  if (!s.ok()) return Status::InvalidArgument("RunConfig: " + s.message());
  return Status::Ok();
}

Expected<RunConfig> parseRunConfigYaml(std::string_view text, const RunConfig& base) {
  if (text.size() > kMaxYamlBytes)
    return Status::ParseError("configuration is " + std::to_string(text.size()) + " bytes, more than the 1 MiB limit");
  RunConfig cfg = base;
  try {
    const YAML::Node root = YAML::Load(std::string(text));
    const Status s = parseDocument(root, &cfg);
    if (!s.ok()) return s;
  } catch (const YAML::Exception& e) {
    return Status::ParseError(std::string("YAML: ") + e.what());
  } catch (const std::exception& e) {
    return Status::ParseError(std::string("configuration: ") + e.what());
  } catch (...) {
    return Status::ParseError("configuration: unknown error while parsing");
  }
  const Status v = cfg.validate();
  if (!v.ok()) return v;
  return cfg;
}

Expected<RunConfig> parseRunConfigYaml(std::string_view text) { return parseRunConfigYaml(text, RunConfig{}); }

Expected<RunConfig> loadRunConfigFile(const std::filesystem::path& path, const RunConfig& base) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(path.string() + ": cannot open");
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::IoError(path.string() + ": read error");
  auto cfg = parseRunConfigYaml(ss.str(), base);
  if (!cfg) return Status(cfg.status().code(), path.string() + ": " + cfg.status().message());
  return cfg;
}

}  // namespace lvi::example
