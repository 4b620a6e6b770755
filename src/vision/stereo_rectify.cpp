#include "lvi/vision/stereo_rectify.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Geometry>

namespace lvi::vision {

Expected<StereoRectification> StereoRectification::create(const CameraIntrinsics& left,
                                                           const CameraIntrinsics& right,
                                                           const SE3d& T_left_right, double focal_scale) {
  LVI_RETURN_IF_ERROR(left.validate().withContext("StereoRectification: left camera"));
  LVI_RETURN_IF_ERROR(right.validate().withContext("StereoRectification: right camera"));
  if (!T_left_right.isFinite()) return Status::InvalidArgument("StereoRectification: T_left_right is not finite");
  if (!(focal_scale > 0.1 && focal_scale <= 4.0))
    return Status::InvalidArgument("StereoRectification: focal_scale must be in (0.1, 4]");
  const Eigen::Vector3d t = T_left_right.translation();  // right camera centre, left frame [m]
  const double b = t.norm();
  if (!(b >= 1e-3)) return Status::InvalidArgument("StereoRectification: baseline below 1 mm");
  if (!(t.x() >= 0.7 * b))
    return Status::InvalidArgument(
        "StereoRectification: the right camera is not to the right of the left one (baseline in the "
        "left frame must point along +x)");
  const Eigen::Matrix3d R_lr = T_left_right.so3().matrix();
  const double angle = Eigen::AngleAxisd(R_lr).angle();
  if (!(angle <= 30.0 * M_PI / 180.0))
    return Status::InvalidArgument("StereoRectification: the cameras are rotated by more than 30 deg");

  // rect axes in the left frame: x along the baseline, z the mean optical axis made orthogonal.
  const Eigen::Vector3d e1 = t / b;
  const Eigen::Vector3d z_mean = (Eigen::Vector3d::UnitZ() + R_lr * Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d e2 = z_mean.cross(e1).normalized();
  const Eigen::Vector3d e3 = e1.cross(e2);
  Eigen::Matrix3d R_left_rect;
  R_left_rect.col(0) = e1;
  R_left_rect.col(1) = e2;
  R_left_rect.col(2) = e3;

  StereoRectification r;
  r.left_ = left;
  r.right_ = right;
  r.baseline_ = b;
  r.R_left_rect_ = SO3d(R_left_rect);
  r.R_right_rect_ = SO3d(Eigen::Matrix3d(R_lr.transpose() * R_left_rect));
  const double f = focal_scale * std::min(left.fx, left.fy);
  r.rect_ = CameraIntrinsics::pinhole(left.width, left.height, f, f, 0.5 * (left.width - 1), 0.5 * (left.height - 1));

  const std::size_t n = static_cast<std::size_t>(left.width) * static_cast<std::size_t>(left.height);
  r.map_left_.resize(n);
  r.map_right_.resize(n);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const Eigen::Matrix3d Rl = r.R_left_rect_.matrix(), Rr = r.R_right_rect_.matrix();
  for (int v = 0; v < left.height; ++v)
    for (int u = 0; u < left.width; ++u) {
      const Eigen::Vector3d ray((u - r.rect_.cx) / f, (v - r.rect_.cy) / f, 1.0);
      Eigen::Vector2d uv;
      const std::size_t i = r.index(u, v);
      r.map_left_[i] = project<double>(left, Rl * ray, &uv) ? uv.cast<float>() : Eigen::Vector2f(nan, nan);
      r.map_right_[i] = project<double>(right, Rr * ray, &uv) ? uv.cast<float>() : Eigen::Vector2f(nan, nan);
    }
  return r;
}

Expected<ImageF> StereoRectification::remap(const GrayImage& image, const CameraIntrinsics& cam,
                                            const std::vector<Eigen::Vector2f>& map) const {
  if (image.width != cam.width || image.height != cam.height || image.empty())
    return Status::InvalidArgument("StereoRectification: image is " + std::to_string(image.width) + "x" +
                                   std::to_string(image.height) + ", the calibration " + std::to_string(cam.width) +
                                   "x" + std::to_string(cam.height));
  ImageF out(rect_.width, rect_.height);
  const int w = image.width, h = image.height;
  auto px = [&](int x, int y) {
    x = std::clamp(x, 0, w - 1);
    y = std::clamp(y, 0, h - 1);
    return static_cast<float>(image.at(x, y));
  };
  for (int v = 0; v < rect_.height; ++v)
    for (int u = 0; u < rect_.width; ++u) {
      Eigen::Vector2f s = map[index(u, v)];
      if (!std::isfinite(s.x()) || !std::isfinite(s.y())) s = Eigen::Vector2f(static_cast<float>(u), static_cast<float>(v));
      const float x = std::clamp(s.x(), 0.0f, static_cast<float>(w - 1));
      const float y = std::clamp(s.y(), 0.0f, static_cast<float>(h - 1));
      const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
      const float ax = x - static_cast<float>(x0), ay = y - static_cast<float>(y0);
      out.at(u, v) = (1 - ay) * ((1 - ax) * px(x0, y0) + ax * px(x0 + 1, y0)) +
                     ay * ((1 - ax) * px(x0, y0 + 1) + ax * px(x0 + 1, y0 + 1));
    }
  return out;
}

}  // namespace lvi::vision
