#include "lvi/imu/preintegration.hpp"

#include <cmath>
#include <string>
#include <type_traits>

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

// A1·B1ᵀ + A2·B2ᵀ as plain scalar code (one pass).
inline Matrix3 mulABt2(const Matrix3& A1, const Matrix3& B1, const Matrix3& A2, const Matrix3& B2) {
  Matrix3 R;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      R(i, j) = (A1(i, 0) * B1(j, 0) + A1(i, 1) * B1(j, 1) + A1(i, 2) * B1(j, 2)) +
                (A2(i, 0) * B2(j, 0) + A2(i, 1) * B2(j, 1) + A2(i, 2) * B2(j, 2));
    }
  }
  return R;
}

// v^·N for a symmetric product (here U P_ff U): the upper triangle, mirrored.
inline Matrix3 hatTimesSymmetric(const Vector3& v, const Matrix3& N) {
  Matrix3 R;
  R(0, 0) = v.y() * N(2, 0) - v.z() * N(1, 0);
  R(0, 1) = v.y() * N(2, 1) - v.z() * N(1, 1);
  R(0, 2) = v.y() * N(2, 2) - v.z() * N(1, 2);
  R(1, 1) = v.z() * N(0, 1) - v.x() * N(2, 1);
  R(1, 2) = v.z() * N(0, 2) - v.x() * N(2, 2);
  R(2, 2) = v.x() * N(1, 2) - v.y() * N(0, 2);
  R(1, 0) = R(0, 1);
  R(2, 0) = R(0, 2);
  R(2, 1) = R(1, 2);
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

// A component at or beyond the saturation limit (a limit of 0 disables the test). Inline: the
// fast path of integrate(); checkSaturation() builds the refusal.
inline bool isSaturated(const ImuParams& p, const Vector3& acc, const Vector3& gyro) {
  return (p.gyro_saturation > 0.0 && gyro.cwiseAbs().maxCoeff() >= p.gyro_saturation) ||
         (p.acc_saturation > 0.0 && acc.cwiseAbs().maxCoeff() >= p.acc_saturation);
}

// α I + β u uᵀ, upper triangle mirrored (exactly symmetric).
inline Matrix3 isoPlusOuter(double alpha, double beta, const Vector3& u) {
  Matrix3 G;
  const Vector3 bu = beta * u;
  G(0, 0) = alpha + bu.x() * u.x();
  G(1, 1) = alpha + bu.y() * u.y();
  G(2, 2) = alpha + bu.z() * u.z();
  G(0, 1) = G(1, 0) = bu.x() * u.y();
  G(0, 2) = G(2, 0) = bu.x() * u.z();
  G(1, 2) = G(2, 1) = bu.y() * u.z();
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
  for (Matrix3* M : {&P_ff_, &P_fv_, &P_fq_, &P_vv_, &P_vq_, &P_qq_, &C_fg_, &C_vg_, &C_va_, &C_qg_,
                     &C_qa_}) {
    M->setZero();
  }
  h_last_ = 0.0;
  has_prev_ = false;
  blocked_by_gap_ = false;
}

void PreintegratedImu::reset(const ImuBias& bias_lin) {
  reset();
  bias_lin_ = bias_lin;
}

bool PreintegratedImu::checkSaturation(const Vector3& acc, const Vector3& gyro, Status* status) {
  if (isSaturated(params_, acc, gyro)) {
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
  if (isSaturated(params_, s.acc_imu, s.gyro_imu)) {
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
  if (isSaturated(params_, acc_imu, gyro_imu)) {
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

// One straight-line, branch-free function per (scheme, mode), each flattened: without it GCC stops
// inlining Eigen's 3×3 kernels into the large body (docs/imu.md, "Cost of one step").
template <bool midpoint, bool kWithBias>
#if defined(__GNUC__)
__attribute__((flatten, noinline))
#endif
void PreintegratedImu::stepVariant(const Vector3& acc_imu, const Vector3& gyro_imu, double dt) {
  // Notation (docs/imu.md, "Cost of one step"): h = dt/2, U = (R_m a dt)^, error state
  // e = [f, v, p] = [δφ_i, δv, δp] with the i-frame rotation error (stored as [f, v, q] below).
  // One step is
  //   f' = f + g0 n_g,   v' = v − U f + b10 n_g + b11 n_a,   p' = p + h (v + v') + n_int
  // (transition A = [[I,0,0],[−U,I,0],[−hU,dt I,I]], input Jacobian B = [[g0,0],[b10,b11],
  // [h b10,h b11]]); n = white noise plus, in k15x15, the bias change since i.
  const Vector3 w = gyro_imu - bias_lin_.gyro;  // [rad/s]
  const Vector3 a = acc_imu - bias_lin_.acc;    // [m/s^2]
  const Vector3 theta = w * dt;
  const double theta2 = theta.squaredNorm();
  const double h = 0.5 * dt;

  // --- Rotation and the input Jacobians g0, b10, b11 (one set of series/trig terms each). ----
  Matrix3 R_m;  // ΔR_k (Euler) or ΔR_k Exp(θ/2) (midpoint): rotates the specific force
  Matrix3 g0;   // ∂δφ_i,{k+1}/∂n_g = ΔR_k J_l(θ) dt
  Matrix3 b10;  // ∂Δv_{k+1}/∂n_g = −½dt² R_m a^ J_r(θ/2) (midpoint; zero for Euler)
  SO3d R_next;
  // g0 g0ᵀ = gram_g0_iso I + gram_g0_uu gram_u gram_uᵀ (closed form, no 3×3 product).
  double gram_g0_iso, gram_g0_uu;
  Vector3 gram_u;
  if constexpr (midpoint) {
    const Vector3 theta_h = 0.5 * theta;
    const SO3d E_half = SO3d::exp(theta_h);
    const SO3d R_mid = delta_R_ * E_half;
    R_next = R_mid * E_half;
    R_m = R_mid.matrix();
    // ΔR_k J_l(θ) = R_m Exp(−θ/2) J_l(θ) = R_m (I + γ θ^θ^) = (1 − γθ²) R_m + γ (R_m θ) θᵀ.
    const double gamma = midpointGamma(theta2);
    const Vector3 u = R_m * theta;
    const double alpha = 1.0 - gamma * theta2;
    g0.noalias() = (alpha * dt) * R_m + (gamma * dt) * u * theta.transpose();
    // g0 g0ᵀ = dt² R_m (αI + γθθᵀ)² R_mᵀ = dt² (α² I + (2αγ + γ²θ²) u uᵀ).
    gram_g0_iso = dt * dt * alpha * alpha;
    gram_g0_uu = dt * dt * gamma * (2.0 * alpha + gamma * theta2);
    gram_u = u;
    // b10 = s R_m a^ J_r(φ), s = −½dt², φ = θ/2, J_r(φ) = I − b φ^ + c φ^φ^. With
    // a^φ^ = φaᵀ − (a·φ)I and a^φ^φ^ = φ(a×φ)ᵀ − (a·φ)φ^:
    //   a^ J_r(φ) = (a − c(a·φ)φ)^ + b(a·φ) I + φ (c a×φ − b a)ᵀ, and R_m φ = u/2.
    const auto k = detail::so3Coefficients(0.25 * theta2);
    const double s = -0.5 * dt * dt;
    const double a_phi = a.dot(theta_h);
    const Vector3 w_s = s * (a - (k.c * a_phi) * theta_h);
    const Vector3 r_s = s * (k.c * a.cross(theta_h) - k.b * a);
    b10.noalias() = timesHat(R_m, w_s) + (s * k.b * a_phi) * R_m + (0.5 * u) * r_s.transpose();
  } else {
    R_m = delta_R_.matrix();
    R_next = delta_R_ * SO3d::exp(theta);
    // ΔR_k J_l(θ) = ΔR_k (I + b θ^ + c θ^θ^) = (1 − cθ²) ΔR_k + b ΔR_k θ^ + c (ΔR_k θ) θᵀ.
    const auto k = detail::so3Coefficients(theta2);
    const Vector3 u = R_m * theta;
    g0.noalias() = ((1.0 - k.c * theta2) * dt) * R_m + (k.b * dt) * timesHat(R_m, theta) +
                   (k.c * dt) * u * theta.transpose();
    // g0 g0ᵀ = dt² ΔR_k J_l J_lᵀ ΔR_kᵀ, J_l J_lᵀ = I + (2c − b² − c²θ²) θ^θ^ (θ^³ = −θ²θ^), and
    // ΔR_k θ^θ^ ΔR_kᵀ = u uᵀ − θ² I.
    const double kappa = 2.0 * k.c - k.b * k.b - k.c * k.c * theta2;
    gram_g0_iso = dt * dt * (1.0 - kappa * theta2);
    gram_g0_uu = dt * dt * kappa;
    gram_u = u;
  }
  // b11 = ∂Δv_{k+1}/∂n_a = dt R_m is not formed: it enters as dt·R_m below.
  const Vector3 dv = R_m * (a * dt);  // velocity increment (frame i) [m/s]

  // --- Covariance, Forster Eq. 62–63 (i-frame rotation error) with the bias block. ---------
  // Stored for e = [f, v, q], q = p − h v (h of the step that wrote it, h_last_): from
  // p' = p + h (v + v') + n_int, q' = p' − h v' = q + τ v + n_int with τ = h_last_ + h, so the
  // noise B (whose p-rows are h times its v-rows) never reaches q, and neither does U:
  //   A = [[I,0,0],[−U,I,0],[0,τI,I]],  B = [[g0,0],[b10,b11],[0,0]].
  // Transition P ← A P Aᵀ on the upper blocks, with N = P_ff U, Mᵀ = −U P_fv, S = U N
  // (symmetric, upper triangle), K = U P_fq: four skew products (66 multiplications):
  //   P_fv' = P_fv + N,  P_fq' = P_fq + τ P_fv,  P_vv' = P_vv + (Mᵀ + M) − S,
  //   P_vq' = P_vq − K + τ (P_vv + Mᵀ),  P_qq' = P_qq + τ (P_vq + P_vqᵀ) + τ² P_vv + s_int I
  // (sums of symmetric terms formed element by element: the diagonal blocks stay exactly
  // symmetric), plus the noise terms of the f and v rows.
  const double tau = h_last_ + h;
  const Matrix3 N = timesHat(P_ff_, dv);
  const Matrix3 Mt = hatTimes(-dv, P_fv_);  // Mᵀ = (P_fvᵀ U)ᵀ = −U P_fv
  const Matrix3 S = hatTimesSymmetric(dv, N);
  const Matrix3 K = hatTimes(dv, P_fq_);

  // Noise B Q Bᵀ, Q = diag(s_g I, s_a I) per step.
  const double s_g = params_.gyro_noise_density * params_.gyro_noise_density / dt;
  const double s_a = params_.acc_noise_density * params_.acc_noise_density / dt;
  const double s_int = params_.integration_noise_density * params_.integration_noise_density * dt;
  P_qq_ += tau * plusTranspose(P_vq_) + (tau * tau) * P_vv_;
  P_qq_.diagonal().array() += s_int;
  P_vq_ += tau * (P_vv_ + Mt) - K;
  P_fq_ += tau * P_fv_;
  if constexpr (kWithBias) {
    const Matrix3 b11 = R_m * dt;  // ∂Δv_{k+1}/∂n_a
    // The bias change since i, Δb ~ N(0, q I) (q = σ_bw² t_k), enters the deltas like the white
    // noise: P ← A P Aᵀ + D Bᵀ + B Dᵀ + B (Q + Q_b) Bᵀ and C ← D + B Q_b, with D = A C.
    // With E = D + ½ B (Q + Q_b) the three terms are X + Xᵀ, X = E Bᵀ: the noise needs no
    // products of its own. B's q-rows are zero: E_q = D_q = C_q', X_xq = 0.
    const double qg = params_.gyro_bias_random_walk * params_.gyro_bias_random_walk * delta_t_;
    const double qa = params_.acc_bias_random_walk * params_.acc_bias_random_walk * delta_t_;
    const double eg = 0.5 * (s_g + qg);
    const double ea = 0.5 * (s_a + qa) * dt;  // b11 = dt R_m
    // D = A C (rows f, v, q; D_fa = 0); D_q is already the new C_q.
    const Matrix3 D_vg = C_vg_ - hatTimes(dv, C_fg_);
    C_qg_ += tau * C_vg_;
    C_qa_ += tau * C_va_;
    // E (E_fa = 0, E_q = D_q) and, by blocks, X_xf = E_xg g0ᵀ, X_xv = E_xg b10ᵀ + E_xa b11ᵀ;
    // the products that are needed transposed are formed transposed.
    const Matrix3 E_fg = C_fg_ + eg * g0;
    Matrix3 E_vg;
    if constexpr (midpoint) {
      E_vg = D_vg + eg * b10;
    } else {
      E_vg = D_vg;
    }
    // E_va b11ᵀ = (C_va + ea R_m) dt R_mᵀ = C_va b11ᵀ + ea dt I.
    const Matrix3 X_ff = mulABt(E_fg, g0);
    Matrix3 X_vv;
    if constexpr (midpoint) {
      X_vv = mulABt2(C_va_, b11, E_vg, b10);
      P_fq_ += mulABt(g0, C_qg_);
      P_vq_ += mulABt2(b11, C_qa_, b10, C_qg_);
      P_fv_ += N + mulABt2(E_fg, b10, g0, E_vg);
    } else {
      X_vv = mulABt(C_va_, b11);
      P_fq_ += mulABt(g0, C_qg_);
      P_vq_ += mulABt(b11, C_qa_);
      P_fv_ += N + mulABt(g0, E_vg);
    }
    X_vv.diagonal().array() += ea * dt;
    P_ff_ += plusTranspose(X_ff);
    P_vv_ += (plusTranspose(Mt) - S) + plusTranspose(X_vv);
    // C' = D + B Q_b.
    C_fg_ += qg * g0;
    if constexpr (midpoint) {
      C_vg_ = D_vg + qg * b10;
    } else {
      C_vg_ = D_vg;
    }
    C_va_ += (qa * dt) * R_m;
  } else {
    P_ff_ += isoPlusOuter(s_g * gram_g0_iso, s_g * gram_g0_uu, gram_u);
    // b11 b11ᵀ = dt² I (R_m is a rotation); g0 b10ᵀ and b10 b10ᵀ (times s_g) for midpoint.
    Matrix3 T = plusTranspose(Mt) - S;  // Cov(v', v') − P_vv (symmetric)
    if constexpr (midpoint) {
      P_fv_ += N + s_g * mulABt(g0, b10);
      T += scaledGram(s_g, b10);
    } else {
      P_fv_ += N;
    }
    T.diagonal().array() += s_a * dt * dt;
    P_vv_ += T;
  }
  h_last_ = h;

  // --- Bias Jacobians J_{k+1} = A J_k − B (Forster Appendix B, i-frame rotation rows). ------
  Matrix3 J_v_bg_next = J_v_bg_ - hatTimes(dv, J_phi_bg_i_);
  if constexpr (midpoint) J_v_bg_next -= b10;
  J_p_bg_ += h * (J_v_bg_ + J_v_bg_next);
  J_v_bg_ = J_v_bg_next;
  J_p_ba_ += dt * (J_v_ba_ - h * R_m);
  J_v_ba_ -= dt * R_m;
  J_phi_bg_i_ -= g0;

  // --- Mean (Forster Eq. 33 with the scheme's rotation R_m). --------------------------------
  delta_p_ += delta_v_ * dt + h * dv;
  delta_v_ += dv;
  delta_R_ = R_next;
  delta_t_ += dt;
  ++counters_.intervals_integrated;
}

void PreintegratedImu::step(const Vector3& acc_imu, const Vector3& gyro_imu, double dt) {
  const bool mid = params_.scheme == ImuIntegrationScheme::kMidpoint;
  if (mode_ == PreintegrationCovariance::k15x15) {
    if (mid) stepVariant<true, true>(acc_imu, gyro_imu, dt);
    else stepVariant<false, true>(acc_imu, gyro_imu, dt);
  } else {
    if (mid) stepVariant<true, false>(acc_imu, gyro_imu, dt);
    else stepVariant<false, false>(acc_imu, gyro_imu, dt);
  }
}

PreintegratedImu::Matrix9 PreintegratedImu::covarianceIFrame() const {
  // δp = δq + h δv.
  const double h = h_last_;
  const Matrix3 P_fp = P_fq_ + h * P_fv_;
  const Matrix3 P_vp = P_vq_ + h * P_vv_;
  const Matrix3 P_pp = P_qq_ + h * plusTranspose(P_vq_) + (h * h) * P_vv_;
  Matrix9 P;
  P << P_ff_, P_fv_, P_fp, P_fv_.transpose(), P_vv_, P_vp, P_fp.transpose(), P_vp.transpose(), P_pp;
  return P;
}

PreintegratedImu::Matrix96 PreintegratedImu::crossCovarianceIFrame() const {
  Matrix96 C;
  C << C_fg_, Matrix3::Zero(), C_vg_, C_va_, C_qg_ + h_last_ * C_vg_, C_qa_ + h_last_ * C_va_;
  return C;
}

void PreintegratedImu::setCovarianceIFrame(const Matrix9& P_in, const Matrix96& C) {
  // δq = δp − h δv with h = h_last_ (set it first).
  const double h = h_last_;
  const Matrix9 P = 0.5 * (P_in + P_in.transpose());
  P_ff_ = P.block<3, 3>(0, 0);
  P_fv_ = P.block<3, 3>(0, 3);
  P_vv_ = P.block<3, 3>(3, 3);
  P_fq_ = P.block<3, 3>(0, 6) - h * P_fv_;
  P_vq_ = P.block<3, 3>(3, 6) - h * P_vv_;
  P_qq_ = P.block<3, 3>(6, 6) - h * plusTranspose(P.block<3, 3>(3, 6)) + (h * h) * P_vv_;
  C_fg_ = C.block<3, 3>(0, 0);
  C_vg_ = C.block<3, 3>(3, 0);
  C_va_ = C.block<3, 3>(3, 3);
  C_qg_ = C.block<3, 3>(6, 0) - h * C_vg_;
  C_qa_ = C.block<3, 3>(6, 3) - h * C_va_;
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
  h_last_ = next.h_last_;  // the stored δq continues from next's last step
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
