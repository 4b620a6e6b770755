// IteratedKalmanFilter: equals the textbook Kalman filter on a linear-Gaussian problem (both
// gain forms), converges to the Gauss–Newton MAP solution on a nonlinear SO(3) × R³ problem,
// transports the covariance correctly in the manifold reset, and rejects bad input.
#include <random>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "lvi/filter/iterated_kalman_filter.hpp"
#include "lvi_test/numeric_diff.hpp"
#include "test_states.hpp"

namespace {

using lvi::GainForm;
using lvi::IteratedKalmanFilter;
using lvi::IteratedKalmanFilterConfig;
using lvi::test::RotPosState;
using lvi::test::VectorState;

constexpr int kDim = 5;
using VState = VectorState<kDim>;
using MatN = Eigen::Matrix<double, kDim, kDim>;
using VecN = Eigen::Matrix<double, kDim, 1>;

MatN randomSpd(std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  MatN A;
  for (int i = 0; i < kDim; ++i)
    for (int j = 0; j < kDim; ++j) A(i, j) = n(rng);
  return A * A.transpose() + 0.5 * MatN::Identity();
}

// z = H x + noise; residual r = H x − z.
struct LinearModel {
  Eigen::MatrixXd H;
  Eigen::VectorXd z;
  Eigen::VectorXd var;
  lvi::Status linearize(const VState& s, lvi::DenseMeasurement<kDim>& out) const {
    out.resize(H.rows());
    out.H() = H;
    out.r() = H * s.x - z;
    out.variance() = var;
    return lvi::Status::Ok();
  }
};

// x_{k+1} = F x_k + G w, w ~ N(0, Q).
struct LinearProcess {
  static constexpr int kNoiseDim = 2;
  MatN F;
  Eigen::Matrix<double, kDim, 2> G;
  Eigen::Matrix2d Q;
  lvi::Status propagate(const VState& x, double /*dt*/,
                        lvi::ProcessLinearisation<VState, 2>* out) const {
    out->x_next.x = F * x.x;
    out->F_x = F;
    out->F_w = G;
    out->Q = Q;
    return lvi::Status::Ok();
  }
};

LinearModel randomLinearModel(std::mt19937& rng, int m) {
  std::normal_distribution<double> n(0.0, 1.0);
  LinearModel model;
  model.H = Eigen::MatrixXd::NullaryExpr(m, kDim, [&] { return n(rng); });
  model.z = Eigen::VectorXd::NullaryExpr(m, [&] { return n(rng); });
  model.var = Eigen::VectorXd::NullaryExpr(m, [&] { return 0.1 + std::abs(n(rng)); });
  return model;
}

class LinearToy : public ::testing::TestWithParam<std::tuple<GainForm, int>> {};

TEST_P(LinearToy, EqualsTextbookKalmanFilter) {
  const auto [form, m] = GetParam();
  std::mt19937 rng(42 + m);
  std::normal_distribution<double> n(0.0, 1.0);
  VState x0;
  x0.x = VecN::NullaryExpr([&] { return n(rng); });
  const MatN P0 = randomSpd(rng);
  IteratedKalmanFilterConfig cfg;
  cfg.gain_form = form;
  auto filter = IteratedKalmanFilter<VState>::create(x0, P0, cfg);
  ASSERT_TRUE(filter.ok()) << filter.status();

  // Predict.
  LinearProcess proc;
  proc.F = MatN::Identity() + 0.1 * MatN::NullaryExpr([&] { return n(rng); });
  proc.G = Eigen::Matrix<double, kDim, 2>::NullaryExpr([&] { return n(rng); });
  proc.Q = Eigen::Vector2d(0.3, 0.7).asDiagonal();
  ASSERT_TRUE(filter->predict(proc, 0.1).ok());
  const VecN x_pred = proc.F * x0.x;
  const MatN P_pred = proc.F * P0 * proc.F.transpose() + proc.G * proc.Q * proc.G.transpose();
  EXPECT_LT((filter->state().x - x_pred).norm(), 1e-12);
  EXPECT_LT((filter->covariance() - P_pred).norm(), 1e-12);

  // Update: textbook K = P Hᵀ (H P Hᵀ + R)⁻¹ with explicit inverses.
  const LinearModel model = randomLinearModel(rng, m);
  auto report = filter->update(model);
  ASSERT_TRUE(report.ok()) << report.status();
  const Eigen::MatrixXd R = model.var.asDiagonal();
  const Eigen::MatrixXd K =
      P_pred * model.H.transpose() * (model.H * P_pred * model.H.transpose() + R).inverse();
  const VecN x_kf = x_pred + K * (model.z - model.H * x_pred);
  const MatN P_kf = (MatN::Identity() - K * model.H) * P_pred;
  EXPECT_LT((filter->state().x - x_kf).norm(), 1e-9);
  EXPECT_LT((filter->covariance() - P_kf).norm(), 1e-9);
  EXPECT_TRUE(report->converged);
  EXPECT_EQ(report->iterations, 2);  // one step, then a zero step confirms convergence
  EXPECT_EQ(report->num_residuals, m);
  const GainForm expected_form =
      form == GainForm::kAuto ? (m > kDim ? GainForm::kInformation : GainForm::kCovariance) : form;
  EXPECT_EQ(report->form, expected_form);
  // The posterior information is the inverse of the posterior covariance.
  EXPECT_LT((report->information * filter->covariance() - MatN::Identity()).norm(), 1e-8);
}

INSTANTIATE_TEST_SUITE_P(BothForms, LinearToy,
                         ::testing::Combine(::testing::Values(GainForm::kAuto,
                                                              GainForm::kCovariance,
                                                              GainForm::kInformation),
                                            ::testing::Values(2, 40)));

// ---- Nonlinear: body-frame observations of known world landmarks, y_i = Rᵀ(l_i − p) + n.
struct LandmarkModel {
  std::vector<Eigen::Vector3d> landmarks;
  std::vector<Eigen::Vector3d> observations;
  double sigma = 0.05;
  int calls = 0;

  Eigen::Vector3d residual(const RotPosState& s, std::size_t i) const {
    return s.q.conjugate() * (landmarks[i] - s.p) - observations[i];
  }
  lvi::Status linearize(const RotPosState& s, lvi::DenseMeasurement<6>& out) {
    ++calls;
    out.resize(3 * static_cast<Eigen::Index>(landmarks.size()));
    const Eigen::Matrix3d Rt = s.q.conjugate().toRotationMatrix();
    for (std::size_t i = 0; i < landmarks.size(); ++i) {
      const Eigen::Index row = 3 * static_cast<Eigen::Index>(i);
      const Eigen::Vector3d b = Rt * (landmarks[i] - s.p);
      out.r().segment<3>(row) = b - observations[i];
      // (R Exp(δθ))ᵀ(l − p) ≈ b + b^ δθ; ∂/∂p = −Rᵀ.
      out.H().block<3, 3>(row, 0) = lvi::test::hat(b);
      out.H().block<3, 3>(row, 3) = -Rt;
      out.variance().segment<3>(row).setConstant(sigma * sigma);
    }
    return lvi::Status::Ok();
  }
};

// Same residuals, delivered as normal equations.
struct LandmarkNormalModel {
  LandmarkModel* dense;
  lvi::Status accumulate(const RotPosState& s, lvi::NormalEquations<6>& out) {
    lvi::DenseMeasurement<6> d;
    LVI_RETURN_IF_ERROR(dense->linearize(s, d));
    for (Eigen::Index i = 0; i < d.rows(); i += 3) {
      const Eigen::Matrix3d W = Eigen::Matrix3d::Identity() / d.variance()(i);
      out.add(d.H().middleRows<3>(i), d.r().segment<3>(i), W);
    }
    return lvi::Status::Ok();
  }
};

struct NonlinearProblem {
  RotPosState truth, prior;
  Eigen::Matrix<double, 6, 6> P0;
  LandmarkModel model;
};

NonlinearProblem makeNonlinear(int num_landmarks, double prior_rot_error, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  NonlinearProblem pb;
  pb.truth.q = lvi::test::expSO3(Eigen::Vector3d(0.3, -1.2, 2.0));
  pb.truth.p = Eigen::Vector3d(1.0, -2.0, 0.5);
  Eigen::Matrix<double, 6, 1> err;
  err << prior_rot_error * Eigen::Vector3d(0.6, -0.5, 0.62), 0.4, -0.3, 0.2;
  pb.prior = pb.truth.plus(err);
  pb.P0 = Eigen::Matrix<double, 6, 6>::Identity();
  pb.P0.topLeftCorner<3, 3>() *= 0.5 * 0.5;
  for (int i = 0; i < num_landmarks; ++i) {
    const Eigen::Vector3d l = lvi::test::draw3(n, rng).cwiseProduct(Eigen::Vector3d(5, 5, 2));
    pb.model.landmarks.push_back(l);
    pb.model.observations.push_back(pb.truth.q.conjugate() * (l - pb.truth.p) +
                                    pb.model.sigma * lvi::test::draw3(n, rng));
  }
  return pb;
}

// Independent reference: Gauss–Newton on the MAP cost
//   ‖L⁻¹ (x ⊟ x̄)‖² + Σ ‖r_i(x)‖²/σ²   (P̄ = L Lᵀ),
// with a Jacobian from central numeric differences of the stacked, whitened residual.
RotPosState gaussNewtonMap(const NonlinearProblem& pb) {
  const Eigen::Matrix<double, 6, 6> Linv =
      Eigen::Matrix<double, 6, 6>(pb.P0.llt().matrixL()).inverse();
  const auto stacked = [&](const RotPosState& x) {
    Eigen::VectorXd e(6 + 3 * pb.model.landmarks.size());
    e.head<6>() = Linv * x.minus(pb.prior);
    for (std::size_t i = 0; i < pb.model.landmarks.size(); ++i)
      e.segment<3>(6 + 3 * i) = pb.model.residual(x, i) / pb.model.sigma;
    return e;
  };
  RotPosState x = pb.prior;
  for (int it = 0; it < 50; ++it) {
    const Eigen::VectorXd e = stacked(x);
    Eigen::MatrixXd Jn(e.size(), 6);
    const double h = 1e-6;
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> d = Eigen::Matrix<double, 6, 1>::Zero();
      d(k) = h;
      Jn.col(k) = (stacked(x.plus(d)) - stacked(x.plus(-d))) / (2 * h);
    }
    const Eigen::Matrix<double, 6, 1> step = -(Jn.transpose() * Jn).ldlt().solve(Jn.transpose() * e);
    x = x.plus(step);
    if (step.norm() < 1e-12) break;
  }
  return x;
}

class NonlinearToy : public ::testing::TestWithParam<GainForm> {};

TEST_P(NonlinearToy, IterationsConvergeToGaussNewtonMap) {
  // 4 landmarks (12 residuals > 6 DoF) with a large initial rotation error (~0.9 rad).
  NonlinearProblem pb = makeNonlinear(4, 1.0, 7);
  IteratedKalmanFilterConfig cfg;
  cfg.gain_form = GetParam();
  cfg.max_iterations = 30;
  cfg.convergence_eps = 1e-10;
  IteratedKalmanFilter<RotPosState> filter(pb.prior, pb.P0, cfg);
  auto report = filter.update(pb.model);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_TRUE(report->converged);
  EXPECT_GT(report->iterations, 2);  // nonlinear: needs several relinearisations
  EXPECT_LT(report->chi2_final, report->chi2_initial);
  const RotPosState map = gaussNewtonMap(pb);
  EXPECT_LT(filter.state().minus(map).norm(), 1e-7);
  // And the MAP is close to the truth (the data are informative).
  EXPECT_LT(filter.state().minus(pb.truth).norm(), 0.1);
}

INSTANTIATE_TEST_SUITE_P(BothForms, NonlinearToy,
                         ::testing::Values(GainForm::kCovariance, GainForm::kInformation));

TEST(IteratedKalmanFilter, NormalEquationModelEqualsDenseModel) {
  NonlinearProblem pb = makeNonlinear(30, 0.5, 11);
  IteratedKalmanFilterConfig cfg;
  cfg.max_iterations = 10;
  IteratedKalmanFilter<RotPosState> dense(pb.prior, pb.P0, cfg), normal(pb.prior, pb.P0, cfg);
  auto r1 = dense.update(pb.model);
  LandmarkNormalModel nm{&pb.model};
  auto r2 = normal.update(nm);
  ASSERT_TRUE(r1.ok() && r2.ok());
  EXPECT_EQ(r1->iterations, r2->iterations);
  EXPECT_EQ(r2->num_residuals, 90);
  EXPECT_LT(dense.state().minus(normal.state()).norm(), 1e-12);
  EXPECT_LT((dense.covariance() - normal.covariance()).norm(), 1e-12);
}

TEST(IteratedKalmanFilter, CovarianceResetIsTransportedByJPlusDelta) {
  // One iteration from the prior: there J_minus = I, so the posterior in the prior's tangent is
  // the textbook one, N(δ, (I − KH)P̄); the filter must report J(δ) (I − KH)P̄ J(δ)ᵀ at x̄ ⊞ δ.
  NonlinearProblem pb = makeNonlinear(3, 1.2, 3);
  IteratedKalmanFilterConfig cfg;
  cfg.max_iterations = 1;
  cfg.gain_form = GainForm::kCovariance;
  IteratedKalmanFilter<RotPosState> filter(pb.prior, pb.P0, cfg);
  lvi::DenseMeasurement<6> d;
  ASSERT_TRUE(pb.model.linearize(pb.prior, d).ok());
  const Eigen::MatrixXd H = d.H();
  const Eigen::MatrixXd R = d.variance().asDiagonal();
  const Eigen::MatrixXd K = pb.P0 * H.transpose() * (H * pb.P0 * H.transpose() + R).inverse();
  const Eigen::Matrix<double, 6, 1> delta = -K * d.r();
  const Eigen::Matrix<double, 6, 6> P_tangent =
      (Eigen::Matrix<double, 6, 6>::Identity() - K * H) * pb.P0;
  const Eigen::Matrix<double, 6, 6> J = pb.prior.J_plus_delta(delta);
  // The state's J_plus_delta agrees with central differences of (x ⊞ (δ+ε)) ⊟ (x ⊞ δ).
  for (int k = 0; k < 6; ++k) {
    Eigen::Matrix<double, 6, 1> e = Eigen::Matrix<double, 6, 1>::Zero();
    e(k) = 1e-6;
    const RotPosState base = pb.prior.plus(delta);
    const Eigen::Matrix<double, 6, 1> col =
        (pb.prior.plus(delta + e).minus(base) - pb.prior.plus(delta - e).minus(base)) / 2e-6;
    EXPECT_LT((col - J.col(k)).norm(), 1e-7);
  }
  auto report = filter.update(pb.model);
  ASSERT_TRUE(report.ok());
  EXPECT_EQ(report->iterations, 1);
  EXPECT_LT(filter.state().minus(pb.prior.plus(delta)).norm(), 1e-10);
  const Eigen::Matrix<double, 6, 6> expected = J * P_tangent * J.transpose();
  EXPECT_LT((filter.covariance() - expected).norm(), 1e-10);
  // The reset matters here (the rotation step is large): without it the covariance differs.
  EXPECT_GT((P_tangent - expected).norm(), 1e-4);
}

struct NanModel {
  lvi::Status linearize(const RotPosState&, lvi::DenseMeasurement<6>& out) const {
    out.resize(3);
    out.H().setIdentity();
    out.r().setConstant(std::numeric_limits<double>::quiet_NaN());
    out.variance().setOnes();
    return lvi::Status::Ok();
  }
};
struct EmptyModel {
  lvi::Status linearize(const RotPosState&, lvi::DenseMeasurement<6>& out) const {
    out.resize(0);
    return lvi::Status::Ok();
  }
};
struct FailingProcess {
  static constexpr int kNoiseDim = 1;
  lvi::Status propagate(const RotPosState&, double,
                        lvi::ProcessLinearisation<RotPosState, 1>*) const {
    return lvi::Status::InvalidArgument("no IMU data");
  }
};

TEST(IteratedKalmanFilter, BadInputLeavesTheFilterValid) {
  const NonlinearProblem pb = makeNonlinear(3, 0.1, 5);
  IteratedKalmanFilter<RotPosState> filter(pb.prior, pb.P0);
  NanModel nan_model;
  auto r1 = filter.update(nan_model);
  EXPECT_FALSE(r1.ok());
  EXPECT_EQ(r1.status().code(), lvi::StatusCode::kNumericalError);
  EmptyModel empty;
  auto r2 = filter.update(empty);
  EXPECT_EQ(r2.status().code(), lvi::StatusCode::kInvalidArgument);
  EXPECT_EQ(filter.predict(FailingProcess{}, 0.1).code(), lvi::StatusCode::kInvalidArgument);
  EXPECT_EQ(filter.predict(FailingProcess{}, -1.0).code(), lvi::StatusCode::kInvalidArgument);
  EXPECT_LT(filter.state().minus(pb.prior).norm(), 1e-15);
  EXPECT_EQ(filter.covariance(), pb.P0);

  // Not positive definite / bad config.
  Eigen::Matrix<double, 6, 6> bad = pb.P0;
  bad(0, 0) = -1.0;
  EXPECT_FALSE(IteratedKalmanFilter<RotPosState>::create(pb.prior, bad).ok());
  IteratedKalmanFilterConfig cfg;
  cfg.max_iterations = 0;
  EXPECT_FALSE(IteratedKalmanFilter<RotPosState>::create(pb.prior, pb.P0, cfg).ok());
  EXPECT_FALSE(filter.reset(pb.prior, bad).ok());
}

}  // namespace
