#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "lvi/viewer/viewer_html.hpp"

namespace fs = std::filesystem;
using lvi::viewer::ViewerOptions;
using lvi::viewer::ViewerScene;

namespace {

fs::path tempDir() {
  const fs::path d = fs::temp_directory_path() /
                     ("lvi_viewer_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
                      ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::create_directories(d);
  return d;
}

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A minimal template: the JSON lands between the markers.
fs::path writeTemplate(const fs::path& dir) {
  const fs::path p = dir / "template.html";
  std::ofstream(p) << "<html><script id=\"lvi-scene\" type=\"application/json\">__LVI_SCENE__</script></html>";
  return p;
}

std::string sceneJson(const std::string& page) {
  const std::string open = "type=\"application/json\">";
  const auto a = page.find(open) + open.size();
  const auto b = page.find("</script>", a);
  return page.substr(a, b - a);
}

// Value of "key": in a JSON text after position `from` (numbers, strings, arrays kept as text).
std::string field(const std::string& json, const std::string& key, std::size_t from = 0) {
  const std::string k = "\"" + key + "\":";
  auto a = json.find(k, from);
  if (a == std::string::npos) return {};
  a += k.size();
  std::size_t b = a;
  if (json[a] == '"') b = json.find('"', a + 1) + 1;
  else if (json[a] == '[') b = json.find(']', a) + 1;
  else while (b < json.size() && json[b] != ',' && json[b] != '}') ++b;
  return json.substr(a, b - a);
}

std::vector<std::uint8_t> unbase64(const std::string& s) {
  auto val = [](char c) -> int {
    if (c >= 'A' && c <= 'Z') return c - 'A';
    if (c >= 'a' && c <= 'z') return c - 'a' + 26;
    if (c >= '0' && c <= '9') return c - '0' + 52;
    if (c == '+') return 62;
    if (c == '/') return 63;
    return -1;
  };
  std::vector<std::uint8_t> out;
  std::uint32_t acc = 0;
  int bits = 0;
  for (char c : s) {
    const int v = val(c);
    if (v < 0) continue;
    acc = (acc << 6) | static_cast<std::uint32_t>(v);
    bits += 6;
    if (bits >= 8) { bits -= 8; out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xFF)); }
  }
  return out;
}

std::vector<double> parseArray(const std::string& a) {
  std::vector<double> v;
  std::stringstream ss(a.substr(1, a.size() - 2));
  std::string item;
  while (std::getline(ss, item, ',')) v.push_back(std::stod(item));
  return v;
}

ViewerScene randomScene(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-50.0f, 50.0f);
  ViewerScene s;
  for (std::size_t i = 0; i < n; ++i) {
    s.map_points.emplace_back(u(rng) + 1000.0f, u(rng) - 500.0f, 0.1f * u(rng));
    s.map_intensity.push_back(std::abs(u(rng)));
  }
  for (int i = 0; i < 50; ++i) s.trajectory.emplace_back(1000.0 + i, -500.0, 1.0);
  return s;
}

}  // namespace

TEST(Downsample, CentroidsOfOccupiedVoxels) {
  // Two points in one 1 m voxel, one alone in another: centroids and mean intensities.
  const std::vector<Eigen::Vector3f> pts = {{0.1f, 0.2f, 0.3f}, {0.5f, 0.6f, 0.7f}, {5.5f, 5.5f, 5.5f}};
  const std::vector<float> inten = {10.0f, 20.0f, 7.0f};
  std::vector<Eigen::Vector3f> out;
  std::vector<float> out_i;
  double voxel = 0.0;
  ASSERT_TRUE(lvi::viewer::downsampleToBudget(pts, &inten, 2, 1.0, &out, &out_i, &voxel).ok());
  ASSERT_EQ(out.size(), 2u);
  EXPECT_DOUBLE_EQ(voxel, 1.0);
  EXPECT_NEAR(out[0].x(), 0.3f, 1e-6);
  EXPECT_NEAR(out[0].z(), 0.5f, 1e-6);
  EXPECT_NEAR(out_i[0], 15.0f, 1e-6);
  EXPECT_NEAR(out[1].y(), 5.5f, 1e-6);
  EXPECT_NEAR(out_i[1], 7.0f, 1e-6);
}

TEST(Downsample, GrowsTheVoxelUntilTheBudgetHolds) {
  const ViewerScene s = randomScene(200000, 3);
  for (std::size_t budget : {100000u, 20000u, 1000u}) {
    std::vector<Eigen::Vector3f> out;
    double voxel = 0.0;
    ASSERT_TRUE(lvi::viewer::downsampleToBudget(s.map_points, nullptr, budget, 0.05, &out, nullptr, &voxel).ok());
    EXPECT_LE(out.size(), budget);
    EXPECT_GT(out.size(), budget / 4) << "the voxel grew far more than needed";
    EXPECT_GT(voxel, 0.05);
  }
}

TEST(Downsample, RejectsBadArguments) {
  std::vector<Eigen::Vector3f> out;
  const std::vector<Eigen::Vector3f> pts = {{0, 0, 0}};
  const std::vector<float> bad_i = {1.0f, 2.0f};
  EXPECT_EQ(lvi::viewer::downsampleToBudget(pts, &bad_i, 10, 0.1, &out, nullptr, nullptr).code(),
            lvi::StatusCode::kInvalidArgument);
  EXPECT_EQ(lvi::viewer::downsampleToBudget(pts, nullptr, 0, 0.1, &out, nullptr, nullptr).code(),
            lvi::StatusCode::kInvalidArgument);
}

TEST(WriteViewerHtml, EncodesPositionsWithinTheQuantisationStep) {
  const fs::path dir = tempDir();
  ViewerScene s = randomScene(5000, 1);
  s.ground_truth = s.trajectory;
  s.loop_edges = {{0, 49}};
  s.title = "a <b> \"title\"";
  ViewerOptions opt;
  opt.template_path = writeTemplate(dir);
  opt.min_voxel_size = 0.0;  // keep every point: positions can be compared one to one
  opt.lod_order = false;     // and in input order
  lvi::viewer::ViewerWriteStats stats;
  ASSERT_TRUE(lvi::viewer::writeViewerHtml(dir / "out.html", s, opt, &stats).ok());
  EXPECT_EQ(stats.map_points, 5000u);
  const std::string page = readAll(dir / "out.html");
  EXPECT_EQ(stats.bytes, page.size());
  const std::string json = sceneJson(page);
  EXPECT_EQ(json.find('<'), std::string::npos) << "the title must be escaped";
  const auto origin = parseArray(field(json, "origin"));
  const auto map_at = json.find("\"map\":");
  const auto lo = parseArray(field(json, "min", map_at));
  const auto hi = parseArray(field(json, "max", map_at));
  ASSERT_EQ(field(json, "count", map_at), "5000");
  const std::string b64 = field(json, "xyz_i16", map_at);
  const auto bytes = unbase64(b64.substr(1, b64.size() - 2));
  ASSERT_EQ(bytes.size(), 5000u * 3u * 2u);
  std::vector<std::int16_t> q(bytes.size() / 2);
  std::memcpy(q.data(), bytes.data(), bytes.size());
  for (std::size_t i = 0; i < 5000; ++i) {
    for (int k = 0; k < 3; ++k) {
      const double step = (hi[k] - lo[k]) / 65535.0;
      const double p = origin[k] + lo[k] + (q[3 * i + k] + 32768.0) * step;
      ASSERT_NEAR(p, s.map_points[i][k], 0.5 * step + 1e-4) << "point " << i << " axis " << k;
    }
  }
  // Layers present.
  EXPECT_NE(field(json, "trajectory"), "null");
  EXPECT_NE(field(json, "ground_truth"), "null");
  EXPECT_NE(field(json, "loops"), "null");
  EXPECT_NE(field(json, "intensity_u8"), "null");
}

// Every prefix of the level-of-detail order is an even subsample: a permutation, whose first
// points fall in (nearly) distinct cells of a coarse grid and cover it.
TEST(LodOrder, PermutationWithEvenPrefixes) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 64.0f);
  std::vector<Eigen::Vector3f> pts;
  // A plane, densely sampled at one end (x < 8) so that a uniform random prefix would be uneven.
  for (int i = 0; i < 40000; ++i) {
    const float x = i < 30000 ? u(rng) / 8.0f : u(rng);
    pts.emplace_back(x, u(rng), 0.0f);
  }
  const auto order = lvi::viewer::lodOrder(pts, 0.25);
  ASSERT_EQ(order.size(), pts.size());
  std::vector<bool> seen(pts.size(), false);
  for (auto i : order) {
    ASSERT_LT(i, pts.size());
    EXPECT_FALSE(seen[i]) << "index " << i << " twice";
    seen[i] = true;
  }
  // The first 256 points on the 16 x 16 grid of ~4 m cells over the bounding box (the third
  // level of cells of extent / 16: 16 + 48 + 192 new cells): one per cell.
  float x0 = 1e9f, y0 = 1e9f, x1 = -1e9f, y1 = -1e9f;
  for (const auto& p : pts) { x0 = std::min(x0, p.x()); y0 = std::min(y0, p.y()); x1 = std::max(x1, p.x()); y1 = std::max(y1, p.y()); }
  const float cell = std::max(x1 - x0, y1 - y0) / 16.0f;
  std::vector<int> per_cell(256, 0);
  for (std::size_t j = 0; j < 256; ++j) {
    const auto& p = pts[order[j]];
    per_cell[std::min(15, int((p.x() - x0) / cell)) * 16 + std::min(15, int((p.y() - y0) / cell))] += 1;
  }
  int empty = 0, max_count = 0;
  for (int c : per_cell) { empty += c == 0; max_count = std::max(max_count, c); }
  EXPECT_EQ(empty, 0) << "every 4 m cell holds one of the first 256 points";
  EXPECT_EQ(max_count, 1);
  // The dense strip (1/8 of the area, 3/4 of the points) holds about 1/8 of a 4000-point prefix.
  int in_strip = 0;
  for (std::size_t j = 0; j < 4000; ++j) in_strip += pts[order[j]].x() < 8.0f;
  EXPECT_LT(in_strip, 4000 / 4);
  // Deterministic.
  EXPECT_EQ(lvi::viewer::lodOrder(pts, 0.25), order);
  EXPECT_TRUE(lvi::viewer::lodOrder({}, 1.0).empty());
}

TEST(WriteViewerHtml, LodOrderKeepsEveryPoint) {
  const fs::path dir = tempDir();
  const ViewerScene s = randomScene(3000, 3);
  ViewerOptions opt;
  opt.template_path = writeTemplate(dir);
  opt.min_voxel_size = 0.0;
  ASSERT_TRUE(lvi::viewer::writeViewerHtml(dir / "out.html", s, opt).ok());
  const std::string json = sceneJson(readAll(dir / "out.html"));
  const auto map_at = json.find("\"map\":");
  EXPECT_EQ(field(json, "lod_order", map_at), "true");
  const std::string b64 = field(json, "xyz_i16", map_at);
  const auto bytes = unbase64(b64.substr(1, b64.size() - 2));
  ASSERT_EQ(bytes.size(), 3000u * 6u);
  std::vector<std::int16_t> q(bytes.size() / 2);
  std::memcpy(q.data(), bytes.data(), bytes.size());
  const auto lo = parseArray(field(json, "min", map_at));
  const auto hi = parseArray(field(json, "max", map_at));
  const auto origin = parseArray(field(json, "origin"));
  // Same multiset of positions (to the quantisation step): sort both by x.
  std::vector<double> in_x, out_x;
  for (const auto& p : s.map_points) in_x.push_back(p.x());
  for (std::size_t i = 0; i < 3000; ++i) out_x.push_back(origin[0] + lo[0] + (q[3 * i] + 32768.0) * (hi[0] - lo[0]) / 65535.0);
  std::sort(in_x.begin(), in_x.end());
  std::sort(out_x.begin(), out_x.end());
  for (std::size_t i = 0; i < 3000; ++i) ASSERT_NEAR(in_x[i], out_x[i], (hi[0] - lo[0]) / 65535.0 + 1e-4);
}

TEST(WriteViewerHtml, RespectsThePointBudget) {
  const fs::path dir = tempDir();
  const ViewerScene s = randomScene(100000, 2);
  ViewerOptions opt;
  opt.template_path = writeTemplate(dir);
  opt.max_points = 10000;
  lvi::viewer::ViewerWriteStats stats;
  ASSERT_TRUE(lvi::viewer::writeViewerHtml(dir / "out.html", s, opt, &stats).ok());
  EXPECT_LE(stats.map_points, 10000u);
  EXPECT_GT(stats.voxel_size, 0.0);
  // About 8 bytes per point (6 of int16, 1 of intensity, base64's 4/3) plus the template.
  EXPECT_LT(stats.bytes, stats.map_points * 10 + 4096);
}

TEST(WriteViewerHtml, EmptyMapIsAClearError) {
  const fs::path dir = tempDir();
  ViewerScene s;
  s.trajectory = {{0, 0, 0}, {1, 0, 0}};
  ViewerOptions opt;
  opt.template_path = writeTemplate(dir);
  const lvi::Status st = lvi::viewer::writeViewerHtml(dir / "out.html", s, opt);
  EXPECT_EQ(st.code(), lvi::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("empty"), std::string::npos) << st;
  EXPECT_FALSE(fs::exists(dir / "out.html"));
}

TEST(WriteViewerHtml, AllNonFiniteMapIsAnError) {
  const fs::path dir = tempDir();
  ViewerScene s;
  s.map_points = {Eigen::Vector3f::Constant(std::nanf(""))};
  ViewerOptions opt;
  opt.template_path = writeTemplate(dir);
  EXPECT_EQ(lvi::viewer::writeViewerHtml(dir / "out.html", s, opt).code(), lvi::StatusCode::kInvalidArgument);
}

TEST(WriteViewerHtml, MissingOrInvalidTemplateIsAnError) {
  const fs::path dir = tempDir();
  const ViewerScene s = randomScene(10, 4);
  ViewerOptions opt;
  opt.template_path = dir / "does_not_exist.html";
  lvi::Status st = lvi::viewer::writeViewerHtml(dir / "out.html", s, opt);
  EXPECT_EQ(st.code(), lvi::StatusCode::kIoError);
  EXPECT_NE(st.message().find("does_not_exist.html"), std::string::npos) << st;
  std::ofstream(dir / "plain.html") << "<html>no placeholder</html>";
  opt.template_path = dir / "plain.html";
  st = lvi::viewer::writeViewerHtml(dir / "out.html", s, opt);
  EXPECT_EQ(st.code(), lvi::StatusCode::kFailedPrecondition);
  EXPECT_NE(st.message().find("not an lvi viewer template"), std::string::npos) << st;
}

TEST(WriteViewerHtml, BadLoopIndexAndUnwritableOutput) {
  const fs::path dir = tempDir();
  ViewerScene s = randomScene(10, 5);
  ViewerOptions opt;
  opt.template_path = writeTemplate(dir);
  s.loop_edges = {{3, 50}};
  EXPECT_EQ(lvi::viewer::writeViewerHtml(dir / "out.html", s, opt).code(), lvi::StatusCode::kInvalidArgument);
  s.loop_edges.clear();
  EXPECT_EQ(lvi::viewer::writeViewerHtml(dir / "no_such_dir" / "out.html", s, opt).code(),
            lvi::StatusCode::kIoError);
  opt.max_points = 0;
  EXPECT_EQ(lvi::viewer::writeViewerHtml(dir / "out.html", s, opt).code(), lvi::StatusCode::kInvalidArgument);
}

TEST(WriteViewerHtml, BuiltTemplate) {
  if (!LVI_HAVE_VIEWER_TEMPLATE) GTEST_SKIP() << "the viewer template is not built (Node.js/npm not found)";
  auto tpl = lvi::viewer::defaultViewerTemplate();
  ASSERT_TRUE(tpl.ok()) << tpl.status();
  const fs::path dir = tempDir();
  const ViewerScene s = randomScene(1000, 6);
  lvi::viewer::ViewerWriteStats stats;
  ASSERT_TRUE(lvi::viewer::writeViewerHtml(dir / "out.html", s, {}, &stats).ok());
  const std::string page = readAll(dir / "out.html");
  EXPECT_EQ(page.find("__LVI_SCENE__"), std::string::npos);
  EXPECT_NE(page.find("lviViewer"), std::string::npos) << "the page script is inlined";
  EXPECT_EQ(page.find("<script src="), std::string::npos) << "no external script";
}
