// ImuCostFunction: lvi::imu::ImuFactor (the preintegrated IMU residual, 15-dim, whitened, with
// analytic Jacobians) as a Ceres cost function over four parameter blocks:
//   pose_i   [qx qy qz qw px py pz]  (7) — give it SE3Manifold (the same block as the pose graph's)
//   motion_i [v_world (3), b_g (3), b_a (3)]  (9, Euclidean)
//   pose_j, motion_j.
// ImuFactor reports the true derivative w.r.t. the raw 7-vector (the normalised quaternion's
// derivative), so Ceres' product with SE3Manifold::PlusJacobian gives the right-perturbation
// Jacobian [ω; v] (v in the body frame) exactly; tests/backend/test_backend_imu_cost.cpp checks
// it against numeric differences of r(x ⊞ δ).
//
// Header-only; lvi::backend links lvi::imu (PoseGraph::addImuFactor builds these).
#pragma once

#include <utility>

#include <ceres/sized_cost_function.h>

#include "lvi/imu/imu_factor.hpp"

namespace lvi::backend {

class ImuCostFunction final : public ceres::SizedCostFunction<15, 7, 9, 7, 9> {
 public:
  explicit ImuCostFunction(imu::ImuFactor factor) : factor_(std::move(factor)) {}

  // kNumericalError / kFailedPrecondition as imu::ImuFactor::create.
  static Expected<ImuCostFunction*> create(const imu::PreintegratedImu& pim) {
    auto f = imu::ImuFactor::create(pim);
    if (!f.ok()) return f.status();
    return new ImuCostFunction(std::move(*f));
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    return factor_.evaluate(parameters, residuals, jacobians);
  }

  const imu::ImuFactor& factor() const { return factor_; }

 private:
  imu::ImuFactor factor_;
};

}  // namespace lvi::backend
