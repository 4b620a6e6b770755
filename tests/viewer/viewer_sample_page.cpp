// Writes the viewer page of a synthetic scene (ground, box buildings, a looping trajectory, its
// ground truth and loop edges) for the browser test: viewer_sample_page OUT.html
#include <cmath>
#include <cstdio>

#include "lvi/viewer/viewer_html.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: viewer_sample_page OUT.html\n");
    return 2;
  }
  lvi::viewer::ViewerScene scene;
  scene.title = "lvi_slam viewer test scene";
  // Ground 200 m x 120 m every 0.5 m, buildings as box walls every 0.5 m.
  for (float x = -100; x <= 100; x += 0.5f)
    for (float y = -60; y <= 60; y += 0.5f) {
      scene.map_points.emplace_back(x, y, 0.02f * std::sin(0.1f * x));
      scene.map_intensity.push_back(20.0f + 10.0f * std::sin(0.3f * y));
    }
  const float boxes[][4] = {{-60, -30, 20, 15}, {10, 20, 30, 8}, {50, -35, 12, 25}};  // x, y, size, height
  for (const auto& b : boxes)
    for (float s = 0; s <= b[2]; s += 0.5f)
      for (float z = 0; z <= b[3]; z += 0.5f) {
        for (const auto& p : {Eigen::Vector3f(b[0] + s, b[1], z), Eigen::Vector3f(b[0] + s, b[1] + b[2], z),
                              Eigen::Vector3f(b[0], b[1] + s, z), Eigen::Vector3f(b[0] + b[2], b[1] + s, z)}) {
          scene.map_points.push_back(p);
          scene.map_intensity.push_back(80.0f);
        }
      }
  // An ellipse driven twice; the estimate drifts away from the ground truth.
  for (int i = 0; i <= 800; ++i) {
    const double a = 2.0 * M_PI * i / 400.0;
    const Eigen::Vector3d gt(80.0 * std::cos(a), 45.0 * std::sin(a), 1.0);
    scene.ground_truth.push_back(gt);
    scene.trajectory.push_back(gt + Eigen::Vector3d(0.03 * i, -0.02 * i, 0.004 * i));
  }
  scene.loop_edges = {{400, 0}, {600, 200}, {790, 390}};
  lvi::viewer::ViewerWriteStats stats;
  const lvi::Status st = lvi::viewer::writeViewerHtml(argv[1], scene, {}, &stats);
  if (!st.ok()) {
    std::fprintf(stderr, "viewer_sample_page: %s\n", st.toString().c_str());
    return 1;
  }
  std::printf("wrote %s: %zu bytes, %zu map points\n", argv[1], stats.bytes, stats.map_points);
  return 0;
}
