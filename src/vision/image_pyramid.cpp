#include "lvi/vision/image_pyramid.hpp"

#include <string>
#include <utility>

namespace lvi::vision {

ImageF toFloat(const GrayImage& image) {
  ImageF out(image.width, image.height);
  const std::size_t n = out.data.size();
  for (std::size_t i = 0; i < n && i < image.data.size(); ++i)
    out.data[i] = static_cast<float>(image.data[i]);
  return out;
}

ImageF downsample2(const ImageF& in) {
  ImageF out(in.width / 2, in.height / 2);
  for (int v = 0; v < out.height; ++v) {
    const float* r0 = in.data.data() + static_cast<std::size_t>(2 * v) * in.width;
    const float* r1 = r0 + in.width;
    float* o = out.data.data() + static_cast<std::size_t>(v) * out.width;
    for (int u = 0; u < out.width; ++u)
      o[u] = 0.25f * (r0[2 * u] + r0[2 * u + 1] + r1[2 * u] + r1[2 * u + 1]);
  }
  return out;
}

Expected<ImagePyramid> ImagePyramid::create(const GrayImage& image, int num_levels) {
  if (image.empty() ||
      image.data.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height))
    return Status::InvalidArgument("ImagePyramid: empty image or data size != width * height");
  auto p = create(toFloat(image), num_levels);
  if (p) p->stamp = image.stamp;
  return p;
}

Expected<ImagePyramid> ImagePyramid::create(ImageF level0, int num_levels) {
  if (num_levels < 1)
    return Status::InvalidArgument("ImagePyramid: num_levels must be >= 1, got " +
                                   std::to_string(num_levels));
  if (level0.empty()) return Status::InvalidArgument("ImagePyramid: empty image");
  if ((level0.width >> (num_levels - 1)) < 8 || (level0.height >> (num_levels - 1)) < 8)
    return Status::InvalidArgument("ImagePyramid: a " + std::to_string(level0.width) + "x" +
                                   std::to_string(level0.height) + " image is too small for " +
                                   std::to_string(num_levels) + " levels (top level < 8x8)");
  ImagePyramid p;
  p.levels_.reserve(static_cast<std::size_t>(num_levels));
  p.levels_.push_back(std::move(level0));
  for (int l = 1; l < num_levels; ++l) p.levels_.push_back(downsample2(p.levels_.back()));
  return p;
}

}  // namespace lvi::vision
