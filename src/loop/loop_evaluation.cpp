#include "lvi/loop/loop_evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "lvi/io/image_io.hpp"

namespace lvi::loop {

PrCurve computePrCurve(const std::vector<QueryOutcome>& outcomes) {
  PrCurve c;
  c.num_queries = outcomes.size();
  std::size_t correct_top1 = 0;
  std::vector<const QueryOutcome*> cand;
  for (const QueryOutcome& o : outcomes) {
    if (o.has_true_match) ++c.num_positive_queries;
    if (o.has_candidate) cand.push_back(&o);
    if (o.has_true_match && o.has_candidate && o.correct) ++correct_top1;
  }
  c.recall_at_1 = c.num_positive_queries > 0
                      ? static_cast<double>(correct_top1) / static_cast<double>(c.num_positive_queries)
                      : 0.0;
  std::stable_sort(cand.begin(), cand.end(),
                   [](const QueryOutcome* a, const QueryOutcome* b) { return a->score > b->score; });
  std::size_t tp = 0, fp = 0;
  double prev_recall = 0.0;
  for (std::size_t i = 0; i < cand.size(); ++i) {
    // A correct candidate is a TP only for a query that has a true match (always, by definition).
    if (cand[i]->correct) ++tp; else ++fp;
    // Emit a point after the last candidate of each score value (ties share a threshold).
    if (i + 1 < cand.size() && cand[i + 1]->score == cand[i]->score) continue;
    PrPoint p;
    p.threshold = cand[i]->score;
    p.tp = tp;
    p.fp = fp;
    p.precision = static_cast<double>(tp) / static_cast<double>(tp + fp);
    p.recall = c.num_positive_queries > 0 ? static_cast<double>(tp) / c.num_positive_queries : 0.0;
    c.average_precision += p.precision * (p.recall - prev_recall);
    prev_recall = p.recall;
    const double f1 = p.precision + p.recall > 0 ? 2 * p.precision * p.recall / (p.precision + p.recall) : 0.0;
    if (f1 > c.f1_max) {
      c.f1_max = f1;
      c.f1_threshold = p.threshold;
      c.precision_at_f1 = p.precision;
      c.recall_at_f1 = p.recall;
    }
    c.points.push_back(p);
  }
  return c;
}

Status writePrCurveCsv(const std::filesystem::path& path, const PrCurve& curve) {
  std::ofstream f(path);
  if (!f) return Status::IoError("writePrCurveCsv: cannot open '" + path.string() + "'");
  f << "threshold,precision,recall,tp,fp\n";
  f.precision(9);
  for (const PrPoint& p : curve.points)
    f << p.threshold << ',' << p.precision << ',' << p.recall << ',' << p.tp << ',' << p.fp << '\n';
  if (!f) return Status::IoError("writePrCurveCsv: write failed for '" + path.string() + "'");
  return Status::Ok();
}

namespace {
void line(GrayImage& im, double x0, double y0, double x1, double y1, std::uint8_t v, int dash, int width) {
  const int steps = static_cast<int>(std::max(std::abs(x1 - x0), std::abs(y1 - y0))) + 1;
  for (int s = 0; s <= steps; ++s) {
    if (dash > 0 && (s / dash) % 2 == 1) continue;
    const double t = static_cast<double>(s) / steps;
    const int u = static_cast<int>(std::lround(x0 + t * (x1 - x0)));
    const int w = static_cast<int>(std::lround(y0 + t * (y1 - y0)));
    for (int du = -width / 2; du <= width / 2; ++du)
      for (int dv = -width / 2; dv <= width / 2; ++dv)
        if (im.inside(u + du, w + dv)) im.at(u + du, w + dv) = v;
  }
}
}  // namespace

GrayImage renderPrCurves(const std::vector<PrCurve>& curves, int size) {
  size = std::max(size, 64);
  GrayImage im(size, size, 255);
  const double m = 0.08 * size, span = size - 2 * m;
  auto X = [&](double r) { return m + r * span; };
  auto Y = [&](double p) { return size - m - p * span; };
  for (int k = 0; k <= 10; ++k) {  // grid
    line(im, X(k / 10.0), Y(0), X(k / 10.0), Y(1), 220, 3, 1);
    line(im, X(0), Y(k / 10.0), X(1), Y(k / 10.0), 220, 3, 1);
  }
  line(im, X(0), Y(0), X(1), Y(0), 0, 0, 2);  // axes
  line(im, X(0), Y(0), X(0), Y(1), 0, 0, 2);
  const std::uint8_t levels[4] = {0, 90, 150, 40};
  const int dashes[4] = {0, 6, 2, 12};
  for (std::size_t i = 0; i < curves.size(); ++i) {
    const auto& pts = curves[i].points;
    double pr = 0.0, pp = pts.empty() ? 1.0 : pts.front().precision;
    for (const PrPoint& p : pts) {
      line(im, X(pr), Y(pp), X(p.recall), Y(p.precision), levels[i % 4], dashes[i % 4], 3);
      pr = p.recall;
      pp = p.precision;
    }
  }
  return im;
}

Status writePrCurvePng(const std::filesystem::path& path, const std::vector<PrCurve>& curves, int size) {
  return io::writeGrayPng(path, renderPrCurves(curves, size));
}

}  // namespace lvi::loop
