#include "lvi/sim/scalar_curve.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include "lvi/core/assert.hpp"

namespace lvi::sim {
namespace {

// Basis matrix of the uniform quintic B-spline, times 120: bⱼ(u) = Σₚ kM[p][j] uᵖ / 120
// (rows: power p of u, columns: control point j). Derived from the Cox–de Boor recursion on
// uniform knots (Qin's matrix form); tests check partition of unity and C⁴ continuity.
constexpr double kM[6][6] = {
    {1, 26, 66, 26, 1, 0},       {-5, -50, 0, 50, 5, 0},   {10, 20, -60, 20, 10, 0},
    {-10, 20, 0, -20, 10, 0},    {5, -20, 30, -20, 5, 0},  {-1, 5, -10, 10, -5, 1},
};

}  // namespace

QuinticBSpline::QuinticBSpline(double t0, double knot_spacing, std::vector<double> control_points)
    : t0_(t0), dt_(knot_spacing), control_(std::move(control_points)) {
  LVI_ASSERT(knot_spacing > 0.0, "QuinticBSpline: knot spacing must be positive");
  LVI_ASSERT(control_.size() >= static_cast<std::size_t>(kOrder),
             "QuinticBSpline: needs at least 6 control points");
}

double QuinticBSpline::tEnd() const {
  if (control_.size() < static_cast<std::size_t>(kOrder)) return t0_;
  return t0_ + static_cast<double>(control_.size() - kDegree) * dt_;
}

std::array<std::array<double, QuinticBSpline::kOrder>, 4> QuinticBSpline::basis(double u) {
  // Powers of u and their derivatives: d^k/du^k u^p = p!/(p-k)! u^(p-k).
  double pw[6];
  pw[0] = 1.0;
  for (int p = 1; p < 6; ++p) pw[p] = pw[p - 1] * u;
  std::array<std::array<double, kOrder>, 4> out{};
  for (int j = 0; j < kOrder; ++j) {
    for (int k = 0; k < 4; ++k) {
      double s = 0.0;
      for (int p = k; p < 6; ++p) {
        double falling = 1.0;  // p (p-1) ... (p-k+1)
        for (int m = 0; m < k; ++m) falling *= static_cast<double>(p - m);
        s += kM[p][j] * falling * pw[p - k];
      }
      out[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)] = s / 120.0;
    }
  }
  return out;
}

namespace {

// Segment index and local parameter for time t (clamped to the domain).
void locate(double t, double t0, double dt, std::size_t n_control, std::size_t* segment,
            double* u) {
  const double segments = static_cast<double>(n_control - QuinticBSpline::kDegree);
  double s = (t - t0) / dt;
  if (!(s > 0.0)) s = 0.0;  // also maps NaN to the start
  if (s > segments) s = segments;
  double i = std::floor(s);
  if (i > segments - 1.0) i = segments - 1.0;
  *segment = static_cast<std::size_t>(i);
  *u = s - i;
}

}  // namespace

CurveDerivatives QuinticBSpline::evaluate(double t) const {
  std::size_t seg = 0;
  double u = 0.0;
  locate(t, t0_, dt_, control_.size(), &seg, &u);
  const auto b = basis(u);
  double d[4] = {0, 0, 0, 0};
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < kOrder; ++j)
      d[k] += control_[seg + static_cast<std::size_t>(j)] *
              b[static_cast<std::size_t>(k)][static_cast<std::size_t>(j)];
  const double inv = 1.0 / dt_;
  return {d[0], d[1] * inv, d[2] * inv * inv, d[3] * inv * inv * inv};
}

double QuinticBSpline::value(double t) const {
  std::size_t seg = 0;
  double u = 0.0;
  locate(t, t0_, dt_, control_.size(), &seg, &u);
  double pw[6];
  pw[0] = 1.0;
  for (int p = 1; p < 6; ++p) pw[p] = pw[p - 1] * u;
  double d0 = 0.0;
  for (int j = 0; j < kOrder; ++j) {
    double s = 0.0;  // basis(u)[0][j] · 120, summed as there
    for (int p = 0; p < 6; ++p) s += kM[p][j] * pw[p];
    d0 += control_[seg + static_cast<std::size_t>(j)] * (s / 120.0);
  }
  return d0;
}

Status SplineFitOptions::validate() const {
  if (!(knot_spacing > 0.0) || !std::isfinite(knot_spacing))
    return Status::InvalidArgument("SplineFitOptions: knot_spacing must be a positive number of "
                                   "seconds, got " + std::to_string(knot_spacing));
  if (!(smoothing >= 0.0) || !std::isfinite(smoothing))
    return Status::InvalidArgument("SplineFitOptions: smoothing must be >= 0, got " +
                                   std::to_string(smoothing));
  if (!(endpoint_weight > 0.0) || !std::isfinite(endpoint_weight))
    return Status::InvalidArgument("SplineFitOptions: endpoint_weight must be > 0");
  return Status::Ok();
}

Expected<QuinticBSpline> fitQuinticBSpline(const std::vector<double>& t,
                                           const std::vector<double>& y,
                                           const SplineFitOptions& options) {
  LVI_RETURN_IF_ERROR(options.validate());
  if (t.size() != y.size())
    return Status::InvalidArgument("fitQuinticBSpline: " + std::to_string(t.size()) +
                                   " times but " + std::to_string(y.size()) + " values");
  if (t.size() < 2)
    return Status::InvalidArgument("fitQuinticBSpline: needs at least 2 samples, got " +
                                   std::to_string(t.size()));
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(y[i]))
      return Status::InvalidArgument("fitQuinticBSpline: sample " + std::to_string(i) +
                                     " is not finite");
    if (i > 0 && !(t[i] > t[i - 1]))
      return Status::InvalidArgument("fitQuinticBSpline: times must increase strictly; sample " +
                                     std::to_string(i) + " at t = " + std::to_string(t[i]) +
                                     " s follows t = " + std::to_string(t[i - 1]) + " s");
  }
  const double dt = options.knot_spacing;
  const double t0 = t.front();
  const double span = t.back() - t0;
  const auto segments =
      static_cast<std::size_t>(std::max(1.0, std::ceil(span / dt - 1e-9)));
  const std::size_t n = segments + QuinticBSpline::kDegree;

  // Normal equations (banded, width 6) assembled densely per band into triplets.
  using Triplet = Eigen::Triplet<double>;
  std::vector<Triplet> triplets;
  triplets.reserve(t.size() * 36 + n * 16);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(n));
  auto addRow = [&](std::size_t seg, const std::array<double, 6>& row, double target,
                    double weight) {
    for (int a = 0; a < 6; ++a) {
      const auto ia = static_cast<Eigen::Index>(seg + static_cast<std::size_t>(a));
      rhs[ia] += weight * row[static_cast<std::size_t>(a)] * target;
      for (int b = 0; b < 6; ++b)
        triplets.emplace_back(ia, static_cast<Eigen::Index>(seg + static_cast<std::size_t>(b)),
                              weight * row[static_cast<std::size_t>(a)] *
                                  row[static_cast<std::size_t>(b)]);
    }
  };
  for (std::size_t i = 0; i < t.size(); ++i) {
    std::size_t seg = 0;
    double u = 0.0;
    locate(t[i], t0, dt, n, &seg, &u);
    addRow(seg, QuinticBSpline::basis(u)[0], y[i], 1.0);
  }
  auto addRest = [&](double tr) {
    std::size_t seg = 0;
    double u = 0.0;
    locate(tr, t0, dt, n, &seg, &u);
    const auto b = QuinticBSpline::basis(u);
    std::array<double, 6> r1{}, r2{};
    for (std::size_t j = 0; j < 6; ++j) {
      r1[j] = b[1][j] / dt;
      r2[j] = b[2][j] / (dt * dt);
    }
    addRow(seg, r1, 0.0, options.endpoint_weight);
    addRow(seg, r2, 0.0, options.endpoint_weight);
  };
  if (options.rest_at_start) addRest(t.front());
  if (options.rest_at_end) addRest(t.back());

  // λ ∫ (s‴)² dt ≈ λ Σ (Δ³c)² / Δ⁵, plus a tiny term that keeps empty knot intervals determined.
  const double lambda = options.smoothing / std::pow(dt, 5) + 1e-9;
  const double d3[4] = {-1.0, 3.0, -3.0, 1.0};
  for (std::size_t k = 0; k + 3 < n; ++k)
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        triplets.emplace_back(static_cast<Eigen::Index>(k + static_cast<std::size_t>(a)),
                              static_cast<Eigen::Index>(k + static_cast<std::size_t>(b)),
                              lambda * d3[a] * d3[b]);

  Eigen::SparseMatrix<double> normal(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  normal.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
  if (solver.info() != Eigen::Success)
    return Status::NumericalError("fitQuinticBSpline: the normal equations are singular (" +
                                  std::to_string(t.size()) + " samples, " + std::to_string(n) +
                                  " control points); use a larger knot_spacing or smoothing");
  const Eigen::VectorXd c = solver.solve(rhs);
  if (solver.info() != Eigen::Success || !c.allFinite())
    return Status::NumericalError("fitQuinticBSpline: solving the normal equations failed");
  return QuinticBSpline(t0, dt, std::vector<double>(c.data(), c.data() + c.size()));
}

CurveDerivatives SinusoidSum::evaluate(double t) const {
  constexpr double kTwoPi = 6.283185307179586476925;
  CurveDerivatives d{offset_ + rate_ * t, rate_, 0.0, 0.0};
  for (const Term& term : terms_) {
    const double w = kTwoPi * term.frequency;
    const double s = std::sin(w * t + term.phase);
    const double c = std::cos(w * t + term.phase);
    d.value += term.amplitude * s;
    d.d1 += term.amplitude * w * c;
    d.d2 -= term.amplitude * w * w * s;
    d.d3 -= term.amplitude * w * w * w * c;
  }
  return d;
}

}  // namespace lvi::sim
