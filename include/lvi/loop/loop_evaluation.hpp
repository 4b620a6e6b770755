// Place-recognition evaluation: precision–recall of a detector's top-1 candidate per query, with
// ground truth from positions (a loop is a pair of keyframes closer than a threshold, e.g. 4 m).
//
// Protocol (as in the Scan Context / OverlapNet evaluations): every query that has at least one
// eligible (older than the exclusion) database keyframe yields its top-1 candidate and score.
// For a score threshold τ: the query is a predicted loop if score ≥ τ; a true positive when that
// candidate is a true match, a false positive otherwise; recall = TP / (queries that have a true
// match among the eligible keyframes). F1max is the best F1 = 2PR/(P+R) over τ; recall@1 the
// fraction of queries with a true match whose top-1 candidate is one (threshold-free).
#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "lvi/core/image.hpp"
#include "lvi/core/status.hpp"
#include "lvi/loop/loop_detector.hpp"

namespace lvi::loop {

struct QueryOutcome {
  KeyframeId query_id = 0;
  bool has_true_match = false;  // some eligible keyframe is within the ground-truth threshold
  bool has_candidate = false;   // the detector returned a candidate
  double score = 0.0;           // top-1 score
  bool correct = false;         // top-1 candidate is a true match
  KeyframeId match_id = 0;
  double match_distance = 0.0;  // [m] ground-truth distance query ↔ top-1 candidate
};

struct PrPoint {
  double threshold = 0.0;
  double precision = 1.0;
  double recall = 0.0;
  std::size_t tp = 0, fp = 0;
};

struct PrCurve {
  std::vector<PrPoint> points;   // by decreasing threshold (increasing recall)
  double f1_max = 0.0;
  double f1_threshold = 0.0;     // τ of F1max
  double precision_at_f1 = 0.0, recall_at_f1 = 0.0;
  double recall_at_1 = 0.0;
  double average_precision = 0.0;  // area under the curve (step interpolation)
  std::size_t num_queries = 0;          // queries evaluated
  std::size_t num_positive_queries = 0; // with a true match
};

PrCurve computePrCurve(const std::vector<QueryOutcome>& outcomes);

// CSV: threshold,precision,recall,tp,fp (one row per curve point).
Status writePrCurveCsv(const std::filesystem::path& path, const PrCurve& curve);

// A plot of one or more curves (recall on x, precision on y, both [0, 1]) as an 8-bit grey
// image: axes, a 0.1 grid, curve k drawn with its own grey level and dash pattern. Written as PNG
// by writePrCurvePng (through lvi::io; Unsupported without image codecs).
GrayImage renderPrCurves(const std::vector<PrCurve>& curves, int size_px = 512);
Status writePrCurvePng(const std::filesystem::path& path, const std::vector<PrCurve>& curves,
                       int size_px = 512);

}  // namespace lvi::loop
