// lvi_view: writes a self-contained HTML viewer page (docs/viewer.md) for a map and trajectories.
//
//   lvi_view MAP.(ply|pcd) TRAJ.txt [--gt GT.txt] [--loops LOOPS.csv] --out OUT.html
//            [--format auto|tum|kitti] [--max-points N] [--color height|intensity]
//            [--title TEXT] [--template PATH]
//
// Trajectories: TUM ("stamp tx ty tz qx qy qz qw") or KITTI (12 or 13 values per line), detected
// from the first data line unless --format says. Loops: one "i,j" (or "i j") pair of trajectory
// row indices per line; '#' lines and a non-numeric header line are skipped.
// Exit status: 0 success, 1 runtime error, 2 bad arguments.
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "lvi/io/pcd.hpp"
#include "lvi/io/ply.hpp"
#include "lvi/io/trajectory_io.hpp"
#include "lvi/viewer/viewer_html.hpp"

namespace fs = std::filesystem;

namespace {

void usage() {
  std::fprintf(stderr,
               "usage: lvi_view MAP.(ply|pcd) TRAJ.txt [--gt GT.txt] [--loops LOOPS.csv] --out OUT.html\n"
               "  --format F       trajectory format: auto (default), tum, kitti\n"
               "  --max-points N   map point budget after voxel downsampling (default 1000000)\n"
               "  --color C        initial map colours: height (default) or intensity\n"
               "  --title TEXT     page title\n"
               "  --template PATH  viewer template (default: the one CMake built)\n");
}

// Number of values on the first non-comment, non-blank line (0 if none).
lvi::Expected<int> firstLineColumns(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return lvi::Status::NotFound("cannot open trajectory " + path.string());
  std::string line;
  while (std::getline(in, line)) {
    const auto p = line.find_first_not_of(" \t\r");
    if (p == std::string::npos || line[p] == '#') continue;
    std::istringstream ss(line);
    int n = 0;
    double v;
    while (ss >> v) ++n;
    return n;
  }
  return lvi::Status::ParseError(path.string() + ": no trajectory rows");
}

lvi::Expected<std::vector<Eigen::Vector3d>> readPositions(const fs::path& path, const std::string& format) {
  std::string f = format;
  if (f == "auto") {
    auto cols = firstLineColumns(path);
    if (!cols) return cols.status();
    if (*cols == 8) f = "tum";
    else if (*cols == 12 || *cols == 13) f = "kitti";
    else
      return lvi::Status::ParseError(path.string() + ": first row has " + std::to_string(*cols) +
                                     " values; expected 8 (TUM) or 12/13 (KITTI); use --format");
  }
  std::vector<Eigen::Vector3d> out;
  if (f == "tum") {
    auto t = lvi::io::readTumTrajectory(path);
    if (!t) return t.status();
    for (const auto& p : *t) out.push_back(p.T_world_body.translation());
  } else if (f == "kitti") {
    auto t = lvi::io::readKittiPoses(path);
    if (!t) return t.status();
    out = lvi::viewer::ViewerScene::positions(*t);
  } else {
    return lvi::Status::InvalidArgument("unknown trajectory format '" + f + "' (auto, tum, kitti)");
  }
  return out;
}

lvi::Expected<std::vector<std::pair<std::size_t, std::size_t>>> readLoops(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return lvi::Status::NotFound("cannot open loop file " + path.string());
  std::vector<std::pair<std::size_t, std::size_t>> out;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    for (char& c : line) if (c == ',' || c == ';' || c == '\t') c = ' ';
    const auto p = line.find_first_not_of(" \r");
    if (p == std::string::npos || line[p] == '#') continue;
    std::istringstream ss(line);
    long long a = -1, b = -1;
    if (!(ss >> a >> b)) {
      if (out.empty() && number == 1) continue;  // a header line
      return lvi::Status::ParseError(path.string() + ":" + std::to_string(number) + ": expected 'i,j'");
    }
    if (a < 0 || b < 0)
      return lvi::Status::ParseError(path.string() + ":" + std::to_string(number) + ": negative index");
    out.emplace_back(static_cast<std::size_t>(a), static_cast<std::size_t>(b));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> positional;
  std::string gt, loops, out, format = "auto", title, tpl, color = "height";
  std::size_t max_points = lvi::viewer::ViewerOptions{}.max_points;
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    auto val = [&](std::string* s) {
      if (i + 1 >= argc) return false;
      *s = argv[++i];
      return true;
    };
    std::string v;
    bool ok = true;
    if (k == "--gt") ok = val(&gt);
    else if (k == "--loops") ok = val(&loops);
    else if (k == "--out") ok = val(&out);
    else if (k == "--format") ok = val(&format);
    else if (k == "--title") ok = val(&title);
    else if (k == "--template") ok = val(&tpl);
    else if (k == "--color") ok = val(&color);
    else if (k == "--max-points") {
      ok = val(&v);
      if (ok) max_points = std::strtoull(v.c_str(), nullptr, 10);
    } else if (k == "-h" || k == "--help") { usage(); return 0; }
    else if (!k.empty() && k[0] == '-') { std::fprintf(stderr, "lvi_view: unknown option %s\n", k.c_str()); usage(); return 2; }
    else positional.push_back(k);
    if (!ok) { std::fprintf(stderr, "lvi_view: %s needs a value\n", k.c_str()); return 2; }
  }
  if (positional.size() != 2 || out.empty()) { usage(); return 2; }
  if (color != "height" && color != "intensity") { std::fprintf(stderr, "lvi_view: --color height|intensity\n"); return 2; }

  const fs::path map_path = positional[0];
  std::string ext = map_path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (!fs::exists(map_path)) { std::fprintf(stderr, "lvi_view: map file %s does not exist\n", map_path.c_str()); return 1; }
  lvi::Expected<lvi::PointCloud> cloud = ext == ".pcd" ? lvi::io::readPcd(map_path) : lvi::io::readPly(map_path);
  if (!cloud) { std::fprintf(stderr, "lvi_view: %s\n", cloud.status().toString().c_str()); return 1; }

  lvi::viewer::ViewerScene scene;
  scene.title = title.empty() ? map_path.stem().string() : title;
  bool any_intensity = false;
  for (const auto& p : cloud->points) {
    scene.map_points.push_back(p.p);
    scene.map_intensity.push_back(p.intensity);
    any_intensity = any_intensity || p.intensity != 0.0f;
  }
  if (!any_intensity) scene.map_intensity.clear();
  auto traj = readPositions(positional[1], format);
  if (!traj) { std::fprintf(stderr, "lvi_view: %s\n", traj.status().toString().c_str()); return 1; }
  scene.trajectory = std::move(*traj);
  if (!gt.empty()) {
    auto g = readPositions(gt, format);
    if (!g) { std::fprintf(stderr, "lvi_view: %s\n", g.status().toString().c_str()); return 1; }
    scene.ground_truth = std::move(*g);
  }
  if (!loops.empty()) {
    auto l = readLoops(loops);
    if (!l) { std::fprintf(stderr, "lvi_view: %s\n", l.status().toString().c_str()); return 1; }
    scene.loop_edges = std::move(*l);
  }
  lvi::viewer::ViewerOptions opt;
  opt.max_points = max_points;
  opt.template_path = tpl;
  opt.color_by = color == "intensity" ? lvi::viewer::ColorBy::kIntensity : lvi::viewer::ColorBy::kHeight;
  lvi::viewer::ViewerWriteStats stats;
  const lvi::Status st = lvi::viewer::writeViewerHtml(out, scene, opt, &stats);
  if (!st.ok()) { std::fprintf(stderr, "lvi_view: %s\n", st.toString().c_str()); return 1; }
  std::printf("wrote %s: %zu bytes (%.2f MB), map %zu of %zu points (voxel %.3f m, %zu non-finite dropped), "
              "trajectory %zu poses, ground truth %zu, loops %zu\n",
              out.c_str(), stats.bytes, stats.bytes / 1e6, stats.map_points, stats.input_points, stats.voxel_size,
              stats.dropped_non_finite, scene.trajectory.size(), scene.ground_truth.size(), scene.loop_edges.size());
  return 0;
}
