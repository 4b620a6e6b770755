// Between factor (odometry and loop closures, the paper's Eq. 6–8): a measured relative pose
// T_i_j between two SE(3) poses X_i = T_world_i, X_j = T_world_j, residual
//
//   r = U · Log(T̃_i_j⁻¹ · X_i⁻¹ · X_j)   ∈ R⁶, tangent order [ω; v],
//
// with U the square root of the information (Uᵀ U = Ω, Ω over [ω; v]). A loop factor is the same
// residual with a robust loss (robust_loss.hpp). Analytic Jacobians (right perturbations):
//   J_r_j = U · Jr⁻¹(r),   J_r_i = −U · Jr⁻¹(r) · Ad(X_j⁻¹ X_i),
// reported w.r.t. the 7-vector blocks via liftTangentJacobian (se3_manifold.hpp).
#pragma once

#include <Eigen/Core>
#include <ceres/autodiff_cost_function.h>
#include <ceres/sized_cost_function.h>

#include "lvi/core/se3.hpp"

namespace lvi::backend {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

class BetweenFactor final : public ceres::SizedCostFunction<6, 7, 7> {
 public:
  // sqrt_information: upper-triangular U with Uᵀ U = Ω (see information.hpp).
  BetweenFactor(const SE3d& T_i_j, const Matrix6d& sqrt_information)
      : q_ji_measured_(T_i_j.so3().quaternion().conjugate()),
        R_ji_measured_(q_ji_measured_.toRotationMatrix()),
        t_ji_measured_(-(R_ji_measured_ * T_i_j.translation())),
        sqrt_information_(sqrt_information) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override;

 private:
  // T̃_i_j⁻¹ = (R̃ᵀ, −R̃ᵀt̃) as quaternion, matrix and translation.
  Eigen::Quaterniond q_ji_measured_;
  Eigen::Matrix3d R_ji_measured_;
  Eigen::Vector3d t_ji_measured_;
  Matrix6d sqrt_information_;
};

// The autodiff twin (same residual, templated; used by the tests and as a reference).
struct BetweenResidual {
  BetweenResidual(const SE3d& T_i_j, const Matrix6d& sqrt_information)
      : T_i_j_measured(T_i_j), sqrt_information(sqrt_information) {}

  template <typename T>
  bool operator()(const T* x_i, const T* x_j, T* residual) const {
    const SE3<T> X_i = SE3<T>::fromArray(x_i);
    const SE3<T> X_j = SE3<T>::fromArray(x_j);
    const SE3<T> E = T_i_j_measured.cast<T>().inverse() * (X_i.inverse() * X_j);
    Eigen::Map<Eigen::Matrix<T, 6, 1>> r(residual);
    r = sqrt_information.cast<T>() * E.log();
    return true;
  }

  static ceres::CostFunction* createAutoDiff(const SE3d& T_i_j, const Matrix6d& sqrt_information) {
    return new ceres::AutoDiffCostFunction<BetweenResidual, 6, 7, 7>(
        new BetweenResidual(T_i_j, sqrt_information));
  }

  SE3d T_i_j_measured;
  Matrix6d sqrt_information;
};

}  // namespace lvi::backend
