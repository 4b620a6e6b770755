#include "lvi/vision/stereo_depth.hpp"

#include <algorithm>
#include <cmath>

namespace lvi::vision {

Status StereoMatchConfig::validate() const {
  if (half_window < 1 || half_window > 10)
    return Status::InvalidArgument("StereoMatchConfig: half_window must be in [1, 10] px");
  if (!(min_disparity >= 1.0) || !(max_disparity > min_disparity + 2.0) || !std::isfinite(max_disparity))
    return Status::InvalidArgument(
        "StereoMatchConfig: need 1 <= min_disparity and min_disparity + 2 < max_disparity (finite) px");
  if (!(min_zncc > -1.0 && min_zncc < 1.0) || !(uniqueness >= 0.0) || !(max_lr_diff > 0.0) ||
      !(min_texture >= 0.0))
    return Status::InvalidArgument(
        "StereoMatchConfig: min_zncc in (-1, 1), uniqueness >= 0, max_lr_diff > 0, min_texture >= 0");
  return Status::Ok();
}

namespace {

// Zero-mean window of img centred at integer (u, v); false when outside or textureless.
bool window(const ImageF& img, int u, int v, int h, double min_std, float* out) {
  if (u - h < 0 || v - h < 0 || u + h >= img.width || v + h >= img.height) return false;
  const int n = (2 * h + 1) * (2 * h + 1);
  double mean = 0.0;
  int k = 0;
  for (int dv = -h; dv <= h; ++dv)
    for (int du = -h; du <= h; ++du) {
      out[k] = img.at(u + du, v + dv);
      mean += out[k++];
    }
  mean /= n;
  double ss = 0.0;
  for (int i = 0; i < n; ++i) {
    out[i] = static_cast<float>(out[i] - mean);
    ss += static_cast<double>(out[i]) * out[i];
  }
  if (!(std::sqrt(ss / n) >= min_std) || !(ss > 1e-9)) return false;
  const float inv = static_cast<float>(1.0 / std::sqrt(ss));
  for (int i = 0; i < n; ++i) out[i] *= inv;  // unit norm: ZNCC = dot product
  return true;
}

double dot(const float* a, const float* b, int n) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += static_cast<double>(a[i]) * b[i];
  return s;
}

// Best disparity of the window `q` (from image `from` at (u, v)) searched in `to` at u + sign·d.
// Returns false when no candidate passes; *d_best integer, *c the ZNCC per candidate.
struct Search {
  int d_best = -1;
  double best = -2.0;
  std::vector<double> c;  // ZNCC per integer disparity (−2: not evaluated)
};

void search(const ImageF& to, const float* q, int u, int v, int sign, int d_min, int d_max, int h,
            double min_std, Search* s) {
  const int n = (2 * h + 1) * (2 * h + 1);
  float w[441];
  s->c.assign(static_cast<std::size_t>(d_max + 2), -2.0);
  s->d_best = -1;
  s->best = -2.0;
  for (int d = d_min; d <= d_max; ++d) {
    if (!window(to, u + sign * d, v, h, 0.5 * min_std, w)) continue;
    const double z = dot(q, w, n);
    s->c[static_cast<std::size_t>(d)] = z;
    if (z > s->best) {
      s->best = z;
      s->d_best = d;
    }
  }
}

}  // namespace

Expected<std::vector<StereoPoint>> matchStereoPoints(const ImageF& left, const ImageF& right,
                                                     const CameraIntrinsics& cam, double baseline,
                                                     const std::vector<Eigen::Vector2i>& pixels,
                                                     const StereoMatchConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  LVI_RETURN_IF_ERROR(cam.validate().withContext("matchStereoPoints"));
  if (cam.model != DistortionModel::kNone)
    return Status::InvalidArgument("matchStereoPoints: the images must be rectified (no distortion)");
  if (left.width != cam.width || left.height != cam.height || right.width != cam.width ||
      right.height != cam.height)
    return Status::InvalidArgument("matchStereoPoints: image sizes do not match the intrinsics");
  if (!(baseline > 0.0) || !std::isfinite(baseline))
    return Status::InvalidArgument("matchStereoPoints: baseline must be finite and > 0 m");
  const int h = config.half_window;
  const int d_min = static_cast<int>(std::ceil(config.min_disparity));
  const int d_max = static_cast<int>(std::floor(config.max_disparity));
  std::vector<StereoPoint> out;
  float q[441], qr[441];
  Search lr, rl;
  for (const auto& px : pixels) {
    const int u = px.x(), v = px.y();
    if (!window(left, u, v, h, config.min_texture, q)) continue;
    search(right, q, u, v, -1, d_min, std::min(d_max, u - h), h, config.min_texture, &lr);
    const int d = lr.d_best;
    if (d < 0 || lr.best < config.min_zncc) continue;
    // Uniqueness: no other local maximum of the ZNCC over d comes close (repetitive texture).
    double second = -2.0;
    for (int k = d_min; k < static_cast<int>(lr.c.size()); ++k) {
      const double ck = lr.c[static_cast<std::size_t>(k)];
      const double prev = k > 0 ? lr.c[static_cast<std::size_t>(k - 1)] : -2.0;
      const double next = k + 1 < static_cast<int>(lr.c.size()) ? lr.c[static_cast<std::size_t>(k + 1)] : -2.0;
      if (k != d && ck >= prev && ck >= next) second = std::max(second, ck);
    }
    if (second > lr.best - config.uniqueness) continue;
    // Sub-pixel: parabola through (d−1, d, d+1).
    double ds = d;
    const double cm = d - 1 >= 0 ? lr.c[static_cast<std::size_t>(d - 1)] : -2.0;
    const double cp = d + 1 < static_cast<int>(lr.c.size()) ? lr.c[static_cast<std::size_t>(d + 1)] : -2.0;
    if (cm > -2.0 && cp > -2.0) {
      const double den = cm - 2.0 * lr.best + cp;
      if (den < 0.0) ds += std::clamp(0.5 * (cm - cp) / den, -0.5, 0.5);
    }
    // Left-right check: the right window's best match in the left image.
    if (!window(right, u - d, v, h, 0.5 * config.min_texture, qr)) continue;
    search(left, qr, u - d, v, +1, d_min, std::min(d_max, left.width - 1 - h - (u - d)), h,
           0.5 * config.min_texture, &rl);
    if (rl.d_best < 0 || std::abs(rl.d_best - d) > config.max_lr_diff) continue;
    if (!(ds >= config.min_disparity)) continue;
    StereoPoint sp;
    sp.pixel = px;
    sp.disparity = ds;
    sp.zncc = lr.best;
    const double z = cam.fx * baseline / ds;
    sp.p_left = z * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1.0);
    out.push_back(sp);
  }
  return out;
}

}  // namespace lvi::vision
