// Float images, image pyramids and bilinear sampling with bounds checks (docs/vision.md §1).
//
// Pixel convention (as camera_model.hpp): the centre of pixel (i, j) is at (u, v) = (i, j).
// Pyramid level l+1 averages 2 × 2 blocks of level l, so its pixel i covers level-l pixels 2i and
// 2i+1, whose centre is at 2i + 0.5: u_{l+1} = (u_l − 0.5) / 2 (levelIntrinsics applies this).
//
// Bilinear sampling (Eq. V1): with (i, j) = floor(u, v), (a, b) = (u − i, v − j),
//   I(u, v) = (1−a)(1−b) I_ij + a(1−b) I_i+1,j + (1−a) b I_i,j+1 + a b I_i+1,j+1
// and its exact derivative ∂I/∂u = (1−b)(I_i+1,j − I_ij) + b(I_i+1,j+1 − I_i,j+1) (∂I/∂v alike):
// the analytic Jacobian of the photometric residual uses this derivative, so it equals the
// derivative of the sampled function (numerically checked in tests/vision). Templated on the scalar
// (double, float, ceres::Jet: the weights carry the derivative, the indices come from the scalar
// part).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/image.hpp"
#include "lvi/core/status.hpp"
#include "lvi/vision/camera_model.hpp"

namespace lvi::vision {

// A grey image in float (grey levels, 0..255 for 8-bit input), row-major.
struct ImageF {
  int width = 0;
  int height = 0;
  std::vector<float> data;

  ImageF() = default;
  ImageF(int w, int h, float fill = 0.0f)
      : width(w), height(h), data(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), fill) {}
  bool empty() const { return width <= 0 || height <= 0; }
  float at(int u, int v) const { return data[static_cast<std::size_t>(v) * width + u]; }
  float& at(int u, int v) { return data[static_cast<std::size_t>(v) * width + u]; }
};

namespace detail {
inline double scalarPart(double x) { return x; }
inline double scalarPart(float x) { return static_cast<double>(x); }
template <typename J>
auto scalarPart(const J& j) -> decltype(static_cast<double>(j.a)) {
  return static_cast<double>(j.a);
}
}  // namespace detail

// True when bilinear sampling at (u, v) with `border` extra pixels of margin on every side reads
// only pixels inside the image (also false for NaN).
inline bool canSample(const ImageF& img, double u, double v, double border = 0.0) {
  return u >= border && v >= border && u < img.width - 1 - border && v < img.height - 1 - border;
}

// I(u, v) by bilinear interpolation (Eq. V1) and optionally ∂I/∂(u, v). Returns false (outputs
// untouched) when the 2 × 2 neighbourhood is not inside the image.
template <typename T>
bool sampleBilinear(const ImageF& img, const T& u, const T& v, T* value,
                    Eigen::Matrix<T, 2, 1>* grad = nullptr) {
  const double us = detail::scalarPart(u), vs = detail::scalarPart(v);
  if (!canSample(img, us, vs)) return false;
  const int i = static_cast<int>(std::floor(us));
  const int j = static_cast<int>(std::floor(vs));
  const T a = u - T(i);
  const T b = v - T(j);
  const float* row0 = img.data.data() + static_cast<std::size_t>(j) * img.width + i;
  const float* row1 = row0 + img.width;
  const T i00 = T(row0[0]), i10 = T(row0[1]), i01 = T(row1[0]), i11 = T(row1[1]);
  if (value)
    *value = (T(1.0) - a) * (T(1.0) - b) * i00 + a * (T(1.0) - b) * i10 + (T(1.0) - a) * b * i01 +
             a * b * i11;
  if (grad) {
    (*grad)(0) = (T(1.0) - b) * (i10 - i00) + b * (i11 - i01);
    (*grad)(1) = (T(1.0) - a) * (i01 - i00) + a * (i11 - i10);
  }
  return true;
}

// Converts an 8-bit image to float grey levels.
ImageF toFloat(const GrayImage& image);

// Halves an image: each output pixel is the mean of a 2 × 2 block (odd last row/column dropped).
ImageF downsample2(const ImageF& image);

// Levels 0 (full resolution) .. num_levels − 1.
class ImagePyramid {
 public:
  // Errors: empty image, num_levels < 1, or a top level smaller than 8 × 8 pixels.
  static Expected<ImagePyramid> create(const GrayImage& image, int num_levels);
  static Expected<ImagePyramid> create(ImageF level0, int num_levels);

  int numLevels() const { return static_cast<int>(levels_.size()); }
  const ImageF& level(int l) const { return levels_[static_cast<std::size_t>(l)]; }
  double stamp = 0.0;

 private:
  std::vector<ImageF> levels_;
};

// Intrinsics of pyramid level l of an image with intrinsics `intr`: f / 2^l, (c + 0.5) / 2^l − 0.5,
// size >> l; the distortion acts on normalised coordinates and is unchanged.
inline CameraIntrinsics levelIntrinsics(const CameraIntrinsics& intr, int level) {
  CameraIntrinsics c = intr;
  const double s = 1.0 / static_cast<double>(1 << level);
  c.fx = intr.fx * s;
  c.fy = intr.fy * s;
  c.cx = (intr.cx + 0.5) * s - 0.5;
  c.cy = (intr.cy + 0.5) * s - 0.5;
  c.width = intr.width >> level;
  c.height = intr.height >> level;
  return c;
}

// Pixel position at level l of the level-0 position uv0 (and back).
inline Eigen::Vector2d toLevel(const Eigen::Vector2d& uv0, int level) {
  const double s = 1.0 / static_cast<double>(1 << level);
  return (uv0.array() + 0.5) * s - 0.5;
}

}  // namespace lvi::vision
