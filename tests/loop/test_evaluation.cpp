// Precision–recall evaluation on hand-checkable outcome sets.
#include <gtest/gtest.h>

#include "lvi/loop/loop_evaluation.hpp"

namespace {

using namespace lvi::loop;

QueryOutcome q(bool truth, bool cand, double score, bool correct) {
  QueryOutcome o;
  o.has_true_match = truth;
  o.has_candidate = cand;
  o.score = score;
  o.correct = correct;
  return o;
}

TEST(LoopEvaluation, PrCurveOfAKnownRanking) {
  // Scores: 0.9 correct, 0.8 wrong (no true loop), 0.7 correct, 0.6 wrong (has a loop).
  // 4 positive queries in all (one without candidate).
  const std::vector<QueryOutcome> o = {q(true, true, 0.9, true), q(false, true, 0.8, false),
                                       q(true, true, 0.7, true), q(true, true, 0.6, false),
                                       q(true, false, 0.0, false)};
  const PrCurve c = computePrCurve(o);
  ASSERT_EQ(c.points.size(), 4u);
  EXPECT_EQ(c.num_positive_queries, 4u);
  EXPECT_DOUBLE_EQ(c.points[0].precision, 1.0);
  EXPECT_DOUBLE_EQ(c.points[0].recall, 0.25);
  EXPECT_DOUBLE_EQ(c.points[2].precision, 2.0 / 3.0);
  EXPECT_DOUBLE_EQ(c.points[2].recall, 0.5);
  // F1 at each point: 0.4, 1/3, 4/7, 0.5 → max 4/7 at τ = 0.7.
  EXPECT_DOUBLE_EQ(c.f1_max, 4.0 / 7.0);
  EXPECT_DOUBLE_EQ(c.f1_threshold, 0.7);
  EXPECT_DOUBLE_EQ(c.recall_at_1, 0.5);
  // Monotone recall; precision in [0, 1].
  for (std::size_t i = 1; i < c.points.size(); ++i) EXPECT_GE(c.points[i].recall, c.points[i - 1].recall);
}

TEST(LoopEvaluation, TiesShareOneThresholdAndEmptyInputIsHarmless) {
  const PrCurve c = computePrCurve({q(true, true, 0.5, true), q(true, true, 0.5, false)});
  ASSERT_EQ(c.points.size(), 1u);
  EXPECT_DOUBLE_EQ(c.points[0].precision, 0.5);
  const PrCurve e = computePrCurve({});
  EXPECT_TRUE(e.points.empty());
  EXPECT_EQ(e.f1_max, 0.0);
  const lvi::GrayImage im = renderPrCurves({c, e}, 200);
  EXPECT_EQ(im.width, 200);
  EXPECT_EQ(im.height, 200);
  EXPECT_FALSE(writePrCurveCsv("/nonexistent_dir_xyz/pr.csv", c).ok());
}

}  // namespace
