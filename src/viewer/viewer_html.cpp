#include "lvi/viewer/viewer_html.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <system_error>

#include "lvi_viewer_paths.hpp"

namespace lvi::viewer {
namespace {

constexpr const char* kPlaceholder = "__LVI_SCENE__";

std::string base64(const void* data, std::size_t n) {
  static const char* kTable = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const auto* b = static_cast<const unsigned char*>(data);
  std::string out;
  out.reserve((n + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < n; i += 3) {
    const std::uint32_t v = (std::uint32_t(b[i]) << 16) | (std::uint32_t(b[i + 1]) << 8) | b[i + 2];
    out.push_back(kTable[(v >> 18) & 63]);
    out.push_back(kTable[(v >> 12) & 63]);
    out.push_back(kTable[(v >> 6) & 63]);
    out.push_back(kTable[v & 63]);
  }
  if (i < n) {
    std::uint32_t v = std::uint32_t(b[i]) << 16;
    if (i + 1 < n) v |= std::uint32_t(b[i + 1]) << 8;
    out.push_back(kTable[(v >> 18) & 63]);
    out.push_back(kTable[(v >> 12) & 63]);
    out.push_back(i + 1 < n ? kTable[(v >> 6) & 63] : '=');
    out.push_back('=');
  }
  return out;
}

// JSON string literal; '<' and '>' escaped so that the text can never close the script element.
std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') { out.push_back('\\'); out.push_back(static_cast<char>(c)); }
    else if (c < 0x20 || c == '<' || c == '>' || c == '&') {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      out += buf;
    } else {
      out.push_back(static_cast<char>(c));
    }
  }
  return out + "\"";
}

std::string num(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::string vec3(const Eigen::Vector3d& v) { return "[" + num(v.x()) + "," + num(v.y()) + "," + num(v.z()) + "]"; }

// One pass of voxel centroids: keys packed into 64 bits (21 per axis, relative to `lo`), sorted
// (deterministic, no per-voxel allocation); output in key order.
void voxelCentroids(const std::vector<Eigen::Vector3f>& pts, const std::vector<float>* intensity, double voxel,
                    const Eigen::Vector3f& lo, std::vector<Eigen::Vector3f>* out, std::vector<float>* out_i) {
  const double inv = 1.0 / voxel;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    std::uint64_t key = 0;
    for (int k = 0; k < 3; ++k) {
      const auto c = static_cast<std::uint64_t>(std::floor((pts[i][k] - lo[k]) * inv));
      key = (key << 21) | (c & 0x1FFFFFu);
    }
    keyed[i] = {key, static_cast<std::uint32_t>(i)};
  }
  std::sort(keyed.begin(), keyed.end());
  out->clear();
  if (out_i) out_i->clear();
  for (std::size_t a = 0; a < keyed.size();) {
    std::size_t b = a;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double isum = 0.0;
    for (; b < keyed.size() && keyed[b].first == keyed[a].first; ++b) {
      sum += pts[keyed[b].second].cast<double>();
      if (intensity) isum += (*intensity)[keyed[b].second];
    }
    const double n = static_cast<double>(b - a);
    out->push_back((sum / n).cast<float>());
    if (out_i && intensity) out_i->push_back(static_cast<float>(isum / n));
    a = b;
  }
}

Status readFile(const std::filesystem::path& path, std::string* text) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError("cannot open the viewer template " + path.string());
  text->assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  if (in.bad()) return Status::IoError("error reading the viewer template " + path.string());
  return Status::Ok();
}

// A float32 layer: positions relative to `origin`.
std::string f32Layer(const std::vector<Eigen::Vector3d>& p, const Eigen::Vector3d& origin, bool with_length) {
  std::vector<float> v;
  v.reserve(3 * p.size());
  double length = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d r = p[i] - origin;
    v.push_back(static_cast<float>(r.x()));
    v.push_back(static_cast<float>(r.y()));
    v.push_back(static_cast<float>(r.z()));
    if (i > 0) length += (p[i] - p[i - 1]).norm();
  }
  std::string s = "{\"count\":" + std::to_string(p.size()) + ",\"xyz_f32\":\"" + base64(v.data(), v.size() * 4) + "\"";
  if (with_length) s += ",\"length_m\":" + num(length);
  return s + "}";
}

}  // namespace

std::vector<Eigen::Vector3d> ViewerScene::positions(const std::vector<SE3d>& T_world_body) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(T_world_body.size());
  for (const SE3d& T : T_world_body) out.push_back(T.translation());
  return out;
}

Status ViewerOptions::validate() const {
  if (max_points == 0) return Status::InvalidArgument("ViewerOptions::max_points must be > 0");
  if (!(min_voxel_size >= 0.0) || !std::isfinite(min_voxel_size))
    return Status::InvalidArgument("ViewerOptions::min_voxel_size must be finite and >= 0 [m]");
  if (!(point_size > 0.0) || !(point_size <= 64.0))
    return Status::InvalidArgument("ViewerOptions::point_size must be in (0, 64] [px]");
  return Status::Ok();
}

Status downsampleToBudget(const std::vector<Eigen::Vector3f>& points, const std::vector<float>* intensity,
                          std::size_t max_points, double min_voxel_size,
                          std::vector<Eigen::Vector3f>* points_out, std::vector<float>* intensity_out,
                          double* voxel_size_out) {
  if (!points_out) return Status::InvalidArgument("downsampleToBudget: points_out is null");
  if (max_points == 0) return Status::InvalidArgument("downsampleToBudget: max_points must be > 0");
  if (intensity && intensity->size() != points.size())
    return Status::InvalidArgument("downsampleToBudget: " + std::to_string(intensity->size()) +
                                   " intensities for " + std::to_string(points.size()) + " points");
  if (voxel_size_out) *voxel_size_out = 0.0;
  if (min_voxel_size <= 0.0 && points.size() <= max_points) {
    *points_out = points;
    if (intensity_out) *intensity_out = intensity ? *intensity : std::vector<float>{};
    return Status::Ok();
  }
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : points) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  if (points.size() > 0xFFFFFFFFu) return Status::InvalidArgument("downsampleToBudget: more than 2^32 points");
  const double extent = points.empty() ? 1.0 : std::max(1e-3, static_cast<double>((hi - lo).maxCoeff()));
  // 21 bits of voxel index per axis: the voxel is at least extent / 2^21.
  double voxel = std::max(min_voxel_size > 0.0 ? min_voxel_size : extent / 4096.0, extent / 2.0e6);
  for (int pass = 0; pass < 64; ++pass) {
    voxelCentroids(points, intensity, voxel, lo, points_out, intensity_out);
    if (points_out->size() <= max_points) {
      if (voxel_size_out) *voxel_size_out = voxel;
      return Status::Ok();
    }
    // Surfaces: the count falls about as 1/voxel²; grow at least 10 % per pass.
    const double ratio = static_cast<double>(points_out->size()) / static_cast<double>(max_points);
    voxel *= std::max(1.1, std::sqrt(ratio) * 1.02);
  }
  return Status::Internal("downsampleToBudget did not reach the point budget");
}

std::vector<std::uint32_t> lodOrder(const std::vector<Eigen::Vector3f>& points, double finest_cell) {
  const std::size_t n = points.size();
  std::vector<std::uint32_t> order(n);
  if (n == 0) return order;
  // Random rank per point: Fisher-Yates driven by SplitMix64 (fixed seed: the same page each run).
  std::vector<std::uint32_t> rank(n);
  for (std::size_t i = 0; i < n; ++i) rank[i] = static_cast<std::uint32_t>(i);
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  auto next = [&state]() {
    std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  };
  for (std::size_t i = n - 1; i > 0; --i) std::swap(rank[i], rank[next() % (i + 1)]);

  Eigen::Vector3f lo = Eigen::Vector3f::Constant(std::numeric_limits<float>::max());
  Eigen::Vector3f hi = -lo;
  for (const auto& p : points) { lo = lo.cwiseMin(p); hi = hi.cwiseMax(p); }
  const double extent = std::max(1e-6, static_cast<double>((hi - lo).maxCoeff()));
  // Level l: cells of extent / 2^(l+2) [m]; at most 2^20 cells per axis (keys of 21 bits).
  int levels = 0;
  while (levels < 19 && extent / std::ldexp(1.0, levels + 2) >= std::max(finest_cell, 0.0)) ++levels;
  const std::uint8_t kRest = static_cast<std::uint8_t>(levels);
  std::vector<std::uint8_t> level(n, kRest);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);  // (cell key, rank)
  std::vector<std::uint32_t> index_of_rank(n);
  for (std::size_t i = 0; i < n; ++i) index_of_rank[rank[i]] = static_cast<std::uint32_t>(i);
  for (int l = 0; l < levels; ++l) {
    const double inv = std::ldexp(1.0, l + 2) / extent;
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t key = 0;
      for (int k = 0; k < 3; ++k) {
        const auto c = static_cast<std::uint64_t>(std::floor((points[i][k] - lo[k]) * inv));
        key = (key << 21) | (c & 0x1FFFFFu);
      }
      keyed[i] = {key, rank[i]};
    }
    std::sort(keyed.begin(), keyed.end());
    // A cell that no coarser level represents gets its lowest-ranked point.
    for (std::size_t a = 0; a < n;) {
      std::size_t b = a;
      bool held = false;
      for (; b < n && keyed[b].first == keyed[a].first; ++b) held = held || level[index_of_rank[keyed[b].second]] != kRest;
      if (!held) level[index_of_rank[keyed[a].second]] = static_cast<std::uint8_t>(l);
      a = b;
    }
  }
  // Sort by (level, rank).
  std::vector<std::uint64_t> sorted(n);
  for (std::size_t i = 0; i < n; ++i) sorted[i] = (std::uint64_t(level[i]) << 32) | rank[i];
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t j = 0; j < n; ++j) order[j] = index_of_rank[static_cast<std::uint32_t>(sorted[j] & 0xFFFFFFFFu)];
  return order;
}

Expected<std::filesystem::path> defaultViewerTemplate() {
  std::error_code ec;
  const std::filesystem::path build = LVI_VIEWER_TEMPLATE_BUILD;
  const std::filesystem::path install = LVI_VIEWER_TEMPLATE_INSTALL;
  if (std::filesystem::is_regular_file(build, ec)) return build;
  if (std::filesystem::is_regular_file(install, ec)) return install;
  return Status::FailedPrecondition(
      "the viewer page template was not built: neither " + build.string() + " nor " + install.string() +
      " exists. It is built from tools/viewer by CMake when Node.js and npm are found (install them and "
      "reconfigure), or pass ViewerOptions::template_path (docs/viewer.md)");
}

Status writeViewerHtml(const std::filesystem::path& out, const ViewerScene& scene, const ViewerOptions& options,
                       ViewerWriteStats* stats) {
  LVI_RETURN_IF_ERROR(options.validate());
  if (scene.map_points.empty())
    return Status::InvalidArgument("the map is empty: there is nothing to show (viewer page " + out.string() + ")");
  const bool have_intensity = !scene.map_intensity.empty();
  if (have_intensity && scene.map_intensity.size() != scene.map_points.size())
    return Status::InvalidArgument("map_intensity has " + std::to_string(scene.map_intensity.size()) +
                                   " values for " + std::to_string(scene.map_points.size()) + " map points");
  for (const auto& [a, b] : scene.loop_edges) {
    if (a >= scene.trajectory.size() || b >= scene.trajectory.size())
      return Status::InvalidArgument("loop edge (" + std::to_string(a) + ", " + std::to_string(b) +
                                     ") is outside the trajectory's " + std::to_string(scene.trajectory.size()) +
                                     " poses");
  }
  ViewerWriteStats st;
  st.input_points = scene.map_points.size();

  // Template first: its absence is the most likely setup error.
  std::filesystem::path tpl = options.template_path;
  if (tpl.empty()) {
    auto found = defaultViewerTemplate();
    if (!found.ok()) return found.status();
    tpl = *found;
  }
  std::string html;
  LVI_RETURN_IF_ERROR(readFile(tpl, &html));
  const std::size_t at = html.find(kPlaceholder);
  if (at == std::string::npos || html.find(kPlaceholder, at + 1) != std::string::npos)
    return Status::FailedPrecondition(tpl.string() + " is not an lvi viewer template (it must hold " + kPlaceholder +
                                      " exactly once)");
  st.template_path = tpl;

  // Finite map points only (counted).
  std::vector<Eigen::Vector3f> pts;
  std::vector<float> inten;
  pts.reserve(scene.map_points.size());
  for (std::size_t i = 0; i < scene.map_points.size(); ++i) {
    const bool finite = scene.map_points[i].allFinite() && (!have_intensity || std::isfinite(scene.map_intensity[i]));
    if (!finite) { ++st.dropped_non_finite; continue; }
    pts.push_back(scene.map_points[i]);
    if (have_intensity) inten.push_back(scene.map_intensity[i]);
  }
  if (pts.empty()) return Status::InvalidArgument("the map has no finite point: there is nothing to show");
  auto finiteOnly = [&](const std::vector<Eigen::Vector3d>& in, std::vector<Eigen::Vector3d>* keep) {
    for (const auto& p : in) {
      if (p.allFinite()) keep->push_back(p);
      else ++st.dropped_non_finite;
    }
  };
  std::vector<Eigen::Vector3d> traj, gt;
  for (const auto& p : scene.trajectory) {
    if (!p.allFinite())
      return Status::InvalidArgument("the trajectory holds a non-finite position");  // loop indices refer to it
  }
  traj = scene.trajectory;
  finiteOnly(scene.ground_truth, &gt);

  std::vector<Eigen::Vector3f> map;
  std::vector<float> map_i;
  LVI_RETURN_IF_ERROR(downsampleToBudget(pts, have_intensity ? &inten : nullptr, options.max_points,
                                         options.min_voxel_size, &map, have_intensity ? &map_i : nullptr,
                                         &st.voxel_size));
  st.map_points = map.size();
  if (options.lod_order) {
    // Finest level: twice the downsampling voxel (the map is about one point per voxel).
    const std::vector<std::uint32_t> order = lodOrder(map, 2.0 * st.voxel_size);
    std::vector<Eigen::Vector3f> m2(map.size());
    std::vector<float> i2(map_i.size());
    for (std::size_t j = 0; j < order.size(); ++j) {
      m2[j] = map[order[j]];
      if (!map_i.empty()) i2[j] = map_i[order[j]];
    }
    map.swap(m2);
    map_i.swap(i2);
  }

  // Origin: the centre of the map's bounding box; the page works relative to it (float32).
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::max()), hi = -lo;
  for (const auto& p : map) { lo = lo.cwiseMin(p.cast<double>()); hi = hi.cwiseMax(p.cast<double>()); }
  const Eigen::Vector3d origin = 0.5 * (lo + hi);
  const Eigen::Vector3d rlo = lo - origin, rhi = hi - origin;
  std::vector<std::int16_t> q;
  q.reserve(3 * map.size());
  for (const auto& p : map) {
    for (int k = 0; k < 3; ++k) {
      const double ext = rhi[k] - rlo[k];
      const double t = ext > 0.0 ? (static_cast<double>(p[k]) - lo[k]) / ext : 0.0;
      const long v = std::lround(std::clamp(t, 0.0, 1.0) * 65535.0) - 32768;
      q.push_back(static_cast<std::int16_t>(v));
    }
  }
  std::string intensity_json = "null";
  double ilo = 0.0, ihi = 0.0;
  if (have_intensity) {
    ilo = *std::min_element(map_i.begin(), map_i.end());
    ihi = *std::max_element(map_i.begin(), map_i.end());
    std::vector<std::uint8_t> iq(map_i.size());
    for (std::size_t i = 0; i < map_i.size(); ++i)
      iq[i] = static_cast<std::uint8_t>(ihi > ilo ? std::lround((map_i[i] - ilo) / (ihi - ilo) * 255.0) : 0);
    intensity_json = "\"" + base64(iq.data(), iq.size()) + "\"";
  }

  std::string json;
  json.reserve(q.size() * 3 + 4096);
  json += "{\"version\":1,\"title\":" + jsonString(scene.title);
  json += ",\"origin\":" + vec3(origin);
  json += ",\"color_by\":\"" + std::string(options.color_by == ColorBy::kIntensity ? "intensity" : "height") + "\"";
  json += ",\"point_size\":" + num(options.point_size);
  json += ",\"map\":{\"count\":" + std::to_string(map.size()) + ",\"input_count\":" + std::to_string(st.input_points) +
          ",\"voxel\":" + num(st.voxel_size) +
          ",\"lod_order\":" + (options.lod_order ? "true" : "false") + ",\"min\":" + vec3(rlo) + ",\"max\":" + vec3(rhi) +
          ",\"intensity_range\":[" + num(ilo) + "," + num(ihi) + "],\"intensity_u8\":" + intensity_json +
          ",\"xyz_i16\":\"" + base64(q.data(), q.size() * sizeof(std::int16_t)) + "\"}";
  json += ",\"trajectory\":" + (traj.size() >= 2 ? f32Layer(traj, origin, true) : std::string("null"));
  json += ",\"ground_truth\":" + (gt.size() >= 2 ? f32Layer(gt, origin, true) : std::string("null"));
  if (!scene.loop_edges.empty()) {
    std::vector<Eigen::Vector3d> seg;
    seg.reserve(2 * scene.loop_edges.size());
    for (const auto& [a, b] : scene.loop_edges) { seg.push_back(traj[a]); seg.push_back(traj[b]); }
    json += ",\"loops\":" + f32Layer(seg, origin, false);
  } else {
    json += ",\"loops\":null";
  }
  json += "}";

  std::ofstream os(out, std::ios::binary | std::ios::trunc);
  if (!os) return Status::IoError("cannot write the viewer page " + out.string());
  os.write(html.data(), static_cast<std::streamsize>(at));
  os.write(json.data(), static_cast<std::streamsize>(json.size()));
  const std::size_t rest = at + std::strlen(kPlaceholder);
  os.write(html.data() + rest, static_cast<std::streamsize>(html.size() - rest));
  os.close();
  if (!os) return Status::IoError("error writing the viewer page " + out.string());
  st.bytes = at + json.size() + (html.size() - rest);
  if (stats) *stats = st;
  return Status::Ok();
}

}  // namespace lvi::viewer
