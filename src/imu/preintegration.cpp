#include "lvi/imu/preintegration.hpp"

#include <cmath>
#include <string>

#include "lvi/core/assert.hpp"
#include "lvi/core/detail/lie_coefficients.hpp"

namespace lvi::imu {

namespace {

using Matrix3 = Eigen::Matrix3d;
using Vector3 = Eigen::Vector3d;

std::string fmt(double x) { return std::to_string(x); }

// M·v^ (v^ the cross-product matrix): 18 multiplications instead of 27.
inline Matrix3 timesHat(const Matrix3& M, const Vector3& v) {
  Matrix3 R;
  R.col(0) = M.col(1) * v.z() - M.col(2) * v.y();
  R.col(1) = M.col(2) * v.x() - M.col(0) * v.z();
  R.col(2) = M.col(0) * v.y() - M.col(1) * v.x();
  return R;
}

// v^·M: column j is v × M.col(j).
inline Matrix3 hatTimes(const Vector3& v, const Matrix3& M) {
  Matrix3 R;
  for (int j = 0; j < 3; ++j) {
    R(0, j) = v.y() * M(2, j) - v.z() * M(1, j);
    R(1, j) = v.z() * M(0, j) - v.x() * M(2, j);
    R(2, j) = v.x() * M(1, j) - v.y() * M(0, j);
  }
  return R;
}

// A·Bᵀ as plain scalar code (Eigen's packet path is slow for 3×3 with SSE2).
inline Matrix3 mulABt(const Matrix3& A, const Matrix3& B) {
  Matrix3 R;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) R(i, j) = A(i, 0) * B(j, 0) + A(i, 1) * B(j, 1) + A(i, 2) * B(j, 2);
  }
  return R;
}

// M + Mᵀ (exactly symmetric).
inline Matrix3 plusTranspose(const Matrix3& M) { return M + M.transpose(); }

// s·A·Aᵀ, computed on the upper triangle and mirrored (exactly symmetric).
inline Matrix3 scaledGram(double s, const Matrix3& A) {
  Matrix3 G;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i <= j; ++i) G(i, j) = s * A.row(i).dot(A.row(j));
  }
  G(1, 0) = G(0, 1);
  G(2, 0) = G(0, 2);
  G(2, 1) = G(1, 2);
  return G;
}

// γ(θ²) = (1 − sin(θ/2)/(θ/2))/θ², so that Exp(−θ/2)·J_l(θ) = ∫_{−½}^{½} Exp(sθ) ds = I + γ θ^θ^
// (the odd powers cancel). Series below θ² = 1e-2 (truncation ≈ θ¹⁰/4e13), closed form above.
inline double midpointGamma(double theta2) {
  if (theta2 < 1e-2) {
    const double t2 = theta2;
    return 1.0 / 24.0 + t2 * (-1.0 / 1920.0 + t2 * (1.0 / 322560.0 +
           t2 * (-1.0 / 92897280.0 + t2 * (1.0 / 40874803200.0))));
  }
  const double half = 0.5 * std::sqrt(theta2);
  return (1.0 - std::sin(half) / half) / theta2;
}

}  // namespace

PreintegratedImu::PreintegratedImu(const ImuParams& params, const ImuBias& bias_lin,
                                   PreintegrationCovariance mode)
    : params_(params), bias_lin_(bias_lin), mode_(mode) {
  LVI_ASSERT(params_.validate().ok(), "PreintegratedImu: ImuParams::validate() failed");
}

void PreintegratedImu::reset() {
  delta_R_ = SO3d::identity();
  delta_v_.setZero();
  delta_p_.setZero();
  delta_t_ = 0.0;
  J_phi_bg_i_.setZero();
  J_v_bg_.setZero();
  J_v_ba_.setZero();
  J_p_bg_.setZero();
  J_p_ba_.setZero();
  for (Matrix3* M : {&P_ff_, &P_fv_, &P_fp_, &P_vv_, &P_vp_, &P_pp_, &C_fg_, &C_vg_, &C_va_, &C_pg_,
                     &C_pa_}) {
    M->setZero();
  }
  has_prev_ = false;
  blocked_by_gap_ = false;
}

void PreintegratedImu::reset(const ImuBias& bias_lin) {
  reset();
  bias_lin_ = bias_lin;
}

bool PreintegratedImu::checkSaturation(const Vector3& acc, const Vector3& gyro, Status* status) {
  if ((params_.gyro_saturation > 0.0 && gyro.cwiseAbs().maxCoeff() >= params_.gyro_saturation) ||
      (params_.acc_saturation > 0.0 && acc.cwiseAbs().maxCoeff() >= params_.acc_saturation)) {
    ++counters_.saturated;
    *status = Status::OutOfRange("saturated IMU sample (|gyro| >= " + fmt(params_.gyro_saturation) +
                                 " rad/s or |acc| >= " + fmt(params_.acc_saturation) +
                                 " m/s^2): dropped");
    return false;
  }
  return true;
}

Status PreintegratedImu::integrate(const ImuSample& s) {
  if (!s.isFinite()) {
    ++counters_.non_finite;
    return Status::InvalidArgument("IMU sample at t = " + fmt(s.stamp) +
                                   " has a NaN/Inf stamp, gyro or acc: dropped");
  }
  {
    Status st;
    if (!checkSaturation(s.acc_imu, s.gyro_imu, &st)) return st.withContext("t = " + fmt(s.stamp));
  }
  if (!has_prev_) {
    prev_ = s;
    has_prev_ = true;
    return Status::Ok();
  }
  const double dt = s.stamp - prev_.stamp;
  if (dt == 0.0) {
    ++counters_.duplicate_stamps;
    return Status::InvalidArgument("IMU sample with the same stamp as the previous one (t = " +
                                   fmt(s.stamp) + "): dropped");
  }
  if (dt < 0.0) {
    ++counters_.non_positive_dt;
    return Status::InvalidArgument("IMU time went backwards by " + fmt(-dt) + " s (t = " +
                                   fmt(s.stamp) + " after " + fmt(prev_.stamp) + "): dropped");
  }
  if (blocked_by_gap_ || dt > params_.max_dt) {
    ++counters_.gaps;
    blocked_by_gap_ = true;
    return Status::OutOfRange("IMU gap: " + fmt(dt) + " s since the last integrated sample at t = " +
                              fmt(prev_.stamp) + " exceeds max_dt = " + fmt(params_.max_dt) +
                              " s; the preintegration ends there: reset() to start a new one");
  }
  if (params_.scheme == ImuIntegrationScheme::kMidpoint) {
    step(0.5 * (prev_.acc_imu + s.acc_imu), 0.5 * (prev_.gyro_imu + s.gyro_imu), dt);
  } else {
    step(prev_.acc_imu, prev_.gyro_imu, dt);
  }
  prev_ = s;
  return Status::Ok();
}

Status PreintegratedImu::integrate(const Vector3& acc_imu, const Vector3& gyro_imu, double dt) {
  if (!std::isfinite(dt)) {
    ++counters_.non_finite;
    return Status::InvalidArgument("IMU interval with NaN/Inf dt: dropped");
  }
  if (dt <= 0.0) {
    ++counters_.non_positive_dt;
    return Status::InvalidArgument("IMU interval with dt = " + fmt(dt) + " <= 0: dropped");
  }
  if (!acc_imu.allFinite() || !gyro_imu.allFinite()) {
    ++counters_.non_finite;
    return Status::InvalidArgument("IMU sample with NaN/Inf gyro or acc: dropped");
  }
  {
    Status st;
    if (!checkSaturation(acc_imu, gyro_imu, &st)) return st;
  }
  if (dt > params_.max_dt) {
    ++counters_.gaps;
    return Status::OutOfRange("IMU interval dt = " + fmt(dt) + " s exceeds max_dt = " +
                              fmt(params_.max_dt) + " s: dropped");
  }
  step(acc_imu, gyro_imu, dt);
  return Status::Ok();
}

#if defined(__GNUC__)
__attribute__((flatten))
#endif
void PreintegratedImu::step(const Vector3& acc_imu, const Vector3& gyro_imu, double dt) {
  // Notation (docs/imu.md, "Cost of one step"): h = dt/2, U = (R_m a dt)^, error state
  // e = [f, v, p] = [δφ_i, δv, δp] with the i-frame rotation error. One step is
  //   f' = f + g0 n_g,   v' = v − U f + b10 n_g + b11 n_a,   p' = p + h (v + v') + n_int
  // (transition A = [[I,0,0],[−U,I,0],[−hU,dt I,I]], input Jacobian B = [[g0,0],[b10,b11],
  // [h b10,h b11]]); n = white noise plus, in k15x15, the bias change since i.
  const Vector3 w = gyro_imu - bias_lin_.gyro;  // [rad/s]
  const Vector3 a = acc_imu - bias_lin_.acc;    // [m/s^2]
  const Vector3 theta = w * dt;
  const double theta2 = theta.squaredNorm();
  const bool midpoint = params_.scheme == ImuIntegrationScheme::kMidpoint;
  const double h = 0.5 * dt;

  // --- Rotation and the input Jacobians g0, b10, b11 (one set of series/trig terms each). ----
  Matrix3 R_m;  // ΔR_k (Euler) or ΔR_k Exp(θ/2) (midpoint): rotates the specific force
  Matrix3 g0;   // ∂δφ_i,{k+1}/∂n_g = ΔR_k J_l(θ) dt
  Matrix3 b10;  // ∂Δv_{k+1}/∂n_g = −½dt² R_m a^ J_r(θ/2) (midpoint; zero for Euler)
  SO3d R_next;
  if (midpoint) {
    const Vector3 theta_h = 0.5 * theta;
    const SO3d E_half = SO3d::exp(theta_h);
    const SO3d R_mid = delta_R_ * E_half;
    R_next = R_mid * E_half;
    R_m = R_mid.matrix();
    // ΔR_k J_l(θ) = R_m Exp(−θ/2) J_l(θ) = R_m (I + γ θ^θ^) = (1 − γθ²) R_m + γ (R_m θ) θᵀ.
    const double gamma = midpointGamma(theta2);
    const Vector3 u = R_m * theta;
    g0.noalias() = ((1.0 - gamma * theta2) * dt) * R_m + (gamma * dt) * u * theta.transpose();
    // J_r(θ/2) = I − b W + c W², W = (θ/2)^, W² = (θ/2)(θ/2)ᵀ − |θ/2|² I; X = R_m a^.
    const auto k = detail::so3Coefficients(0.25 * theta2);
    const Matrix3 X = timesHat(R_m, a);
    const double s = -0.5 * dt * dt;
    b10.noalias() = (s * (1.0 - k.c * 0.25 * theta2)) * X - (s * k.b) * timesHat(X, theta_h) +
                    (s * k.c) * (X * theta_h) * theta_h.transpose();
  } else {
    R_m = delta_R_.matrix();
    R_next = delta_R_ * SO3d::exp(theta);
    // ΔR_k J_l(θ) = ΔR_k (I + b θ^ + c θ^θ^) = (1 − cθ²) ΔR_k + b ΔR_k θ^ + c (ΔR_k θ) θᵀ.
    const auto k = detail::so3Coefficients(theta2);
    const Vector3 u = R_m * theta;
    g0.noalias() = ((1.0 - k.c * theta2) * dt) * R_m + (k.b * dt) * timesHat(R_m, theta) +
                   (k.c * dt) * u * theta.transpose();
  }
  const Matrix3 b11 = R_m * dt;       // ∂Δv_{k+1}/∂n_a
  const Vector3 dv = R_m * (a * dt);  // velocity increment (frame i) [m/s]

  // --- Covariance, Forster Eq. 62–63 (i-frame rotation error) with the bias block. ---------
  // Transition P ← A P Aᵀ on the upper blocks, with N = P_ff U, M = P_fvᵀ U, S = U N (symmetric),
  // K = U P_fp: four skew products (72 multiplications) instead of a dense 9×9 triple product.
  const Matrix3 N = timesHat(P_ff_, dv);
  const Matrix3 M = timesHat(P_fv_.transpose(), dv);
  const Matrix3 S = hatTimes(dv, N);
  const Matrix3 K = hatTimes(dv, P_fp_);
  const Matrix3 MMt = plusTranspose(M);
  const Matrix3 fv = P_fv_ + N;                                     // Cov(f', v')
  const Matrix3 fp = P_fp_ + h * (P_fv_ + fv);                      // Cov(f', p')
  const Matrix3 vv = P_vv_ + MMt - 0.5 * plusTranspose(S);          // Cov(v', v')
  const Matrix3 vp = (P_vp_ - K) + h * (P_vv_ + M.transpose() + vv);  // Cov(v', p')
  const Matrix3 pp = P_pp_ + h * plusTranspose(2.0 * P_vp_ - K) +
                     (h * h) * (3.0 * P_vv_ + MMt + vv);              // Cov(p', p')
  P_fv_ = fv;
  P_fp_ = fp;
  P_vv_ = vv;
  P_vp_ = vp;
  P_pp_ = pp;

  // Noise B Q Bᵀ, Q = diag(s_g I, s_a I): the v and p rows of B differ by the factor h.
  double s_g = params_.gyro_noise_density * params_.gyro_noise_density / dt;
  double s_a = params_.acc_noise_density * params_.acc_noise_density / dt;
  if (mode_ == PreintegrationCovariance::k15x15) {
    // The bias change since i, Δb ~ N(0, q I) (q = σ_bw² t_k), enters the deltas like the white
    // noise: P ← A P Aᵀ + D Bᵀ + B Dᵀ + B (Q + Q_b) Bᵀ and C ← D + B Q_b, with D = A C.
    const double qg = params_.gyro_bias_random_walk * params_.gyro_bias_random_walk * delta_t_;
    const double qa = params_.acc_bias_random_walk * params_.acc_bias_random_walk * delta_t_;
    s_g += qg;
    s_a += qa;
    // D = A C (rows f, v, p; D_fa = 0).
    const Matrix3& D_fg = C_fg_;
    const Matrix3 D_vg = C_vg_ - hatTimes(dv, C_fg_);
    const Matrix3& D_va = C_va_;
    const Matrix3 D_pg = C_pg_ + h * (C_vg_ + D_vg);
    const Matrix3 D_pa = C_pa_ + dt * C_va_;
    // X = D Bᵀ by blocks: X_xf = D_xg g0ᵀ, X_xv = D_xg b10ᵀ + D_xa b11ᵀ, X_xp = h X_xv.
    Matrix3 X_ff, X_vf, X_pf, X_vv, X_pv;
    X_ff = mulABt(D_fg, g0);
    X_vf = mulABt(D_vg, g0);
    X_pf = mulABt(D_pg, g0);
    X_vv = mulABt(D_va, b11);
    X_pv = mulABt(D_pa, b11);
    if (midpoint) {
      Matrix3 X_fv;
      X_fv = mulABt(D_fg, b10);
      X_vv += mulABt(D_vg, b10);
      X_pv += mulABt(D_pg, b10);
      P_fv_ += X_fv;
      P_fp_ += h * X_fv;
    }
    P_ff_ += plusTranspose(X_ff);
    P_fv_ += X_vf.transpose();
    P_fp_ += X_pf.transpose();
    P_vv_ += plusTranspose(X_vv);
    P_vp_ += h * X_vv + X_pv.transpose();
    P_pp_ += h * plusTranspose(X_pv);
    // C' = D + B Q_b.
    C_fg_ += qg * g0;
    C_vg_ = D_vg;
    C_pg_ = D_pg;
    C_pa_ = D_pa;
    if (midpoint) {
      C_vg_ += qg * b10;
      C_pg_ += (qg * h) * b10;
    }
    C_va_ += qa * b11;
    C_pa_ += (qa * h) * b11;
  }
  const double dt2 = dt * dt;
  const double s_int = params_.integration_noise_density * params_.integration_noise_density * dt;
  P_ff_ += scaledGram(s_g, g0);
  if (midpoint) {
    Matrix3 G_fv;  // s_g g0 b10ᵀ
    G_fv = s_g * mulABt(g0, b10);
    const Matrix3 G_vv = scaledGram(s_g, b10);
    P_fv_ += G_fv;
    P_fp_ += h * G_fv;
    P_vv_ += G_vv;
    P_vp_ += h * G_vv;
    P_pp_ += (h * h) * G_vv;
  }
  // b11 b11ᵀ = dt² I (R_m is a rotation).
  P_vv_.diagonal().array() += s_a * dt2;
  P_vp_.diagonal().array() += s_a * dt2 * h;
  P_pp_.diagonal().array() += s_a * dt2 * h * h + s_int;

  // --- Bias Jacobians J_{k+1} = A J_k − B (Forster Appendix B, i-frame rotation rows). ------
  Matrix3 J_v_bg_next = J_v_bg_ - hatTimes(dv, J_phi_bg_i_);
  if (midpoint) J_v_bg_next -= b10;
  J_p_bg_ += h * (J_v_bg_ + J_v_bg_next);
  J_v_bg_ = J_v_bg_next;
  J_p_ba_ += dt * J_v_ba_ - h * b11;
  J_v_ba_ -= b11;
  J_phi_bg_i_ -= g0;

  // --- Mean (Forster Eq. 33 with the scheme's rotation R_m). --------------------------------
  delta_p_ += delta_v_ * dt + h * dv;
  delta_v_ += dv;
  delta_R_ = R_next;
  delta_t_ += dt;
  ++counters_.intervals_integrated;
}

PreintegratedImu::Matrix9 PreintegratedImu::covarianceIFrame() const {
  Matrix9 P;
  P << P_ff_, P_fv_, P_fp_, P_fv_.transpose(), P_vv_, P_vp_, P_fp_.transpose(),
      P_vp_.transpose(), P_pp_;
  return P;
}

PreintegratedImu::Matrix96 PreintegratedImu::crossCovarianceIFrame() const {
  Matrix96 C;
  C << C_fg_, Matrix3::Zero(), C_vg_, C_va_, C_pg_, C_pa_;
  return C;
}

void PreintegratedImu::setCovarianceIFrame(const Matrix9& P_in, const Matrix96& C) {
  const Matrix9 P = 0.5 * (P_in + P_in.transpose());
  P_ff_ = P.block<3, 3>(0, 0);
  P_fv_ = P.block<3, 3>(0, 3);
  P_fp_ = P.block<3, 3>(0, 6);
  P_vv_ = P.block<3, 3>(3, 3);
  P_vp_ = P.block<3, 3>(3, 6);
  P_pp_ = P.block<3, 3>(6, 6);
  C_fg_ = C.block<3, 3>(0, 0);
  C_vg_ = C.block<3, 3>(3, 0);
  C_va_ = C.block<3, 3>(3, 3);
  C_pg_ = C.block<3, 3>(6, 0);
  C_pa_ = C.block<3, 3>(6, 3);
}

Status PreintegratedImu::merge(const PreintegratedImu& next) {
  if (next.mode_ != mode_) {
    return Status::InvalidArgument("PreintegratedImu::merge: covariance modes differ");
  }
  if ((next.bias_lin_.gyro - bias_lin_.gyro).cwiseAbs().maxCoeff() > 1e-12 ||
      (next.bias_lin_.acc - bias_lin_.acc).cwiseAbs().maxCoeff() > 1e-12) {
    return Status::InvalidArgument(
        "PreintegratedImu::merge: the two preintegrations have different bias linearisation "
        "points; re-integrate one of them with the other's bias");
  }
  const Matrix3 R1 = delta_R_.matrix();
  const double dt2 = next.delta_t_;
  // M1 = ∂e/∂e1 (unipotent, like one step), M2 = ∂e/∂e2 = blockdiag(R1, R1, R1).
  const Matrix3 Uv = SO3d::hat(R1 * next.delta_v_);
  const Matrix3 Up = SO3d::hat(R1 * next.delta_p_);
  auto applyM1 = [&](auto& X) {
    auto X0 = X.template topRows<3>().eval();
    X.template bottomRows<3>() += dt2 * X.template middleRows<3>(3) - Up * X0;
    X.template middleRows<3>(3) -= Uv * X0;
  };
  auto applyM2 = [&](auto X) {
    for (int r = 0; r < 3; ++r) X.template middleRows<3>(3 * r) = R1 * X.template middleRows<3>(3 * r).eval();
    return X;
  };
  // Bias Jacobians: J = M1 J1 + M2 J2.
  Matrix96 J1;
  J1 << J_phi_bg_i_, Matrix3::Zero(), J_v_bg_, J_v_ba_, J_p_bg_, J_p_ba_;
  Matrix96 J2;
  J2 << next.J_phi_bg_i_, Matrix3::Zero(), next.J_v_bg_, next.J_v_ba_, next.J_p_bg_, next.J_p_ba_;
  const Matrix96 M2J2 = applyM2(J2);
  Matrix96 J = J1;
  applyM1(J);
  J += M2J2;
  // The bias change over ij biases the jk deltas like a measurement error: −J2 · Δb_ij.
  const Matrix96 K = -M2J2;
  // Covariance.
  Matrix9 P = covarianceIFrame();
  applyM1(P);
  Matrix9 PT = P.transpose();
  applyM1(PT);
  P = PT + applyM2(Matrix9(applyM2(next.covarianceIFrame()).transpose()));
  Matrix96 C = Matrix96::Zero();
  if (mode_ == PreintegrationCovariance::k15x15) {
    Eigen::Matrix<double, 6, 1> qb1;
    qb1.head<3>().setConstant(params_.gyro_bias_random_walk * params_.gyro_bias_random_walk * delta_t_);
    qb1.tail<3>().setConstant(params_.acc_bias_random_walk * params_.acc_bias_random_walk * delta_t_);
    Matrix96 M1C1 = crossCovarianceIFrame();
    applyM1(M1C1);
    const Matrix9 X = M1C1 * K.transpose();
    P += X + X.transpose() + K * qb1.asDiagonal() * K.transpose();
    C = M1C1 + K * qb1.asDiagonal() + applyM2(next.crossCovarianceIFrame());
  }
  setCovarianceIFrame(P, C);
  // Mean.
  delta_p_ += delta_v_ * dt2 + R1 * next.delta_p_;
  delta_v_ += R1 * next.delta_v_;
  delta_R_ = delta_R_ * next.delta_R_;
  delta_t_ += dt2;
  J_phi_bg_i_ = J.block<3, 3>(0, 0);
  J_v_bg_ = J.block<3, 3>(3, 0);
  J_v_ba_ = J.block<3, 3>(3, 3);
  J_p_bg_ = J.block<3, 3>(6, 0);
  J_p_ba_ = J.block<3, 3>(6, 3);
  // Continue from where `next` stopped.
  prev_ = next.prev_;
  has_prev_ = next.has_prev_;
  blocked_by_gap_ = next.blocked_by_gap_;
  counters_.intervals_integrated += next.counters_.intervals_integrated;
  counters_.non_finite += next.counters_.non_finite;
  counters_.non_positive_dt += next.counters_.non_positive_dt;
  counters_.duplicate_stamps += next.counters_.duplicate_stamps;
  counters_.gaps += next.counters_.gaps;
  counters_.saturated += next.counters_.saturated;
  return Status::Ok();
}

ImuDeltas PreintegratedImu::correctedDeltas(const ImuBias& bias) const {
  const Vector3 dbg = bias.gyro - bias_lin_.gyro;
  const Vector3 dba = bias.acc - bias_lin_.acc;
  ImuDeltas d;
  d.delta_R = delta_R_ * SO3d::exp(J_dR_bg() * dbg);
  d.delta_v = delta_v_ + J_v_bg_ * dbg + J_v_ba_ * dba;
  d.delta_p = delta_p_ + J_p_bg_ * dbg + J_p_ba_ * dba;
  return d;
}

ImuKinematicState PreintegratedImu::predict(const ImuKinematicState& x_i, const ImuBias& bias) const {
  const ImuDeltas d = correctedDeltas(bias);
  const Vector3& g = params_.gravity_world;
  const double T = delta_t_;
  ImuKinematicState x_j;
  x_j.R_world_imu = x_i.R_world_imu * d.delta_R;
  x_j.v_world_imu = x_i.v_world_imu + g * T + x_i.R_world_imu * d.delta_v;
  x_j.p_world_imu = x_i.p_world_imu + x_i.v_world_imu * T + 0.5 * T * T * g +
                    x_i.R_world_imu * d.delta_p;
  return x_j;
}

PreintegratedImu::Matrix96 PreintegratedImu::biasJacobian() const {
  Matrix96 J;
  J << J_dR_bg(), Matrix3::Zero(), J_v_bg_, J_v_ba_, J_p_bg_, J_p_ba_;
  return J;
}

PreintegratedImu::Matrix9 PreintegratedImu::covariance() const {
  const Matrix3 Rt = delta_R_.matrix().transpose();
  Matrix9 P = covarianceIFrame();
  P.topRows<3>() = Rt * P.topRows<3>().eval();
  P.leftCols<3>() = P.leftCols<3>().eval() * Rt.transpose();
  return 0.5 * (P + P.transpose());
}

PreintegratedImu::Matrix15 PreintegratedImu::covariance15() const {
  Matrix15 S = Matrix15::Zero();
  S.topLeftCorner<9, 9>() = covariance();
  Matrix96 C = crossCovarianceIFrame();
  C.topRows<3>() = delta_R_.matrix().transpose() * C.topRows<3>().eval();
  S.topRightCorner<9, 6>() = C;
  S.bottomLeftCorner<6, 9>() = C.transpose();
  S.block<3, 3>(9, 9).diagonal().setConstant(params_.gyro_bias_random_walk *
                                             params_.gyro_bias_random_walk * delta_t_);
  S.block<3, 3>(12, 12).diagonal().setConstant(params_.acc_bias_random_walk *
                                               params_.acc_bias_random_walk * delta_t_);
  return S;
}

}  // namespace lvi::imu
