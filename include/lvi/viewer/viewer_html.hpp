// A self-contained HTML viewer for a map and trajectories: writeViewerHtml() downsamples the map
// to a point budget, encodes it compactly (positions as int16 quantised over the map's bounding
// box, ~1.5 cm steps on a 1 km map; intensity as uint8; trajectories as float32, all base64) and
// fills the page template built from tools/viewer (three.js inlined). The map is stored in
// level-of-detail order (lodOrder()), so the page draws a subsample while the camera moves and
// the whole map when it rests. The page opens from file:// with no network: orbit/pan/zoom,
// per-layer toggles, height or intensity colours, a scale bar (docs/viewer.md).
//
//   lvi::viewer::ViewerScene scene;
//   scene.map_points = ...;              // world frame [m]
//   scene.trajectory = ...;              // estimated positions [m]
//   lvi::Status st = lvi::viewer::writeViewerHtml("run.html", scene);
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"

namespace lvi::viewer {

// What the page shows, all in one world frame [m] (z up).
struct ViewerScene {
  std::vector<Eigen::Vector3f> map_points;  // required, non-empty
  std::vector<float> map_intensity;         // empty, or one per map point (sensor units)
  std::vector<Eigen::Vector3d> trajectory;  // estimated positions (may be empty)
  std::vector<Eigen::Vector3d> ground_truth;  // optional
  // Loop-closure edges as index pairs into `trajectory` (each < trajectory.size()).
  std::vector<std::pair<std::size_t, std::size_t>> loop_edges;
  std::string title = "lvi_slam";

  // Helpers: the positions of poses.
  static std::vector<Eigen::Vector3d> positions(const std::vector<SE3d>& T_world_body);
};

enum class ColorBy { kHeight, kIntensity };

struct ViewerOptions {
  std::size_t max_points = 1000000;  // map point budget after voxel downsampling (~9 MB of page)
  double min_voxel_size = 0.05;      // [m] the finest downsampling voxel tried
  ColorBy color_by = ColorBy::kHeight;  // initial colouring (kIntensity needs map_intensity)
  double point_size = 2.0;           // [px] initial point size
  // Store the map in level-of-detail order (lodOrder()): every prefix is an even subsample, so
  // the page draws a prefix while the camera moves and the whole map when it stops. false keeps
  // downsampleToBudget()'s voxel order (the page then always draws every point).
  bool lod_order = true;
  // The page template; empty: the one CMake built (build tree), else the installed one.
  std::filesystem::path template_path;

  Status validate() const;
};

// What writeViewerHtml() did (optional out-parameter).
struct ViewerWriteStats {
  std::size_t input_points = 0;
  std::size_t dropped_non_finite = 0;  // map points (or trajectory positions) that were not finite
  std::size_t map_points = 0;          // after downsampling
  double voxel_size = 0.0;             // [m] used (0: no downsampling was needed)
  std::size_t bytes = 0;               // size of the written file
  std::filesystem::path template_path;
};

// Voxel-grid downsampling to at most `max_points`: the centroid (and mean intensity) of each
// occupied voxel (grid anchored at the cloud's minimum corner), the voxel growing from
// `min_voxel_size` until the budget holds. Output sorted by voxel index (deterministic).
// `intensity` may be null; `intensity_out` too.
// `voxel_size_out` receives the voxel used (0 when the input already fits and min_voxel_size is 0).
Status downsampleToBudget(const std::vector<Eigen::Vector3f>& points, const std::vector<float>* intensity,
                          std::size_t max_points, double min_voxel_size,
                          std::vector<Eigen::Vector3f>* points_out, std::vector<float>* intensity_out,
                          double* voxel_size_out);

// Level-of-detail order: a permutation of `points` (indices) whose every prefix is a spatially
// even subsample. Nested grids, coarse to fine (cells from a quarter of the extent halving down to
// `finest_cell` [m], like an octree's levels): a level holds one point per cell not already
// represented by a coarser level, random within the level; what is left comes last. Deterministic
// (fixed seed). O(levels · n log n). Finite points, fewer than 2^32.
std::vector<std::uint32_t> lodOrder(const std::vector<Eigen::Vector3f>& points, double finest_cell);

// The template used when ViewerOptions::template_path is empty: the build tree's, else the
// installed one. FailedPrecondition (naming both places and how to build it) when neither exists.
Expected<std::filesystem::path> defaultViewerTemplate();

// Writes the page. Errors: an empty map (InvalidArgument), mismatched intensity, a loop index out
// of range, a missing or invalid template (FailedPrecondition: built only when Node.js and npm
// were found at configure time), an unwritable `out` (IoError).
Status writeViewerHtml(const std::filesystem::path& out, const ViewerScene& scene,
                       const ViewerOptions& options = {}, ViewerWriteStats* stats = nullptr);

}  // namespace lvi::viewer
