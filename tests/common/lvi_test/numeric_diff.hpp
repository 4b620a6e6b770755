// Numeric differentiation on manifolds, for checking analytic Jacobians in tests.
//
// The Jacobian of y = f(x) with respect to right perturbations (docs/conventions.md):
//   J_y_x(:, i) = ( (f(x ⊞ h eᵢ) ⊟ f(x)) − (f(x ⊞ −h eᵢ) ⊟ f(x)) ) / 2h     (central differences)
// where ⊞/⊟ are, for a type M:
//   - Eigen column vectors (ℝⁿ): x + d and y − x;
//   - any class with `kDoF`, `plus(d)` and `minus(x)` members (SO3, SE3, S2, ManifoldState): those.
// Inputs and outputs can be any mix of these, e.g. `numericJacobian([&](const SO3d& R) { return
// R * p; }, R)` gives the 3x3 J_out_R. The error is O(h²) + O(eps/h): h = 1e-6 for double gives
// about 1e-9 on well-scaled functions.
//
// Usage:
//   const Eigen::Matrix3d J_num = lvi::test::numericJacobian(
//       [&](const lvi::SO3d& R) { return R.compose(S); }, R);
//   LVI_EXPECT_MATRIX_NEAR(J_analytic, J_num, 1e-6);
#pragma once

#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <type_traits>
#include <utility>

#include <Eigen/Core>
#include <gtest/gtest.h>

namespace lvi::test {

namespace detail {

template <typename T>
struct IsEigenVector : std::false_type {};
template <typename S, int N, int Opt, int MaxR, int MaxC>
struct IsEigenVector<Eigen::Matrix<S, N, 1, Opt, MaxR, MaxC>> : std::true_type {};

}  // namespace detail

// The minimal manifold interface that numericJacobian() uses.
template <typename M, typename Enable = void>
struct NumericManifold {
  using Scalar = typename M::Scalar;
  static constexpr int kDoF = M::kDoF;
  using Tangent = Eigen::Matrix<Scalar, kDoF, 1>;
  static M plus(const M& x, const Tangent& d) { return x.plus(d); }
  static Tangent minus(const M& y, const M& x) { return y.minus(x); }
};

template <typename M>
struct NumericManifold<M, std::enable_if_t<detail::IsEigenVector<M>::value>> {
  using Scalar = typename M::Scalar;
  static constexpr int kDoF = M::RowsAtCompileTime;
  using Tangent = Eigen::Matrix<Scalar, kDoF, 1>;
  static M plus(const M& x, const Tangent& d) { return x + d; }
  static Tangent minus(const M& y, const M& x) { return y - x; }
};

// The default step: 1e-6 for double, 1e-3 for float.
template <typename Scalar>
constexpr double defaultStep() {
  return std::is_same_v<Scalar, float> ? 1e-3 : 1e-6;
}

// J_f_x by central differences with right perturbations of x and of f(x).
template <typename F, typename In>
auto numericJacobian(F&& f, const In& x, double h = -1.0) {
  using InM = NumericManifold<In>;
  using Out = std::decay_t<decltype(f(x))>;
  using OutM = NumericManifold<Out>;
  using Scalar = typename InM::Scalar;
  if (h <= 0.0) h = defaultStep<Scalar>();
  Eigen::Matrix<Scalar, OutM::kDoF, InM::kDoF> J;
  const Out y0 = f(x);
  for (int i = 0; i < InM::kDoF; ++i) {
    typename InM::Tangent d = InM::Tangent::Zero();
    d[i] = Scalar(h);
    const Out yp = f(InM::plus(x, d));
    const Out ym = f(InM::plus(x, -d));
    J.col(i) = (OutM::minus(yp, y0) - OutM::minus(ym, y0)) / Scalar(2.0 * h);
  }
  return J;
}

// ---- Random sampling ------------------------------------------------------------------------

// Three draws of `dist` as a vector, in a fixed order: z, then y, then x. The order in which the
// arguments of `Vector3d(d(rng), d(rng), d(rng))` are evaluated is unspecified in C++ (gcc goes
// right to left, clang left to right), so that expression gives each compiler other data for the
// same seed. z-y-x is gcc's order, which the tests' bounds were written against.
template <typename Dist, typename Rng>
Eigen::Vector3d draw3(Dist& dist, Rng& rng) {
  const double z = dist(rng);
  const double y = dist(rng);
  const double x = dist(rng);
  return Eigen::Vector3d(x, y, z);
}

// A vector with entries uniform in [-scale, scale].
template <int N, typename Scalar = double, typename Rng>
Eigen::Matrix<Scalar, N, 1> randomVector(Rng& rng, double scale = 1.0) {
  std::uniform_real_distribution<double> u(-scale, scale);
  Eigen::Matrix<Scalar, N, 1> v;
  for (int i = 0; i < N; ++i) v[i] = Scalar(u(rng));
  return v;
}

// A uniformly distributed unit vector (direction).
template <typename Scalar = double, typename Rng>
Eigen::Matrix<Scalar, 3, 1> randomUnitVector(Rng& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Vector3d v;
  do {
    v = draw3(n, rng);
  } while (v.norm() < 1e-6);
  return v.normalized().template cast<Scalar>();
}

// A rotation vector of exactly the given angle (radians) about a random axis.
template <typename Scalar = double, typename Rng>
Eigen::Matrix<Scalar, 3, 1> randomRotationVector(Rng& rng, double angle) {
  return (randomUnitVector<double>(rng) * angle).template cast<Scalar>();
}

// An angle uniform in [0, max_angle] about a random axis.
template <typename Scalar = double, typename Rng>
Eigen::Matrix<Scalar, 3, 1> randomRotationVectorUpTo(Rng& rng, double max_angle) {
  std::uniform_real_distribution<double> u(0.0, max_angle);
  return randomRotationVector<Scalar>(rng, u(rng));
}

// ---- Assertions ------------------------------------------------------------------------------

// Max-abs difference check that prints both matrices on failure.
template <typename A, typename B>
::testing::AssertionResult matricesNear(const char* a_expr, const char* b_expr, const char*,
                                        const Eigen::MatrixBase<A>& a,
                                        const Eigen::MatrixBase<B>& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) {
    return ::testing::AssertionFailure() << a_expr << " is " << a.rows() << "x" << a.cols()
                                         << " but " << b_expr << " is " << b.rows() << "x"
                                         << b.cols();
  }
  const Eigen::MatrixXd da = a.template cast<double>();
  const Eigen::MatrixXd db = b.template cast<double>();
  const double err = (da - db).cwiseAbs().maxCoeff();
  if (std::isfinite(err) && err <= tol) return ::testing::AssertionSuccess();
  std::ostringstream os;
  os << "max |" << a_expr << " - " << b_expr << "| = " << err << " > " << tol << "\n"
     << a_expr << " =\n" << da << "\n" << b_expr << " =\n" << db;
  return ::testing::AssertionFailure() << os.str();
}

}  // namespace lvi::test

// EXPECT / ASSERT that two Eigen matrices (any scalar castable to double) agree to `tol` in every
// coefficient (and are finite).
#define LVI_EXPECT_MATRIX_NEAR(a, b, tol) EXPECT_PRED_FORMAT3(::lvi::test::matricesNear, a, b, tol)
#define LVI_ASSERT_MATRIX_NEAR(a, b, tol) ASSERT_PRED_FORMAT3(::lvi::test::matricesNear, a, b, tol)
