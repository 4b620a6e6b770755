// A small textured room for the vision tests: rendered images with exact depth from ray casting.
#pragma once

#include <memory>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "lvi/sim/camera_renderer.hpp"
#include "lvi/sim/world.hpp"
#include "lvi/vision/camera_model.hpp"
#include "lvi/vision/direct_align.hpp"
#include "lvi/vision/image_pyramid.hpp"

namespace lvi::vision::test {

// Camera looking along world +x: cam x = world −y, cam y = world −z, cam z = world x.
inline SE3d forwardCamera(const Eigen::Vector3d& t_world) {
  Eigen::Matrix3d R;
  R << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  return SE3d(SO3d(Eigen::Quaterniond(R)), t_world);
}

inline std::shared_ptr<sim::World> makeRoom() {
  auto w = std::make_shared<sim::World>();
  w->addGround(-1.5, sim::Texture::checker(1.0, 3, 0.2, 0.7), 50.0);
  w->addPlane({7.0, 0.0, 0.5}, -Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), 6.0, 3.0,
              sim::Texture::noise(0.9, 4, 0.15, 0.9));
  w->addPlane({2.0, 3.5, 0.5}, -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 8.0, 3.0,
              sim::Texture::noise(0.8, 5, 0.2, 0.85));
  w->addPlane({2.0, -3.5, 0.5}, Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), 8.0, 3.0,
              sim::Texture::stripes(0.8, 6, 0.2, 0.8));
  w->addBox(SE3d(SO3d(), Eigen::Vector3d(4.5, 1.0, -0.8)), {0.5, 0.5, 0.7},
            sim::Texture::checker(0.5, 7, 0.1, 0.9));
  (void)w->build();
  return w;
}

inline CameraIntrinsics smallCamera() {
  return CameraIntrinsics::pinhole(320, 240, 250.0, 250.0, 159.7, 120.3);
}

inline GrayImage renderView(const sim::World& world, const CameraIntrinsics& cam,
                            const SE3d& T_world_cam, double exposure = 1.0, double noise = 0.0,
                            unsigned seed = 1) {
  sim::RenderOptions opt;
  opt.exposure = exposure;
  opt.noise_sigma = noise;
  opt.supersampling = 2;
  std::mt19937_64 rng(seed);
  return sim::render(world, cam, T_world_cam, opt, rng);
}

// Points (camera frame) at the strongest-gradient pixel of each cell, with exact depth.
inline std::vector<Eigen::Vector3d> depthPoints(const sim::World& world, const CameraIntrinsics& cam,
                                                const SE3d& T_world_cam, const ImageF& image,
                                                int cell = 12, double min_grad = 4.0) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& px : selectGradientPixels(image, cell, min_grad, 4)) {
    const Eigen::Vector3d ray = unproject(cam, Eigen::Vector2d(px.x(), px.y()));
    auto hit = world.raycast(T_world_cam.translation(), T_world_cam.so3() * ray, 100.0);
    if (!hit) continue;
    out.push_back(T_world_cam.inverse() * hit->p_world);
  }
  return out;
}

}  // namespace lvi::vision::test
