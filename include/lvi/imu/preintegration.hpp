// lvi::imu::PreintegratedImu: on-manifold IMU preintegration after Forster, Carlone, Dellaert and
// Scaramuzza, "On-Manifold Preintegration for Real-Time Visual-Inertial Odometry", IEEE T-RO 33(1),
// 2017 (below "Forster"). The API follows GTSAM's PreintegratedImuMeasurements: integrate, predict,
// bias correction and covariance are separate, small operations.
//
// Between keyframes i and j it accumulates, from body-frame samples (gyro ω̃ [rad/s], specific
// force ã [m/s²]) and a bias linearisation point b̄ = (b̄_g, b̄_a):
//   ΔR_ij = Π Exp((ω̃_k − b̄_g) Δt)                                   (Forster Eq. 33)
//   Δv_ij = Σ ΔR_ik (ã_k − b̄_a) Δt
//   Δp_ij = Σ Δv_ik Δt + ½ ΔR_ik (ã_k − b̄_a) Δt²
// so that, with gravity g in the world frame (Forster Eq. 35–38 / 44):
//   R_j = R_i ΔR_ij,  v_j = v_i + g Δt_ij + R_i Δv_ij,  p_j = p_i + v_i Δt_ij + ½ g Δt_ij² + R_i Δp_ij.
// Noise is a right perturbation of ΔR (ΔR̃ = ΔR Exp(δφ)) and additive on Δv, Δp; the 9×9 covariance
// of [δφ, δv, δp] (Forster Eq. 62–63), or the 15×15 covariance of [δφ, δv, δp, δb_g, δb_a] with
// the bias random walk, is propagated at every step. First-order bias Jacobians (Forster Eq. 69–70,
// Appendix B) give the deltas for another bias without re-integration.
//
// Input checking: integrate() never throws and never changes what it holds when it refuses a
// sample (dt ≤ 0, duplicate stamp, NaN/Inf, saturation, a gap longer than ImuParams::max_dt); it
// returns a Status and counts the refusal in counters().
//
// Hot path: fixed-size Eigen only, no allocation. Internally the rotation part of the covariance
// and of the bias Jacobians is kept in the i-frame (δφ_i = ΔR δφ, which makes the transition
// matrix unipotent and cheap); the accessors return the right-perturbation (Forster) form. The
// covariance is held as its six upper 3×3 blocks and each step touches only the non-zero blocks
// of the transition and input Jacobians (docs/imu.md, "Cost of one step").
#pragma once

#include <cstddef>
#include <limits>

#include <Eigen/Core>

#include "lvi/core/imu_sample.hpp"
#include "lvi/core/so3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/imu/imu_params.hpp"

namespace lvi::imu {

// IMU biases: measured = true + bias + noise.
struct ImuBias {
  Eigen::Vector3d gyro = Eigen::Vector3d::Zero();  // b_g [rad/s]
  Eigen::Vector3d acc = Eigen::Vector3d::Zero();   // b_a [m/s^2]
};

// Pose and velocity of the IMU in the world frame (the navigation state that predict() maps).
struct ImuKinematicState {
  SO3d R_world_imu;
  Eigen::Vector3d p_world_imu = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d v_world_imu = Eigen::Vector3d::Zero();  // [m/s]
};

// Which covariance integrate() propagates. k9x9 is ≈ 36 % cheaper per sample but ignores the bias
// drift inside the interval: consistent for short intervals (≲ 0.2 s with the ADIS16448), over-
// confident over long ones (docs/imu.md, "Numbers"). The constructor's default is k15x15.
enum class PreintegrationCovariance {
  k9x9,        // [δφ, δv, δp] only (Forster's ImuFactor; bias walk handled by a separate factor)
  k15x15,      // with the bias random walk and its correlation (GTSAM's CombinedImuFactor)
};

// What integrate() accepted and refused (refused samples leave the preintegration unchanged).
struct ImuInputCounters {
  std::size_t intervals_integrated = 0;   // steps added to the deltas
  std::size_t non_finite = 0;             // NaN/Inf in stamp, gyro, acc or dt
  std::size_t non_positive_dt = 0;        // dt < 0 (time went backwards) or dt <= 0 given explicitly
  std::size_t duplicate_stamps = 0;       // a sample with the same stamp as the previous one
  std::size_t gaps = 0;                   // dt > ImuParams::max_dt
  std::size_t saturated = 0;              // a component at or beyond the saturation limit

  std::size_t refused() const {
    return non_finite + non_positive_dt + duplicate_stamps + gaps + saturated;
  }
};

// The three deltas for one bias (bias-corrected, Forster Eq. 44).
struct ImuDeltas {
  SO3d delta_R;                                      // ΔR_ij
  Eigen::Vector3d delta_v = Eigen::Vector3d::Zero();  // Δv_ij [m/s] (in frame i)
  Eigen::Vector3d delta_p = Eigen::Vector3d::Zero();  // Δp_ij [m]   (in frame i)
};

class PreintegratedImu {
 public:
  using Matrix3 = Eigen::Matrix3d;
  using Matrix9 = Eigen::Matrix<double, 9, 9>;
  using Matrix15 = Eigen::Matrix<double, 15, 15>;
  using Matrix96 = Eigen::Matrix<double, 9, 6>;
  using Vector6 = Eigen::Matrix<double, 6, 1>;

  // params must pass validate() (LVI_ASSERT in debug builds; check it once at configuration).
  explicit PreintegratedImu(const ImuParams& params, const ImuBias& bias_lin = ImuBias(),
                            PreintegrationCovariance mode = PreintegrationCovariance::k15x15);

  // --- Integration -------------------------------------------------------------------------
  // Consecutive samples. The first sample after construction/reset only starts the clock; each
  // later one integrates the interval [previous stamp, this stamp] with the previous sample
  // (kEuler) or the average of the two (kMidpoint). A refused sample is not stored, except that
  // after a gap integrate() keeps refusing until reset(): a preintegration never spans a hole.
  Status integrate(const ImuSample& sample);
  // One interval of dt [s] with a measurement held constant over it.
  Status integrate(const Eigen::Vector3d& acc_imu, const Eigen::Vector3d& gyro_imu, double dt);

  // Back to an empty preintegration (keeps params, mode and counters unless told otherwise).
  void reset();
  void reset(const ImuBias& bias_lin);
  void resetCounters() { counters_ = ImuInputCounters(); }

  // Appends `next`, a preintegration that starts where this one ends, with the same bias
  // linearisation point and mode (kInvalidArgument otherwise; this is unchanged then). The
  // result equals integrating both sample streams in one go (deltas, Jacobians, covariance).
  Status merge(const PreintegratedImu& next);

  // --- Results -----------------------------------------------------------------------------
  // State at j from the state at i and a bias (first-order bias correction, Forster Eq. 44).
  ImuKinematicState predict(const ImuKinematicState& state_i, const ImuBias& bias) const;
  // Bias-corrected deltas: ΔR(b) = ΔR̄ Exp(J^R_g δb_g), Δv(b) = Δv̄ + J^v_g δb_g + J^v_a δb_a, ...
  ImuDeltas correctedDeltas(const ImuBias& bias) const;

  const SO3d& deltaR() const { return delta_R_; }          // at the linearisation bias
  const Eigen::Vector3d& deltaV() const { return delta_v_; }  // [m/s]
  const Eigen::Vector3d& deltaP() const { return delta_p_; }  // [m]
  double deltaT() const { return delta_t_; }                   // integrated time [s]
  const ImuBias& biasLin() const { return bias_lin_; }
  const ImuParams& params() const { return params_; }
  PreintegrationCovariance covarianceMode() const { return mode_; }
  bool empty() const { return delta_t_ == 0.0; }
  // Stamp of the last sample taken by integrate(ImuSample) (NaN before the first one).
  double lastStamp() const { return has_prev_ ? prev_.stamp : std::numeric_limits<double>::quiet_NaN(); }
  const ImuInputCounters& counters() const { return counters_; }

  // Bias Jacobians, rows [δφ, δv, δp] (right perturbation of ΔR), columns [δb_g, δb_a]:
  // [[J^R_g, 0], [J^v_g, J^v_a], [J^p_g, J^p_a]] (Forster Eq. 69).
  Matrix96 biasJacobian() const;
  Matrix3 J_dR_bg() const { return delta_R_.matrix().transpose() * J_phi_bg_i_; }
  const Matrix3& J_dv_bg() const { return J_v_bg_; }
  const Matrix3& J_dv_ba() const { return J_v_ba_; }
  const Matrix3& J_dp_bg() const { return J_p_bg_; }
  const Matrix3& J_dp_ba() const { return J_p_ba_; }

  // Covariance of [δφ, δv, δp] (right perturbation), Forster Eq. 63.
  Matrix9 covariance() const;
  // Covariance of e = [δφ, δv, δp, Δb_g, Δb_a]: the errors of the measured deltas
  // (ΔR̃ = ΔR Exp(δφ), Δṽ = Δv + δv, Δp̃ = Δp + δp) caused by white noise AND by the bias
  // drifting away from its value at i, jointly with the bias change Δb = b_j − b_i over the
  // interval (random walk). In k9x9 mode the bias block is the random walk over deltaT() and the
  // cross terms are zero. (The factor residual is −δ for its first 9 rows, so its covariance has
  // the cross terms negated: see ImuFactor::create.)
  Matrix15 covariance15() const;

 private:
  // Saturation test (finiteness is checked by the callers); counts and fills *status on refusal.
  bool checkSaturation(const Eigen::Vector3d& acc, const Eigen::Vector3d& gyro, Status* status);
  // One step with a measurement constant over dt (all inputs already checked).
  void step(const Eigen::Vector3d& acc_imu, const Eigen::Vector3d& gyro_imu, double dt);
  // step() for one (scheme, covariance mode), branch-free (src/imu/preintegration.cpp).
  template <bool kMidpoint, bool kWithBias>
  void stepVariant(const Eigen::Vector3d& acc_imu, const Eigen::Vector3d& gyro_imu, double dt);

  ImuParams params_;
  ImuBias bias_lin_;
  PreintegrationCovariance mode_;

  SO3d delta_R_;
  Eigen::Vector3d delta_v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d delta_p_ = Eigen::Vector3d::Zero();
  double delta_t_ = 0.0;

  // Bias Jacobians; the rotation rows in the i-frame (J^R_g = ΔRᵀ J_phi_bg_i_).
  Matrix3 J_phi_bg_i_ = Matrix3::Zero();
  Matrix3 J_v_bg_ = Matrix3::Zero();
  Matrix3 J_v_ba_ = Matrix3::Zero();
  Matrix3 J_p_bg_ = Matrix3::Zero();
  Matrix3 J_p_ba_ = Matrix3::Zero();

  // Covariance of [δφ_i, δv, δq] (rotation error in the i-frame; δq = δp − h_last δv, h_last =
  // half the last step's dt, see docs/imu.md "Cost of one step") as its upper 3×3 blocks
  // P_xy = Cov(x, y), x, y ∈ {f = δφ_i, v = δv, q = δq}; the diagonal blocks are exactly
  // symmetric. Cross-covariance with the bias change [Δb_g, Δb_a] (k15x15 only, zero in k9x9):
  // C_xg = Cov(x, Δb_g), C_xa = Cov(x, Δb_a); Cov(δφ_i, Δb_a) is identically zero (the
  // accelerometer bias never reaches the rotation). The bias block itself is the random walk
  // params_.*_bias_random_walk² · delta_t_. The accessors convert to δp.
  Matrix3 P_ff_ = Matrix3::Zero(), P_fv_ = Matrix3::Zero(), P_fq_ = Matrix3::Zero();
  Matrix3 P_vv_ = Matrix3::Zero(), P_vq_ = Matrix3::Zero(), P_qq_ = Matrix3::Zero();
  Matrix3 C_fg_ = Matrix3::Zero(), C_vg_ = Matrix3::Zero(), C_va_ = Matrix3::Zero();
  Matrix3 C_qg_ = Matrix3::Zero(), C_qa_ = Matrix3::Zero();
  double h_last_ = 0.0;  // half the last step's dt [s] (0 when empty): δp = δq + h_last_ δv
  // The blocks above as the full 9×9 covariance / 9×6 cross-covariance (i-frame), and back.
  Matrix9 covarianceIFrame() const;
  Matrix96 crossCovarianceIFrame() const;
  void setCovarianceIFrame(const Matrix9& P, const Matrix96& C);

  ImuSample prev_;
  bool has_prev_ = false;
  bool blocked_by_gap_ = false;
  ImuInputCounters counters_;
};

}  // namespace lvi::imu
