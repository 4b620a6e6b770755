// Reference preintegration kernels for tests/imu/test_imu_preintegration_kernel.cpp and
// benchmarks/imu/bench_imu.cpp (test code, not library code):
//  - DenseReferencePreintegration: the textbook step in Forster's right-perturbation form with the
//    full 15×15 error state [δφ, δv, δp, δb_g, δb_a], Σ' = F Σ Fᵀ + G Q Gᵀ with dense F, G
//    (Forster Eq. 62–63 plus the bias random walk; docs/imu.md "Covariance").
//  - PreviousPreintegrationKernel: PreintegratedImu::step as it was before the block-sparse
//    rewrite (i-frame rotation error, dense 9×9 "half" H with Σ = H + Hᵀ), kept to measure the
//    speed-up in one binary and to check that the rewrite gives the same numbers.
// Both take one interval with a measurement held constant (the caller averages for midpoint).
#pragma once

#include <Eigen/Core>

#include "lvi/core/so3.hpp"
#include "lvi/imu/imu_params.hpp"
#include "lvi/imu/preintegration.hpp"

namespace lvi::imu::test {

class DenseReferencePreintegration {
 public:
  using Matrix3 = Eigen::Matrix3d;
  using Matrix9 = Eigen::Matrix<double, 9, 9>;
  using Matrix15 = Eigen::Matrix<double, 15, 15>;
  using Matrix96 = Eigen::Matrix<double, 9, 6>;

  DenseReferencePreintegration(const ImuParams& p, const ImuBias& b, PreintegrationCovariance mode)
      : p_(p), b_(b), mode_(mode) {}

  void step(const Eigen::Vector3d& acc_imu, const Eigen::Vector3d& gyro_imu, double dt) {
    const bool midpoint = p_.scheme == ImuIntegrationScheme::kMidpoint;
    const Eigen::Vector3d w = gyro_imu - b_.gyro;
    const Eigen::Vector3d a = acc_imu - b_.acc;
    const Eigen::Vector3d theta = w * dt;
    const Matrix3 Rk = dR_.matrix();
    const SO3d E = SO3d::exp(theta);
    const Matrix3 Jr = SO3d::rightJacobian(theta);
    const Matrix3 Eh = SO3d::exp(0.5 * theta).matrix();
    const Matrix3 Rm = midpoint ? Matrix3(Rk * Eh) : Rk;
    // Transition (rows δφ, δv, δp; right perturbation of ΔR).
    Matrix9 A = Matrix9::Identity();
    A.block<3, 3>(0, 0) = E.matrix().transpose();
    // ∂Δv_{k+1}/∂δφ_k = −ΔR_k (Exp(sθ) a)^ Δt (s = ½ midpoint, 0 Euler).
    const Matrix3 Av = -Rk * SO3d::hat(midpoint ? Eigen::Vector3d(Eh * a) : a) * dt;
    A.block<3, 3>(3, 0) = Av;
    A.block<3, 3>(6, 0) = 0.5 * dt * Av;
    A.block<3, 3>(6, 3) = dt * Matrix3::Identity();
    // Input Jacobian of [gyro, acc] (and of the bias error, which enters the same way).
    Eigen::Matrix<double, 9, 6> B = Eigen::Matrix<double, 9, 6>::Zero();
    B.block<3, 3>(0, 0) = Jr * dt;
    const Matrix3 bv = midpoint ? Matrix3(-0.5 * dt * dt * Rm * SO3d::hat(a) *
                                          SO3d::rightJacobian(0.5 * theta))
                                : Matrix3::Zero();
    B.block<3, 3>(3, 0) = bv;
    B.block<3, 3>(6, 0) = 0.5 * dt * bv;
    B.block<3, 3>(3, 3) = Rm * dt;
    B.block<3, 3>(6, 3) = 0.5 * dt * dt * Rm;
    // Covariance of x = [e (9), Δb (6)].
    Matrix15 F = Matrix15::Identity();
    F.topLeftCorner<9, 9>() = A;
    Matrix15 G = Matrix15::Zero();
    G.bottomRightCorner<6, 6>().setIdentity();
    Eigen::Matrix<double, 15, 1> q = Eigen::Matrix<double, 15, 1>::Zero();
    q.segment<3>(0).setConstant(p_.gyro_noise_density * p_.gyro_noise_density / dt);
    q.segment<3>(3).setConstant(p_.acc_noise_density * p_.acc_noise_density / dt);
    if (mode_ == PreintegrationCovariance::k15x15) {
      F.topRightCorner<9, 6>() = B;
      q.segment<3>(9).setConstant(p_.gyro_bias_random_walk * p_.gyro_bias_random_walk * dt);
      q.segment<3>(12).setConstant(p_.acc_bias_random_walk * p_.acc_bias_random_walk * dt);
    }
    // Gyro/acc noise enters e through B; the bias walk enters Δb with identity.
    Matrix15 Gn = Matrix15::Zero();
    Gn.topLeftCorner<9, 6>() = B;
    Gn.bottomRightCorner<6, 6>().setIdentity();
    Matrix15 S = F * S_ * F.transpose() + Gn * q.asDiagonal() * Gn.transpose();
    S.block<3, 3>(6, 6).diagonal().array() +=
        p_.integration_noise_density * p_.integration_noise_density * dt;
    S_ = S;
    // Bias Jacobians J' = A J − B.
    J_ = A * J_ - B;
    // Mean.
    const Eigen::Vector3d dv = Rm * a * dt;
    dp_ += dv_ * dt + 0.5 * dt * dv;
    dv_ += dv;
    dR_ = dR_ * E;
    t_ += dt;
  }

  const SO3d& deltaR() const { return dR_; }
  const Eigen::Vector3d& deltaV() const { return dv_; }
  const Eigen::Vector3d& deltaP() const { return dp_; }
  // Rows [δφ, δv, δp], columns [δb_g, δb_a] (the layout of PreintegratedImu::biasJacobian()).
  const Matrix96& biasJacobian() const { return J_; }
  Matrix9 covariance() const { return S_.topLeftCorner<9, 9>(); }
  Matrix15 covariance15() const {
    Matrix15 S = S_;
    if (mode_ == PreintegrationCovariance::k9x9) {  // the bias walk over deltaT, no cross terms
      S.block<3, 3>(9, 9).diagonal().setConstant(p_.gyro_bias_random_walk *
                                                 p_.gyro_bias_random_walk * t_);
      S.block<3, 3>(12, 12).diagonal().setConstant(p_.acc_bias_random_walk *
                                                   p_.acc_bias_random_walk * t_);
    }
    return S;
  }

 private:
  ImuParams p_;
  ImuBias b_;
  PreintegrationCovariance mode_;
  SO3d dR_;
  Eigen::Vector3d dv_ = Eigen::Vector3d::Zero(), dp_ = Eigen::Vector3d::Zero();
  double t_ = 0.0;
  Matrix96 J_ = Matrix96::Zero();
  Matrix15 S_ = Matrix15::Zero();
};

class PreviousPreintegrationKernel {
 public:
  using Matrix3 = Eigen::Matrix3d;
  using Matrix9 = Eigen::Matrix<double, 9, 9>;
  using Matrix96 = Eigen::Matrix<double, 9, 6>;

  PreviousPreintegrationKernel(const ImuParams& p, const ImuBias& b, PreintegrationCovariance mode)
      : params_(p), bias_lin_(b), mode_(mode) {}

  void reset() { *this = PreviousPreintegrationKernel(params_, bias_lin_, mode_); }

  void step(const Eigen::Vector3d& acc_imu, const Eigen::Vector3d& gyro_imu, double dt) {
    using Vector3 = Eigen::Vector3d;
    const Vector3 w = gyro_imu - bias_lin_.gyro;
    const Vector3 a = acc_imu - bias_lin_.acc;
    const Vector3 theta = w * dt;
    const bool midpoint = params_.scheme == ImuIntegrationScheme::kMidpoint;
    const Matrix3 R_k = delta_R_.matrix();
    SO3d E;
    Matrix3 R_m;
    Matrix3 b10;
    if (midpoint) {
      Matrix3 Jr_half;
      const SO3d E_half = SO3d::exp(0.5 * theta, &Jr_half);
      E = E_half * E_half;
      R_m.noalias() = R_k * E_half.matrix();
      b10.noalias() = (-0.5 * dt * dt) * (R_m * SO3d::hat(a)) * Jr_half;
    } else {
      E = SO3d::exp(theta);
      R_m = R_k;
      b10.setZero();
    }
    const SO3d R_next = delta_R_ * E;
    const Vector3 dv = R_m * (a * dt);
    const Matrix3 U = SO3d::hat(dv);
    Matrix3 g0;
    g0.noalias() = R_k * (SO3d::leftJacobian(theta) * dt);
    const Matrix3 b11 = R_m * dt;
    const double hdt = 0.5 * dt;
    const double t_k = delta_t_;
    double s_g = params_.gyro_noise_density * params_.gyro_noise_density / dt;
    double s_a = params_.acc_noise_density * params_.acc_noise_density / dt;
    applyTransition(U, dt, H_);
    applyTransitionRight(U, dt, H_);
    if (mode_ == PreintegrationCovariance::k15x15) {
      const double qg = params_.gyro_bias_random_walk * params_.gyro_bias_random_walk * t_k;
      const double qa = params_.acc_bias_random_walk * params_.acc_bias_random_walk * t_k;
      s_g += qg;
      s_a += qa;
      applyTransition(U, dt, C_);
      const auto D_g = C_.leftCols<3>();
      const auto D_a = C_.rightCols<3>();
      H_.leftCols<3>().noalias() += D_g * g0.transpose();
      Eigen::Matrix<double, 9, 3> X1;
      X1.noalias() = D_g * b10.transpose();
      X1.noalias() += D_a * b11.transpose();
      H_.middleCols<3>(3) += X1;
      H_.rightCols<3>() += hdt * X1;
      C_.block<3, 3>(0, 0) += qg * g0;
      C_.block<3, 3>(3, 0) += qg * b10;
      C_.block<3, 3>(6, 0) += (qg * hdt) * b10;
      C_.block<3, 3>(3, 3) += qa * b11;
      C_.block<3, 3>(6, 3) += (qa * hdt) * b11;
    }
    {
      H_.block<3, 3>(0, 0).noalias() += (0.5 * s_g) * g0 * g0.transpose();
      if (midpoint) {
        const Matrix3 g0b = s_g * g0 * b10.transpose();
        const Matrix3 bb = s_g * b10 * b10.transpose();
        H_.block<3, 3>(0, 3) += g0b;
        H_.block<3, 3>(0, 6) += hdt * g0b;
        H_.block<3, 3>(3, 3) += 0.5 * bb;
        H_.block<3, 3>(3, 6) += hdt * bb;
        H_.block<3, 3>(6, 6) += (0.5 * hdt * hdt) * bb;
      }
      const double dt2 = dt * dt;
      const double s_int = params_.integration_noise_density * params_.integration_noise_density * dt;
      H_.block<3, 3>(3, 3).diagonal().array() += 0.5 * s_a * dt2;
      H_.block<3, 3>(3, 6).diagonal().array() += s_a * dt2 * hdt;
      H_.block<3, 3>(6, 6).diagonal().array() += 0.5 * (s_a * dt2 * hdt * hdt + s_int);
    }
    const Matrix3 UJ = U * J_phi_bg_i_;
    J_p_bg_ += dt * J_v_bg_ - hdt * UJ - hdt * b10;
    J_v_bg_ -= UJ + b10;
    J_p_ba_ += dt * J_v_ba_ - hdt * b11;
    J_v_ba_ -= b11;
    J_phi_bg_i_ -= g0;
    delta_p_ += delta_v_ * dt + hdt * dv;
    delta_v_ += dv;
    delta_R_ = R_next;
    delta_t_ += dt;
  }

  const SO3d& deltaR() const { return delta_R_; }
  const Eigen::Vector3d& deltaV() const { return delta_v_; }
  const Eigen::Vector3d& deltaP() const { return delta_p_; }
  Matrix96 biasJacobian() const {
    Matrix96 J;
    J << delta_R_.matrix().transpose() * J_phi_bg_i_, Matrix3::Zero(), J_v_bg_, J_v_ba_, J_p_bg_,
        J_p_ba_;
    return J;
  }
  Matrix9 covariance() const {
    const Matrix3 Rt = delta_R_.matrix().transpose();
    Matrix9 P = H_ + H_.transpose();
    P.topRows<3>() = Rt * P.topRows<3>().eval();
    P.leftCols<3>() = P.leftCols<3>().eval() * Rt.transpose();
    return 0.5 * (P + P.transpose());
  }
  Matrix96 crossCovariance() const {  // rows [δφ, δv, δp] (right form), columns [Δb_g, Δb_a]
    Matrix96 C = C_;
    C.topRows<3>() = delta_R_.matrix().transpose() * C.topRows<3>().eval();
    return C;
  }

 private:
  template <typename Derived>
  static void applyTransition(const Matrix3& U, double dt, Eigen::MatrixBase<Derived>& X) {
    constexpr int N = Derived::ColsAtCompileTime;
    const Eigen::Matrix<double, 3, N> UX0 = U * X.template topRows<3>();
    X.template bottomRows<3>() += dt * X.template middleRows<3>(3) - (0.5 * dt) * UX0;
    X.template middleRows<3>(3) -= UX0;
  }
  template <typename Derived>
  static void applyTransitionRight(const Matrix3& U, double dt, Eigen::MatrixBase<Derived>& X) {
    constexpr int N = Derived::RowsAtCompileTime;
    const Eigen::Matrix<double, N, 3> X0U = X.template leftCols<3>() * U;
    X.template rightCols<3>() += dt * X.template middleCols<3>(3) + (0.5 * dt) * X0U;
    X.template middleCols<3>(3) += X0U;
  }

  ImuParams params_;
  ImuBias bias_lin_;
  PreintegrationCovariance mode_;
  SO3d delta_R_;
  Eigen::Vector3d delta_v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d delta_p_ = Eigen::Vector3d::Zero();
  double delta_t_ = 0.0;
  Matrix3 J_phi_bg_i_ = Matrix3::Zero();
  Matrix3 J_v_bg_ = Matrix3::Zero();
  Matrix3 J_v_ba_ = Matrix3::Zero();
  Matrix3 J_p_bg_ = Matrix3::Zero();
  Matrix3 J_p_ba_ = Matrix3::Zero();
  Matrix9 H_ = Matrix9::Zero();
  Matrix96 C_ = Matrix96::Zero();
};

}  // namespace lvi::imu::test
