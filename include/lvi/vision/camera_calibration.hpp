// Online camera–IMU calibration in the camera update (docs/vision.md §8): the extrinsic T_imu_cam
// (6 DoF) and the time offset t_d (1 DoF, [s]) as filter state, with the photometric residual's
// Jacobians with respect to them.
//
// Time offset (the paper-style first-order model, as VINS-Mono / OpenVINS): the image stamp
// shifted by the configured offset, plus t_d, is the true capture time (IMU clock). The filter's
// state is propagated to t_prop = stamp − time_offset + t̂_d (t̂_d: the estimate before the
// image); with Δ = t_d − t̂_d the IMU pose at the capture time is, to first order,
//   R_world_imu(t_prop + Δ) ≈ R_world_imu Exp(ω Δ),   p_world_imu(t_prop + Δ) ≈ p_world_imu + v Δ
// (ω: the bias-corrected angular rate in the IMU frame at t_prop, held as an input; v: the
// state's world velocity). Then, with R' and p' that pose and R_ic = R_imu_cam, t_ic = t_imu_cam:
//   p_imu = R'ᵀ (p_world − p'),   p_cam = R_icᵀ (p_imu − t_ic),   u = π(p_cam)
// and (right perturbations R ← R Exp(δθ), additive p, v, t, t_d; E = Exp(ω Δ)):
//   ∂p_cam/∂δθ_wi = R_icᵀ ⌊p_imu⌋ₓ Eᵀ        ∂p_cam/∂δp_wi = −R_icᵀ R'ᵀ
//   ∂p_cam/∂δv    = −R_icᵀ R'ᵀ Δ             ∂p_cam/∂δθ_ic = ⌊p_cam⌋ₓ
//   ∂p_cam/∂δt_ic = −R_icᵀ                   ∂p_cam/∂t_d   = R_icᵀ (⌊p_imu⌋ₓ ω − R'ᵀ v)    (V6)
// The pixel Jacobian is J_π times these; the residual's is ∇Iᵀ J_π times these (as Eq. V3).
#pragma once

#include <Eigen/Core>

#include "lvi/core/manifold_state.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/so3.hpp"
#include "lvi/imu/nav_state.hpp"
#include "lvi/vision/camera_model.hpp"

namespace lvi::vision {

namespace tag {
LVI_STATE_TAG(R_imu_cam);
LVI_STATE_TAG(t_imu_cam);
LVI_STATE_TAG(time_offset);
}  // namespace tag

// NavState (17 DoF, same layout) + [R_imu_cam (SO3, 3), t_imu_cam (3), t_d (1, [s])]: 24 DoF.
using NavStateWithCamera =
    ManifoldState<Rot<imu::tag::R_world_imu>, Vec3<imu::tag::p_world_imu>, Vec3<imu::tag::v_world_imu>,
                  Vec3<imu::tag::bias_gyro>, Vec3<imu::tag::bias_acc>, Dir<imu::tag::gravity_dir>,
                  Rot<tag::R_imu_cam>, Vec3<tag::t_imu_cam>, Vec<tag::time_offset, 1>>;
static_assert(NavStateWithCamera::kDoF == 24, "NavStateWithCamera layout changed");

// Columns of the calibrated pixel / residual Jacobians: [δθ_wi, δp_wi, δv, δθ_ic, δt_ic, δt_d].
constexpr int kCalibratedColumns = 16;
using CalibratedJacobian = Eigen::Matrix<double, 2, kCalibratedColumns>;
using CalibratedTangent = Eigen::Matrix<double, kCalibratedColumns, 1>;

// Everything the camera's pose at the image depends on (the linearisation point of Eq. V6).
struct ImagePoseModel {
  SO3d R_world_imu;                                       // at t_prop
  Eigen::Vector3d p_world_imu = Eigen::Vector3d::Zero();  // [m] at t_prop
  Eigen::Vector3d v_world_imu = Eigen::Vector3d::Zero();  // [m/s]
  Eigen::Vector3d omega_imu = Eigen::Vector3d::Zero();    // [rad/s] bias-corrected, an input
  SO3d R_imu_cam;
  Eigen::Vector3d t_imu_cam = Eigen::Vector3d::Zero();    // [m]
  double dt = 0.0;                                        // [s] Δ = t_d − t̂_d
  double t_d_base = 0.0;                                  // [s] t̂_d (so t_d = t_d_base + dt)

  SO3d rotationAtImage() const { return R_world_imu * SO3d::exp(omega_imu * dt); }
  Eigen::Vector3d positionAtImage() const { return p_world_imu + v_world_imu * dt; }
  SE3d T_world_imu_at_image() const { return SE3d(rotationAtImage(), positionAtImage()); }
  SE3d T_imu_cam() const { return SE3d(R_imu_cam, t_imu_cam); }

  // x ⊞ d in the column layout above (ω held fixed).
  ImagePoseModel plus(const CalibratedTangent& d) const {
    ImagePoseModel m = *this;
    m.R_world_imu = R_world_imu * SO3d::exp(d.segment<3>(0));
    m.p_world_imu += d.segment<3>(3);
    m.v_world_imu += d.segment<3>(6);
    m.R_imu_cam = R_imu_cam * SO3d::exp(d.segment<3>(9));
    m.t_imu_cam += d.segment<3>(12);
    m.dt += d(15);
    return m;
  }
};

// Projects p_world with the model (Eq. V6); J_uv (may be null) is ∂u/∂[δθ_wi, δp_wi, δv, δθ_ic,
// δt_ic, δt_d]. False when the point is not in front of the camera.
inline bool projectWithCalibrationJacobian(const CameraIntrinsics& intr, const ImagePoseModel& m,
                                           const Eigen::Vector3d& p_world, Eigen::Vector2d* uv,
                                           CalibratedJacobian* J_uv, Eigen::Vector3d* p_cam_out = nullptr) {
  const Eigen::Matrix3d E = SO3d::exp(m.omega_imu * m.dt).matrix();
  const Eigen::Matrix3d R_wi_img_t = (m.R_world_imu.matrix() * E).transpose();  // R'ᵀ
  const Eigen::Vector3d p_imu = R_wi_img_t * (p_world - m.positionAtImage());
  const Eigen::Matrix3d R_ci = m.R_imu_cam.matrix().transpose();
  const Eigen::Vector3d p_cam = R_ci * (p_imu - m.t_imu_cam);
  if (p_cam_out) *p_cam_out = p_cam;
  Eigen::Matrix<double, 2, 3> J_uv_p;
  if (!project(intr, p_cam, uv, J_uv ? &J_uv_p : nullptr)) return false;
  if (J_uv) {
    const Eigen::Matrix<double, 2, 3> JR = J_uv_p * R_ci;
    const Eigen::Matrix<double, 2, 3> JRR = JR * R_wi_img_t;
    J_uv->block<2, 3>(0, 0) = JR * SO3d::hat(p_imu) * E.transpose();
    J_uv->block<2, 3>(0, 3) = -JRR;
    J_uv->block<2, 3>(0, 6) = -JRR * m.dt;
    J_uv->block<2, 3>(0, 9) = J_uv_p * SO3d::hat(p_cam);
    J_uv->block<2, 3>(0, 12) = -JR;
    J_uv->col(15) = JR * (SO3d::hat(p_imu) * m.omega_imu) - JRR * m.v_world_imu;
  }
  return true;
}

// A reference patch anchored to the calibration it was cut with (docs/vision.md §8, Eq. V7): the
// patch shows what the reference camera saw along the ray to p_cam_ref, and that camera's pose
// depends on the calibration. With y = R_ic p_cam_ref + t_ic (the point in the reference IMU frame)
// and Δ_r = t_d − t_d_ref, the point the patch shows is
//   X = R_r Exp(ω_r Δ_r) y + p_r + v_r Δ_r                                                     (V7)
// (R_r, p_r: the reference IMU pose at its capture time for t_d_ref; ω_r, v_r its motion), so the
// calibration enters both cameras and is observed by their relative motion (hand–eye), not by
// the (calibration-biased) place where the patch was cut. X equals the stored point when the
// calibration is the reference's.
struct PatchAnchor {
  Eigen::Vector3d p_cam_ref = Eigen::Vector3d::Zero();        // [m] in the reference camera
  SO3d R_world_imu_ref;
  Eigen::Vector3d p_world_imu_ref = Eigen::Vector3d::Zero();  // [m]
  Eigen::Vector3d omega_imu_ref = Eigen::Vector3d::Zero();    // [rad/s] bias-corrected
  Eigen::Vector3d v_world_ref = Eigen::Vector3d::Zero();      // [m/s]
  double t_d_ref = 0.0;                                       // [s] t_d the patch was cut with
};

// Eq. V7 at the calibration of m; J_X (may be null) = ∂X/∂[δθ_ic, δt_ic, t_d] (3 × 7).
inline Eigen::Vector3d anchoredPoint(const ImagePoseModel& m, const PatchAnchor& a,
                                     Eigen::Matrix<double, 3, 7>* J_X) {
  const double dr = m.t_d_base + m.dt - a.t_d_ref;
  const Eigen::Matrix3d RE = (a.R_world_imu_ref * SO3d::exp(a.omega_imu_ref * dr)).matrix();
  const Eigen::Vector3d y = m.R_imu_cam * a.p_cam_ref + m.t_imu_cam;
  if (J_X) {
    J_X->block<3, 3>(0, 0) = -RE * m.R_imu_cam.matrix() * SO3d::hat(a.p_cam_ref);
    J_X->block<3, 3>(0, 3) = RE;
    J_X->col(6) = RE * a.omega_imu_ref.cross(y) + a.v_world_ref;
  }
  return RE * y + a.p_world_imu_ref + a.v_world_ref * dr;
}

// projectWithCalibrationJacobian for an anchored patch (X from Eq. V7): the calibration columns
// gain ∂u/∂X ∂X/∂(δθ_ic, δt_ic, t_d), with ∂u/∂X = −∂u/∂δp_wi.
inline bool projectAnchoredWithCalibrationJacobian(const CameraIntrinsics& intr, const ImagePoseModel& m,
                                                   const PatchAnchor& a, Eigen::Vector2d* uv,
                                                   CalibratedJacobian* J_uv,
                                                   Eigen::Vector3d* p_cam_out = nullptr) {
  Eigen::Matrix<double, 3, 7> J_X;
  const Eigen::Vector3d X = anchoredPoint(m, a, J_uv ? &J_X : nullptr);
  if (!projectWithCalibrationJacobian(intr, m, X, uv, J_uv, p_cam_out)) return false;
  if (J_uv) {
    const Eigen::Matrix<double, 2, 3> J_u_X = -J_uv->block<2, 3>(0, 3);
    J_uv->block<2, 6>(0, 9) += J_u_X * J_X.leftCols<6>();
    J_uv->col(15) += J_u_X * J_X.col(6);
  }
  return true;
}

}  // namespace lvi::vision
