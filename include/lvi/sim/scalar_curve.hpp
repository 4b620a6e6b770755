// Smooth scalar functions of time with analytic derivatives: the building blocks of the
// simulator's continuous-time trajectories (lvi/sim/trajectory.hpp).
//
// - QuinticBSpline: a uniform quintic B-spline (C⁴), evaluated with its basis matrix; fitted to
//   samples by penalised least squares (fitQuinticBSpline), so that a trajectory given as noisy or
//   piecewise samples becomes one smooth function whose derivatives are exact.
// - SinusoidSum: offset + rate·t + Σ aₖ sin(2π fₖ t + φₖ), closed form.
#pragma once

#include <array>
#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/status.hpp"

namespace lvi::sim {

// Value and first three time derivatives of a scalar curve at one instant (units of the curve
// per s^k).
struct CurveDerivatives {
  double value = 0.0;
  double d1 = 0.0;
  double d2 = 0.0;
  double d3 = 0.0;
};

class ScalarCurve {
 public:
  virtual ~ScalarCurve() = default;
  virtual CurveDerivatives evaluate(double t) const = 0;
  // s(t) alone: equal to evaluate(t).value (bit for bit); a curve may compute it more cheaply.
  virtual double value(double t) const { return evaluate(t).value; }
};

// Uniform quintic B-spline s(t) = Σⱼ cᵢ₊ⱼ bⱼ(u), with segment i = ⌊(t − t0)/Δ⌋ and
// u = (t − t0)/Δ − i. With n control points it is defined on [t0, t0 + (n − 5)Δ]; outside,
// time is clamped to that interval (value held, derivatives of the end point).
class QuinticBSpline final : public ScalarCurve {
 public:
  static constexpr int kDegree = 5;
  static constexpr int kOrder = kDegree + 1;

  QuinticBSpline() = default;
  // Requires knot_spacing > 0 and at least kOrder control points (asserted).
  QuinticBSpline(double t0, double knot_spacing, std::vector<double> control_points);

  CurveDerivatives evaluate(double t) const override;
  // The value row of evaluate() alone (the poses of a LiDAR sweep need no derivatives), with
  // the same operations in the same order, so the result is the same to the last bit.
  double value(double t) const override;

  double tStart() const { return t0_; }
  double tEnd() const;
  double knotSpacing() const { return dt_; }
  const std::vector<double>& controlPoints() const { return control_; }

  // bⱼ(u) and its derivatives with respect to u, for j = 0..5: rows are d⁰..d³.
  static std::array<std::array<double, kOrder>, 4> basis(double u);

 private:
  double t0_ = 0.0;
  double dt_ = 1.0;
  std::vector<double> control_;
};

struct SplineFitOptions {
  double knot_spacing = 0.2;  // Δ [s]; the spline cannot follow detail much faster than this
  // λ of the penalty λ ∫ (s‴(t))² dt (units: curve² s⁵). 0 is plain least squares (still
  // regularised by a tiny internal term, so that knots without samples stay determined).
  double smoothing = 0.0;
  // Extra constraints s′ = s″ = 0 at the first / last sample (a vehicle at rest), weighted as
  // `endpoint_weight` samples each.
  bool rest_at_start = false;
  bool rest_at_end = false;
  double endpoint_weight = 1.0e4;

  Status validate() const;
};

// Fits s(t) to samples (tᵢ, yᵢ), tᵢ strictly increasing, by minimising
//   Σ (s(tᵢ) − yᵢ)² + λ ∫ (s‴)² dt   (+ the optional rest constraints).
// The spline's domain starts at t₀ and covers tₙ₋₁. Errors: fewer than 2 samples, sizes that do
// not match, non-finite values, times not strictly increasing, bad options.
Expected<QuinticBSpline> fitQuinticBSpline(const std::vector<double>& t,
                                           const std::vector<double>& y,
                                           const SplineFitOptions& options);

// offset + rate·t + Σₖ amplitudeₖ · sin(2π frequencyₖ t + phaseₖ).
class SinusoidSum final : public ScalarCurve {
 public:
  struct Term {
    double amplitude = 0.0;  // curve units
    double frequency = 0.0;  // [Hz]
    double phase = 0.0;      // [rad]
  };
  SinusoidSum() = default;
  SinusoidSum(double offset, double rate, std::vector<Term> terms)
      : offset_(offset), rate_(rate), terms_(std::move(terms)) {}
  CurveDerivatives evaluate(double t) const override;

 private:
  double offset_ = 0.0;
  double rate_ = 0.0;
  std::vector<Term> terms_;
};

}  // namespace lvi::sim
