// Affine brightness compensation (docs/vision.md §4): the current image is modelled as
//   I_cur ≈ α Q + β                                                            (Eq. V4)
// where Q are reference patch values normalised to the map's radiance units (the first frame's
// brightness: α = 1, β = 0). α absorbs exposure time and gain changes, β an offset. Each frame's
// (α, β) is estimated in closed form at every linearisation point by moment matching over all
// patch pixels in view (Huber weights from the previous residuals), and new reference patches are
// stored as (I − β) / α.
#pragma once

#include <cmath>
#include <cstddef>

namespace lvi::vision {

struct AffineBrightness {
  double alpha = 1.0;  // gain (dimensionless)
  double beta = 0.0;   // offset [grey levels]
  double apply(double q) const { return alpha * q + beta; }
  double normalise(double i) const { return (i - beta) / alpha; }
};

// Moment matching over n samples (weights w, or all 1): α = σ_I / σ_Q, β = μ_I − α μ_Q, the
// weighted means and standard deviations of the current and reference values (Eq. V4'). Unlike a
// pixel-wise regression it does not shrink α towards 0 when the patches are still misaligned at
// the first iterations (a regression then explains the image by its mean and flattens the cost).
// Returns false (out untouched) when degenerate (fewer than 2 samples, no spread in Q) or when α
// falls outside [min_alpha, max_alpha].
inline bool fitAffineBrightness(const float* I, const float* Q, const float* w, std::size_t n,
                                AffineBrightness* out, double min_alpha = 0.2,
                                double max_alpha = 5.0) {
  double sw = 0, sq = 0, si = 0, sqq = 0, sii = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double wk = w ? w[k] : 1.0;
    sw += wk;
    sq += wk * Q[k];
    si += wk * I[k];
    sqq += wk * Q[k] * Q[k];
    sii += wk * I[k] * I[k];
  }
  if (n < 2 || !(sw > 0.0)) return false;
  const double mq = sq / sw, mi = si / sw;
  const double vq = sqq / sw - mq * mq, vi = sii / sw - mi * mi;
  if (!(vq > 1e-6) || !(vi >= 0.0)) return false;
  const double alpha = std::sqrt(vi / vq);
  const double beta = mi - alpha * mq;
  if (!(alpha >= min_alpha && alpha <= max_alpha) || !std::isfinite(beta)) return false;
  out->alpha = alpha;
  out->beta = beta;
  return true;
}

}  // namespace lvi::vision
