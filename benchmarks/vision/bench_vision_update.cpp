// The camera update's cost: selection (reference patch, affine warp) + the iterated update of a
// NavState filter with the coarse-to-fine photometric model, for 200, 500 and 1000 map points,
// 8 × 8 patches, 3 pyramid levels, a 640 × 480 rendered image.
#include <benchmark/benchmark.h>

#include <memory>

#include "../../tests/vision/vision_test_scene.hpp"
#include "lvi/filter/iterated_kalman_filter.hpp"
#include "lvi/imu/nav_state.hpp"
#include "lvi/vision/visual_update.hpp"

namespace {

using namespace lvi;

struct Setup {
  std::shared_ptr<sim::World> world = vision::test::makeRoom();
  vision::CameraIntrinsics cam = vision::CameraIntrinsics::pinhole(640, 480, 500, 500, 319.5, 239.5);
  SE3d T_world_cam0 = vision::test::forwardCamera({0, 0, 0});
  SE3d T_world_cam1 = T_world_cam0 * SE3d(SO3d::exp(Eigen::Vector3d(0.01, -0.01, 0.005)),
                                          Eigen::Vector3d(-0.03, 0.01, 0.1));
  GrayImage img0 = vision::test::renderView(*world, cam, T_world_cam0, 1.0, 1.0, 1);
  GrayImage img1 = vision::test::renderView(*world, cam, T_world_cam1, 1.0, 1.0, 2);
  std::vector<Eigen::Vector3d> candidates;
  Setup() {
    auto pyr = *vision::ImagePyramid::create(img0, 1);
    for (const auto& p : vision::test::depthPoints(*world, cam, T_world_cam0, pyr.level(0), 6, 2.0))
      candidates.push_back(T_world_cam0 * p);
  }
};

const Setup& setup() {
  static const Setup s;
  return s;
}

void BM_CameraUpdate(benchmark::State& state) {
  const Setup& s = setup();
  vision::VisualUpdateConfig cfg;
  cfg.camera = s.cam;
  cfg.T_imu_cam = SE3d();  // the IMU is the camera here
  cfg.grid_cell = 8;
  cfg.max_points_per_frame = static_cast<std::size_t>(state.range(0));
  cfg.map.max_points = 5000;
  cfg.min_patch_gradient = 3.0;
  auto tracker = vision::VisualTracker::create(cfg);
  std::string reason;
  (void)tracker->prepare(s.img0, &reason);
  vision::VisualFrame f0;
  tracker->finishFrame(s.T_world_cam0, false, s.candidates, {}, &f0);
  (void)tracker->prepare(s.img1, &reason);
  imu::NavState x0;
  x0.get<imu::tag::R_world_imu>() = s.T_world_cam0.so3();
  x0.get<imu::tag::p_world_imu>() = s.T_world_cam0.translation();
  Eigen::Matrix<double, 17, 17> P = Eigen::Matrix<double, 17, 17>::Identity() * 0.01;
  IteratedKalmanFilterConfig fc;
  fc.max_iterations = cfg.max_iterations;
  auto pose_of = [](const imu::NavState& x) {
    return SE3d(x.get<imu::tag::R_world_imu>(), x.get<imu::tag::p_world_imu>());
  };
  int used = 0, selected = 0;
  double err = 0.0;
  for (auto _ : state) {
    IteratedKalmanFilter<imu::NavState> filter(x0, P, fc);
    selected = tracker->selectPoints(s.T_world_cam0);
    vision::VisualMeasurement<imu::NavState, decltype(pose_of)> model(
        *tracker, pose_of, imu::NavState::offset<imu::tag::R_world_imu>(),
        imu::NavState::offset<imu::tag::p_world_imu>());
    auto r = filter.update(model);
    benchmark::DoNotOptimize(r);
    used = model.lastPatchesUsed();
    err = (pose_of(filter.state()).translation() - s.T_world_cam1.translation()).norm();
  }
  state.counters["map_points"] = static_cast<double>(tracker->map().size());
  state.counters["selected"] = selected;
  state.counters["used_level0"] = used;
  state.counters["trans_err_m"] = err;
}
BENCHMARK(BM_CameraUpdate)->Arg(200)->Arg(500)->Arg(1000)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
