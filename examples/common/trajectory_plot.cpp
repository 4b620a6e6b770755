// Top-view trajectory plot with OpenCV drawing: x right, y up, one scale for both axes.
#include <algorithm>
#include <cmath>
#include <string>

#include "lvi_example/summary.hpp"

#ifdef LVI_EXAMPLE_HAVE_OPENCV
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#endif

namespace lvi::example {

#ifdef LVI_EXAMPLE_HAVE_OPENCV
namespace {

// 1, 2 or 5 × 10^k closest below `x`.
double niceLength(double x) {
  if (!(x > 0.0)) return 1.0;
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double m : {5.0, 2.0, 1.0})
    if (m * p <= x) return m * p;
  return p;
}

std::string metres(double v) {
  char buf[32];
  if (v >= 1.0) std::snprintf(buf, sizeof(buf), "%g m", v);
  else std::snprintf(buf, sizeof(buf), "%g cm", v * 100.0);
  return buf;
}

}  // namespace

Status writeTrajectoryPlot(const std::filesystem::path& png, const RunRecord& run, const PlotOptions& options) {
  if (options.width < 200 || options.height < 200)
    return Status::InvalidArgument("writeTrajectoryPlot: the image must be at least 200 x 200 px");
  const std::vector<SE3d> est = alignedEstimate(run);
  std::vector<Eigen::Vector2d> e, g;
  for (const auto& T : est) e.emplace_back(T.translation().x(), T.translation().y());
  for (const auto& T : run.gt)
    if (T) g.emplace_back(T->translation().x(), T->translation().y());
  if (e.empty()) return Status::InvalidArgument("writeTrajectoryPlot: no poses to plot");

  Eigen::Vector2d lo = e.front(), hi = e.front();
  for (const auto* v : {&e, &g})
    for (const auto& p : *v) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  const int margin = 60, top = 50, bottom = 70;
  const double plot_w = options.width - 2.0 * margin, plot_h = options.height - top - bottom;
  const Eigen::Vector2d span = (hi - lo).cwiseMax(Eigen::Vector2d(1e-3, 1e-3));
  const double scale = std::min(plot_w / span.x(), plot_h / span.y());  // px per metre, both axes
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround(margin + plot_w / 2 + (p.x() - centre.x()) * scale)),
                     static_cast<int>(std::lround(top + plot_h / 2 - (p.y() - centre.y()) * scale)));
  };

  cv::Mat img(options.height, options.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const cv::Scalar grey(200, 200, 200), black(0, 0, 0), blue(200, 90, 20);
  // Grid every scale-bar length.
  const double bar_m = niceLength(plot_w / scale / 5.0);
  for (double x = std::ceil((centre.x() - plot_w / 2 / scale) / bar_m) * bar_m; x <= centre.x() + plot_w / 2 / scale; x += bar_m) {
    const int u = px({x, 0}).x;
    cv::line(img, {u, top}, {u, static_cast<int>(top + plot_h)}, grey, 1);
  }
  for (double y = std::ceil((centre.y() - plot_h / 2 / scale) / bar_m) * bar_m; y <= centre.y() + plot_h / 2 / scale; y += bar_m) {
    const int v = px({0, y}).y;
    cv::line(img, {margin, v}, {static_cast<int>(margin + plot_w), v}, grey, 1);
  }
  cv::rectangle(img, {margin, top}, {static_cast<int>(margin + plot_w), static_cast<int>(top + plot_h)}, black, 1);

  auto polyline = [&](const std::vector<Eigen::Vector2d>& v, const cv::Scalar& colour) {
    std::vector<cv::Point> pts;
    for (const auto& p : v) pts.push_back(px(p));
    if (pts.size() >= 2) cv::polylines(img, pts, false, colour, 2, cv::LINE_AA);
    if (!pts.empty()) {
      cv::circle(img, pts.front(), 6, colour, 2, cv::LINE_AA);                    // start
      cv::drawMarker(img, pts.back(), colour, cv::MARKER_TILTED_CROSS, 12, 2);  // end
    }
  };
  if (!g.empty()) polyline(g, black);
  polyline(e, blue);

  // Legend (top left, inside the frame).
  const int fx = cv::FONT_HERSHEY_SIMPLEX;
  int ly = top + 22;
  auto legend = [&](const cv::Scalar& colour, const std::string& text) {
    cv::line(img, {margin + 12, ly - 5}, {margin + 42, ly - 5}, colour, 3, cv::LINE_AA);
    cv::putText(img, text, {margin + 50, ly}, fx, 0.5, black, 1, cv::LINE_AA);
    ly += 22;
  };
  legend(blue, g.empty() ? "estimate" : "estimate (SE(3)-aligned)");
  if (!g.empty()) legend(black, "ground truth");
  cv::putText(img, "o start   x end", {margin + 12, ly}, fx, 0.45, black, 1, cv::LINE_AA);

  // Scale bar (bottom left, under the frame) and axis note.
  const int bar_px = static_cast<int>(std::lround(bar_m * scale));
  const int by = static_cast<int>(top + plot_h) + 30;
  cv::line(img, {margin, by}, {margin + bar_px, by}, black, 3);
  cv::line(img, {margin, by - 6}, {margin, by + 6}, black, 2);
  cv::line(img, {margin + bar_px, by - 6}, {margin + bar_px, by + 6}, black, 2);
  cv::putText(img, metres(bar_m) + " (grid spacing)", {margin + bar_px + 12, by + 5}, fx, 0.5, black, 1, cv::LINE_AA);
  cv::putText(img, "top view: x right, y up, equal axes", {margin, by + 28}, fx, 0.45, black, 1, cv::LINE_AA);
  if (!options.title.empty()) cv::putText(img, options.title, {margin, 32}, fx, 0.7, black, 1, cv::LINE_AA);

  std::error_code ec;
  if (png.has_parent_path()) std::filesystem::create_directories(png.parent_path(), ec);
  try {
    if (!cv::imwrite(png.string(), img)) return Status::IoError(png.string() + ": cannot write the plot");
  } catch (const cv::Exception& ex) {
    return Status::IoError(png.string() + ": " + ex.what());
  }
  return Status::Ok();
}

#else

Status writeTrajectoryPlot(const std::filesystem::path&, const RunRecord&, const PlotOptions&) {
  return Status::Unsupported("writeTrajectoryPlot: built without OpenCV");
}

#endif

}  // namespace lvi::example
