// The photometric residual of one map point's patch (the paper's Eq. 2), templated on the scalar,
// with its analytic Jacobian with respect to the IMU pose (docs/vision.md §2).
//
// For the map point p_world, a reference patch Q (k × k values, exposure-normalised) and the
// affine warp A (2 × 2, current pixels per reference pixel, from the point's plane), at one
// pyramid level with intrinsics π_l:
//   p_imu = R_world_imuᵀ (p_world − p_world_imu),  p_cam = R_cam_imu p_imu + t_cam_imu
//   u_c   = π_l(p_cam),  u_k = u_c + A d_k           (d_k: the k × k offsets, centred)
//   r_k   = I_l(u_k) − (α Q_k + β)                    (Eq. V2; α, β: affine brightness)
// Jacobian, right perturbation R_world_imu · Exp(δθ) and additive p_world_imu + δp (the NavState's
// convention), A held fixed:
//   ∂r_k/∂δθ = ∇I_l(u_k)ᵀ J_π(p_cam) R_cam_imu [p_imu]×
//   ∂r_k/∂δp = −∇I_l(u_k)ᵀ J_π(p_cam) R_cam_imu R_world_imuᵀ                    (Eq. V3)
// The patch shares one J_π and one pose Jacobian J_uv_pose (2 × 6): each pixel costs one bilinear
// sample with gradient and a 1 × 2 · 2 × 6 product (image gradient × projection × pose).
#pragma once

#include <Eigen/Core>

#include "lvi/core/se3.hpp"
#include "lvi/core/so3.hpp"
#include "lvi/vision/camera_model.hpp"
#include "lvi/vision/image_pyramid.hpp"

namespace lvi::vision {

// Offsets d_k of a patch of size × size pixels, row-major: (c − (size−1)/2, r − (size−1)/2).
inline Eigen::Vector2d patchOffset(int k, int size) {
  const double h = 0.5 * (size - 1);
  return Eigen::Vector2d(static_cast<double>(k % size) - h, static_cast<double>(k / size) - h);
}

// Where the patch centre projects and its pose Jacobian J_uv_pose = [∂u/∂δθ, ∂u/∂δp] (2 × 6).
// Returns false when the point is not in front of the camera.
template <typename T>
bool projectWithPoseJacobian(const CameraIntrinsics& intr, const SO3<T>& R_world_imu,
                             const Eigen::Matrix<T, 3, 1>& p_world_imu, const SE3d& T_cam_imu,
                             const Eigen::Vector3d& p_world, Eigen::Matrix<T, 2, 1>* uv,
                             Eigen::Matrix<T, 2, 6>* J_uv_pose = nullptr,
                             Eigen::Matrix<T, 3, 1>* p_cam_out = nullptr) {
  const Eigen::Matrix<T, 3, 3> Rt = R_world_imu.inverse().matrix();
  const Eigen::Matrix<T, 3, 1> p_imu = Rt * (p_world.cast<T>() - p_world_imu);
  const Eigen::Matrix<T, 3, 3> R_ci = T_cam_imu.so3().matrix().cast<T>();
  const Eigen::Matrix<T, 3, 1> p_cam = R_ci * p_imu + T_cam_imu.translation().cast<T>();
  if (p_cam_out) *p_cam_out = p_cam;
  Eigen::Matrix<T, 2, 3> J_uv_p;
  if (!project(intr, p_cam, uv, J_uv_pose ? &J_uv_p : nullptr)) return false;
  if (J_uv_pose) {
    const Eigen::Matrix<T, 2, 3> JR = J_uv_p * R_ci;
    J_uv_pose->template leftCols<3>() = JR * SO3<T>::hat(p_imu);
    J_uv_pose->template rightCols<3>() = -JR * Rt;
  }
  return true;
}

// One patch's residuals (Eq. V2) as a functor. Holds pointers: the image, reference values and
// intrinsics must outlive it.
class PatchResidual {
 public:
  PatchResidual(const ImageF* image, const CameraIntrinsics* level_intrinsics, const SE3d& T_cam_imu,
                const Eigen::Vector3d& p_world, const float* reference, int patch_size,
                const Eigen::Matrix2d& A_cur_ref, double alpha = 1.0, double beta = 0.0)
      : image_(image),
        intr_(level_intrinsics),
        T_cam_imu_(T_cam_imu),
        p_world_(p_world),
        ref_(reference),
        size_(patch_size),
        A_(A_cur_ref),
        alpha_(alpha),
        beta_(beta) {}

  int numResiduals() const { return size_ * size_; }

  // r (numResiduals values) at the pose (R_world_imu, p_world_imu), any scalar. False when the
  // point does not project or a pixel of the patch falls outside the image.
  template <typename T>
  bool operator()(const SO3<T>& R_world_imu, const Eigen::Matrix<T, 3, 1>& p_world_imu,
                  T* residuals) const {
    Eigen::Matrix<T, 2, 1> uv;
    if (!projectWithPoseJacobian<T>(*intr_, R_world_imu, p_world_imu, T_cam_imu_, p_world_, &uv))
      return false;
    for (int k = 0; k < numResiduals(); ++k) {
      const Eigen::Vector2d d = A_ * patchOffset(k, size_);
      T value;
      if (!sampleBilinear<T>(*image_, uv.x() + T(d.x()), uv.y() + T(d.y()), &value)) return false;
      residuals[k] = value - (T(alpha_) * T(ref_[k]) + T(beta_));
    }
    return true;
  }

  // Double with the analytic Jacobian (Eq. V3): J_r_pose is numResiduals × 6, [δθ, δp] columns.
  template <typename JacobianOut>
  bool evaluate(const SO3d& R_world_imu, const Eigen::Vector3d& p_world_imu, double* residuals,
                JacobianOut* J_r_pose) const {
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, 6> J_uv_pose;
    if (!projectWithPoseJacobian<double>(*intr_, R_world_imu, p_world_imu, T_cam_imu_, p_world_,
                                         &uv, &J_uv_pose))
      return false;
    for (int k = 0; k < numResiduals(); ++k) {
      const Eigen::Vector2d u = uv + A_ * patchOffset(k, size_);
      double value;
      Eigen::Vector2d g;
      if (!sampleBilinear<double>(*image_, u.x(), u.y(), &value, &g)) return false;
      residuals[k] = value - (alpha_ * ref_[k] + beta_);
      if (J_r_pose) J_r_pose->row(k) = g.transpose() * J_uv_pose;
    }
    return true;
  }

 private:
  const ImageF* image_;
  const CameraIntrinsics* intr_;
  SE3d T_cam_imu_;
  Eigen::Vector3d p_world_;
  const float* ref_;
  int size_;
  Eigen::Matrix2d A_;
  double alpha_, beta_;
};

}  // namespace lvi::vision
