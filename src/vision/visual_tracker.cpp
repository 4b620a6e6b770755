#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "lvi/vision/photometric_residual.hpp"
#include "lvi/vision/visual_update.hpp"

namespace lvi::vision {

namespace {
std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.3g", v);
  return buf;
}

// Mean |∇I| (central differences) over a size × size block centred at (u, v), level 0.
double meanGradient(const ImageF& img, double u, double v, int size) {
  const int h = size / 2;
  const int u0 = static_cast<int>(std::lround(u)) - h, v0 = static_cast<int>(std::lround(v)) - h;
  if (u0 < 1 || v0 < 1 || u0 + size + 1 >= img.width || v0 + size + 1 >= img.height) return 0.0;
  double sum = 0.0;
  for (int y = v0; y < v0 + size; ++y)
    for (int x = u0; x < u0 + size; ++x) {
      const double gx = 0.5 * (img.at(x + 1, y) - img.at(x - 1, y));
      const double gy = 0.5 * (img.at(x, y + 1) - img.at(x, y - 1));
      sum += std::sqrt(gx * gx + gy * gy);
    }
  return sum / (size * size);
}
}  // namespace

Status VisualUpdateConfig::validate() const {
  if (camera.width <= 0 || camera.height <= 0)
    return Status::FailedPrecondition(
        "VisualUpdateConfig: missing camera calibration (camera.width/height are 0): set the "
        "intrinsics and T_imu_cam");
  LVI_RETURN_IF_ERROR(camera.validate().withContext("VisualUpdateConfig.camera"));
  if (!T_imu_cam.isFinite()) return Status::InvalidArgument("VisualUpdateConfig: T_imu_cam is not finite");
  if (!std::isfinite(time_offset))
    return Status::InvalidArgument("VisualUpdateConfig: time_offset must be finite");
  if (pyramid_levels < 1 || pyramid_levels > 6)
    return Status::InvalidArgument("VisualUpdateConfig: pyramid_levels must be in [1, 6]");
  if (iterations_per_level < 1 || max_iterations < pyramid_levels)
    return Status::InvalidArgument(
        "VisualUpdateConfig: need iterations_per_level >= 1 and max_iterations >= pyramid_levels");
  if (!(level_step_eps > 0.0))
    return Status::InvalidArgument("VisualUpdateConfig: level_step_eps must be > 0");
  LVI_RETURN_IF_ERROR(photometric.validate().withContext("VisualUpdateConfig.photometric"));
  LVI_RETURN_IF_ERROR(map.validate().withContext("VisualUpdateConfig.map"));
  if (max_points_per_frame < 1 || min_points < 1)
    return Status::InvalidArgument("VisualUpdateConfig: max_points_per_frame and min_points must be >= 1");
  if (grid_cell < 4) return Status::InvalidArgument("VisualUpdateConfig: grid_cell must be >= 4 px");
  if (!(min_depth > 0.0 && max_depth > min_depth))
    return Status::InvalidArgument("VisualUpdateConfig: need 0 < min_depth < max_depth");
  if (!(border >= 0.0) || !(occlusion_margin >= 0.0) || !(min_patch_gradient >= 0.0))
    return Status::InvalidArgument("VisualUpdateConfig: border, occlusion_margin and "
                                   "min_patch_gradient must be >= 0");
  if (!(success_ncc > -1.0 && success_ncc < 1.0))
    return Status::InvalidArgument("VisualUpdateConfig: success_ncc must be in (-1, 1)");
  if (!(min_mean_intensity < max_mean_intensity) || !(max_clipped_fraction > 0.0) ||
      !(min_texture >= 0.0))
    return Status::InvalidArgument("VisualUpdateConfig: inconsistent image-check thresholds");
  {
    const double v[] = {extrinsic_rotation_std, extrinsic_translation_std, time_offset_std};
    for (double x : v)
      if (!(x > 0.0) || !std::isfinite(x))
        return Status::InvalidArgument(
            "VisualUpdateConfig: extrinsic_rotation_std [rad], extrinsic_translation_std [m] and "
            "time_offset_std [s] must be finite and > 0");
    const double w[] = {extrinsic_rotation_walk, extrinsic_translation_walk, time_offset_walk};
    for (double x : w)
      if (!(x >= 0.0) || !std::isfinite(x))
        return Status::InvalidArgument("VisualUpdateConfig: the calibration random walks must be finite and >= 0");
    if (!(max_time_offset > 0.0) || !std::isfinite(max_time_offset))
      return Status::InvalidArgument("VisualUpdateConfig: max_time_offset must be finite and > 0 s");
    if (!(calibration_information_scale > 0.0) || !std::isfinite(calibration_information_scale))
      return Status::InvalidArgument("VisualUpdateConfig: calibration_information_scale must be finite and > 0");
  }
  const int top = pyramid_levels - 1;
  if ((camera.width >> top) < 2 * photometric.patch_size ||
      (camera.height >> top) < 2 * photometric.patch_size)
    return Status::InvalidArgument("VisualUpdateConfig: the image is too small for " +
                                   std::to_string(pyramid_levels) + " pyramid levels");
  return Status::Ok();
}

VisualTracker::VisualTracker(const VisualUpdateConfig& config)
    : config_(config), T_imu_cam_(config.T_imu_cam), map_(config.map) {
  calibration_.T_imu_cam = config_.T_imu_cam;
  const double sr = config_.extrinsic_rotation_std, st = config_.extrinsic_translation_std;
  calibration_.covariance.diagonal() << sr * sr, sr * sr, sr * sr, st * st, st * st, st * st,
      config_.time_offset_std * config_.time_offset_std;
  for (int l = 0; l < config_.pyramid_levels; ++l)
    level_intr_.push_back(levelIntrinsics(config_.camera, l));
  terms_.resize(static_cast<std::size_t>(config_.pyramid_levels));
}

Expected<VisualTracker> VisualTracker::create(const VisualUpdateConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  return VisualTracker(config);
}

Status VisualTracker::prepare(const GrayImage& image, std::string* skip_reason) {
  skip_reason->clear();
  const auto& cam = config_.camera;
  if (image.width != cam.width || image.height != cam.height)
    return Status::InvalidArgument("VisualTracker: image is " + std::to_string(image.width) + "x" +
                                   std::to_string(image.height) + " but the calibration is " +
                                   std::to_string(cam.width) + "x" + std::to_string(cam.height));
  if (image.data.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height))
    return Status::InvalidArgument("VisualTracker: image data size != width * height");
  if (!std::isfinite(image.stamp)) return Status::InvalidArgument("VisualTracker: non-finite image stamp");
  double sum = 0.0;
  std::size_t clipped = 0;
  for (std::uint8_t v : image.data) {
    sum += v;
    clipped += (v <= 2 || v >= 253) ? 1 : 0;
  }
  const double n = static_cast<double>(image.data.size());
  const double mean = sum / n;
  if (mean < config_.min_mean_intensity) {
    *skip_reason = "black image (mean intensity " + num(mean) + ")";
    return Status::Ok();
  }
  if (mean > config_.max_mean_intensity) {
    *skip_reason = "saturated image (mean intensity " + num(mean) + ")";
    return Status::Ok();
  }
  if (static_cast<double>(clipped) / n > config_.max_clipped_fraction) {
    *skip_reason = "clipped image (" + num(100.0 * clipped / n) + "% of pixels black or saturated)";
    return Status::Ok();
  }
  auto pyr = ImagePyramid::create(image, config_.pyramid_levels);
  if (!pyr) return pyr.status();
  pyramid_ = std::move(*pyr);
  const ImageF& l1 = pyramid_.level(std::min(1, pyramid_.numLevels() - 1));
  double gsum = 0.0;
  std::size_t gn = 0;
  for (int v = 1; v + 1 < l1.height; v += 2)
    for (int u = 1; u + 1 < l1.width; u += 2) {
      gsum += std::abs(l1.at(u + 1, v) - l1.at(u - 1, v)) * 0.5 +
              std::abs(l1.at(u, v + 1) - l1.at(u, v - 1)) * 0.5;
      ++gn;
    }
  const double texture = gn ? gsum / static_cast<double>(gn) : 0.0;
  if (texture < config_.min_texture) {
    *skip_reason = "textureless image (mean gradient " + num(texture) + " grey/px)";
    return Status::Ok();
  }
  ++frame_;
  return Status::Ok();
}

int VisualTracker::selectPoints(const SE3d& T_world_imu_pred) {
  selected_.clear();
  anchors_.clear();
  for (auto& t : terms_) t.clear();
  level_ = config_.pyramid_levels - 1;
  calls_at_level_ = 0;
  have_last_ = false;
  const SE3d T_world_cam = T_world_imu_pred * T_imu_cam_;
  const SE3d T_cam_world = T_world_cam.inverse();
  const Eigen::Vector3d centre = T_world_cam.translation();
  const int ps = config_.photometric.patch_size;
  const double margin = 0.5 * ps + 1.0 + config_.border;
  struct Cand {
    std::size_t index;
    int ref;
    Eigen::Matrix2d A;
  };
  std::vector<Cand> cands;
  auto& pts = map_.points();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const VisualPoint& pt = pts[i];
    const Eigen::Vector3d p_cam = T_cam_world * pt.p_world;
    if (!(p_cam.z() > config_.min_depth)) continue;
    Eigen::Vector2d uv;
    if (!project(config_.camera, p_cam, &uv) || !config_.camera.inImage(uv, margin)) continue;
    const int ref = VisualMap::referenceIndex(pt, centre);
    if (ref < 0) continue;
    const PatchObservation& obs = pt.observations[static_cast<std::size_t>(ref)];
    Eigen::Matrix2d A;
    if (!affineWarp(config_.camera, obs.T_world_cam, obs.uv, T_world_cam, pt.p_world, pt.n_world, &A))
      continue;
    cands.push_back({i, ref, A});
  }
  // Evenly spread subsample when there are too many (deterministic).
  const std::size_t n = cands.size(), m = std::min(n, config_.max_points_per_frame);
  const int np = ps * ps;
  for (std::size_t k = 0; k < m; ++k) {
    const Cand& c = cands[(k * n) / m];
    selected_.push_back(c.index);
    const VisualPoint& pt = pts[c.index];
    const PatchObservation& obs = pt.observations[static_cast<std::size_t>(c.ref)];
    if (config_.estimateCalibration() && config_.calibration_anchored_patches) {
      PatchAnchor a;
      a.p_cam_ref = obs.T_world_cam.inverse() * pt.p_world;
      const SE3d T_world_imu_ref = obs.T_world_cam * obs.T_imu_cam.inverse();
      a.R_world_imu_ref = T_world_imu_ref.so3();
      a.p_world_imu_ref = T_world_imu_ref.translation();
      a.omega_imu_ref = obs.omega_imu;
      a.v_world_ref = obs.v_world;
      a.t_d_ref = obs.t_d;
      anchors_.push_back(a);
    }
    for (int l = 0; l < config_.pyramid_levels; ++l) {
      PatchTerm t;
      t.p_world = pt.p_world;
      t.reference = obs.patches.data() + static_cast<std::size_t>(l) * np;
      t.A_cur_ref = c.A;
      terms_[static_cast<std::size_t>(l)].push_back(t);
    }
  }
  return static_cast<int>(selected_.size());
}

const PhotometricSystem& VisualTracker::linearize(const SE3d& T_world_imu) {
  if (have_last_ && level_ > 0) {
    const double step = std::max(T_world_imu.so3().minus(T_last_.so3()).lpNorm<Eigen::Infinity>(),
                                 (T_world_imu.translation() - T_last_.translation()).lpNorm<Eigen::Infinity>());
    if (calls_at_level_ >= config_.iterations_per_level || step < config_.level_step_eps) {
      --level_;
      calls_at_level_ = 0;
    }
  }
  buildPhotometricSystem(pyramid_.level(level_), level_intr_[static_cast<std::size_t>(level_)],
                         T_world_imu, T_imu_cam_, terms_[static_cast<std::size_t>(level_)],
                         config_.photometric, brightness_, &system_, &scratch_);
  if (system_.patches_used > 0) brightness_ = system_.brightness;
  ++calls_at_level_;
  T_last_ = T_world_imu;
  have_last_ = true;
  return system_;
}

const PhotometricSystem& VisualTracker::linearizeCalibrated(const ImagePoseModel& model) {
  const SE3d T_world_imu = model.T_world_imu_at_image();
  const SE3d T_ic = model.T_imu_cam();
  if (have_last_ && level_ > 0) {
    const double step = std::max(
        {T_world_imu.so3().minus(T_last_.so3()).lpNorm<Eigen::Infinity>(),
         (T_world_imu.translation() - T_last_.translation()).lpNorm<Eigen::Infinity>(),
         T_ic.so3().minus(T_ic_last_.so3()).lpNorm<Eigen::Infinity>(),
         (T_ic.translation() - T_ic_last_.translation()).lpNorm<Eigen::Infinity>()});
    if (calls_at_level_ >= config_.iterations_per_level || step < config_.level_step_eps) {
      --level_;
      calls_at_level_ = 0;
    }
  }
  buildCalibratedPhotometricSystem(pyramid_.level(level_), level_intr_[static_cast<std::size_t>(level_)],
                                   model, terms_[static_cast<std::size_t>(level_)], config_.photometric,
                                   brightness_, &system_, &scratch_, anchors_.empty() ? nullptr : &anchors_);
  if (system_.patches_used > 0) brightness_ = system_.brightness;
  ++calls_at_level_;
  T_last_ = T_world_imu;
  T_ic_last_ = T_ic;
  have_last_ = true;
  return system_;
}

void VisualTracker::finishFrame(const SE3d& T_world_imu, bool updated,
                                const std::vector<Eigen::Vector3d>& candidates_world,
                                const NormalFunction& normal_of, VisualFrame* frame) {
  const SE3d T_world_cam = T_world_imu * T_imu_cam_;
  const SE3d T_cam_world = T_world_cam.inverse();
  const Eigen::Vector3d centre = T_world_cam.translation();
  const auto& cam = config_.camera;
  const int ps = config_.photometric.patch_size;
  const int np = ps * ps;
  const int L = config_.pyramid_levels;
  const ImageF& img0 = pyramid_.level(0);
  auto& pts = map_.points();

  // Patches of the current image at uv (level 0) on every level, exposure-normalised.
  auto takePatches = [&](const Eigen::Vector2d& uv0, PatchObservation* obs) {
    obs->patches.assign(static_cast<std::size_t>(L * np), 0.0f);
    for (int l = 0; l < L; ++l) {
      float* out = obs->patches.data() + static_cast<std::size_t>(l) * np;
      if (!extractPatch(pyramid_.level(l), toLevel(uv0, l), ps, Eigen::Matrix2d::Identity(), out))
        return false;
      for (int k = 0; k < np; ++k) out[k] = static_cast<float>(brightness_.normalise(out[k]));
    }
    obs->T_world_cam = T_world_cam;
    obs->uv = uv0;
    obs->frame = frame_;
    obs->T_imu_cam = T_imu_cam_;
    obs->t_d = calibration_.t_d;
    obs->omega_imu = capture_omega_;
    obs->v_world = capture_v_;
    return true;
  };

  const int gw = (cam.width + config_.grid_cell - 1) / config_.grid_cell;
  const int gh = (cam.height + config_.grid_cell - 1) / config_.grid_cell;
  std::vector<char> occupied(static_cast<std::size_t>(gw * gh), 0);
  auto cellOf = [&](const Eigen::Vector2d& uv) {
    const int cx = std::clamp(static_cast<int>(std::floor((uv.x() + 0.5) / config_.grid_cell)), 0, gw - 1);
    const int cy = std::clamp(static_cast<int>(std::floor((uv.y() + 0.5) / config_.grid_cell)), 0, gh - 1);
    return cy * gw + cx;
  };

  // Existing points: success or failure at the final pose; a new patch when the view changed.
  int tracked = 0;
  if (updated) {
    std::vector<float> cur(static_cast<std::size_t>(np));
    const auto& terms0 = terms_[0];
    for (std::size_t s = 0; s < selected_.size(); ++s) {
      VisualPoint& pt = pts[selected_[s]];
      Eigen::Vector2d uv;
      const Eigen::Vector3d p_cam = T_cam_world * pt.p_world;
      if (!project(cam, p_cam, &uv) || !extractPatch(img0, uv, ps, terms0[s].A_cur_ref, cur.data())) {
        continue;  // left the view: neither success nor failure
      }
      for (int k = 0; k < np; ++k) cur[static_cast<std::size_t>(k)] = static_cast<float>(brightness_.normalise(cur[static_cast<std::size_t>(k)]));
      const double ncc = normalisedCrossCorrelation(cur.data(), terms0[s].reference, np);
      if (ncc >= config_.success_ncc) {
        ++tracked;
        pt.failures = 0;
        pt.last_seen = frame_;
        occupied[static_cast<std::size_t>(cellOf(uv))] = 1;
        PatchObservation obs;
        obs.view_dir_world = (centre - pt.p_world).normalized();
        if (map_.config().new_observation_angle >= 0.0 && takePatches(uv, &obs))
          map_.addObservation(selected_[s], std::move(obs));
      } else {
        ++pt.failures;
      }
    }
  } else {
    // Without an update keep the cells of the points in view occupied (no duplicates).
    for (std::size_t s = 0; s < selected_.size(); ++s) {
      Eigen::Vector2d uv;
      if (project(cam, Eigen::Vector3d(T_cam_world * pts[selected_[s]].p_world), &uv))
        occupied[static_cast<std::size_t>(cellOf(uv))] = 1;
    }
  }

  // New points: per empty cell the candidate of largest gradient, if not occluded and textured.
  const double margin = 0.5 * ps * static_cast<double>(1 << (L - 1)) + 2.0 + config_.border;
  struct Best {
    int idx = -1;
    double score = -1.0;
    double depth = 0.0;
    double min_depth = std::numeric_limits<double>::infinity();
    Eigen::Vector2d uv = Eigen::Vector2d::Zero();
  };
  std::vector<Best> best(static_cast<std::size_t>(gw * gh));
  for (std::size_t i = 0; i < candidates_world.size(); ++i) {
    const Eigen::Vector3d p_cam = T_cam_world * candidates_world[i];
    const double z = p_cam.z();
    if (!(z > config_.min_depth && z < config_.max_depth)) continue;
    Eigen::Vector2d uv;
    if (!project(cam, p_cam, &uv) || !cam.inImage(uv, 0.0)) continue;
    const int c = cellOf(uv);
    Best& b = best[static_cast<std::size_t>(c)];
    b.min_depth = std::min(b.min_depth, z);
    if (occupied[static_cast<std::size_t>(c)] || !cam.inImage(uv, margin)) continue;
    double v;
    Eigen::Vector2d g;
    if (!sampleBilinear<double>(img0, uv.x(), uv.y(), &v, &g)) continue;
    const double score = g.norm();
    if (score > b.score) {
      b.idx = static_cast<int>(i);
      b.score = score;
      b.depth = z;
      b.uv = uv;
    }
  }
  int added = 0;
  for (std::size_t c = 0; c < best.size(); ++c) {
    const Best& b = best[c];
    if (b.idx < 0 || b.depth > b.min_depth + config_.occlusion_margin) continue;
    if (meanGradient(img0, b.uv.x(), b.uv.y(), ps) < config_.min_patch_gradient) continue;
    VisualPoint pt;
    pt.p_world = candidates_world[static_cast<std::size_t>(b.idx)];
    Eigen::Vector3d n;
    if (normal_of && normal_of(pt.p_world, &n) && std::abs(n.norm() - 1.0) < 1e-3) pt.n_world = n;
    PatchObservation obs;
    obs.view_dir_world = (centre - pt.p_world).normalized();
    if (!takePatches(b.uv, &obs)) continue;
    pt.observations.push_back(std::move(obs));
    pt.last_seen = frame_;
    map_.addPoint(std::move(pt));
    ++added;
  }
  map_.prune();
  if (frame) {
    frame->points_tracked = tracked;
    frame->points_added = added;
    frame->map_points = map_.size();
    frame->brightness = brightness_;
  }
}

}  // namespace lvi::vision
