#include "lvi/backend/se3_manifold.hpp"

#include <Eigen/Geometry>

#include "lvi/core/se3.hpp"

namespace lvi::backend {

bool SE3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const SE3d X = SE3d::fromArray(x);
  const SE3d::Tangent d = Eigen::Map<const SE3d::Tangent>(delta);
  const SE3d Y = X.plus(d);
  Y.toArray(x_plus_delta);
  return Eigen::Map<const Eigen::Matrix<double, 7, 1>>(x_plus_delta).allFinite();
}

bool SE3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 7, 6, Eigen::RowMajor>> J(jacobian);
  const double qx = x[0], qy = x[1], qz = x[2], qw = x[3];
  J.setZero();
  // d(q ⊗ [ω/2; 1])/dω, rows (x, y, z, w).
  J.block<4, 3>(0, 0) << qw, -qz, qy,  //
      qz, qw, -qx,                     //
      -qy, qx, qw,                     //
      -qx, -qy, -qz;
  J.block<4, 3>(0, 0) *= 0.5;
  // d(t + R·Jl(ω)·v)/dv at 0 = R.
  J.block<3, 3>(4, 3) = Eigen::Quaterniond(qw, qx, qy, qz).normalized().toRotationMatrix();
  return true;
}

bool SE3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  const SE3d X = SE3d::fromArray(x);
  const SE3d Y = SE3d::fromArray(y);
  Eigen::Map<SE3d::Tangent> out(y_minus_x);
  out = Y.minus(X);
  return out.allFinite();
}

bool SE3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobian);
  J = plusJacobianPseudoInverse(x);
  return true;
}

namespace {
constexpr int kPlanarRows[3] = {2, 3, 4};  // ω_z, v_x, v_y in [ω; v]
}  // namespace

bool PlanarSE3Manifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  SE3d::Tangent d = SE3d::Tangent::Zero();
  for (int k = 0; k < 3; ++k) d[kPlanarRows[k]] = delta[k];
  return SE3Manifold().Plus(x, d.data(), x_plus_delta);
}

bool PlanarSE3Manifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Matrix<double, 7, 6, Eigen::RowMajor> J6;
  SE3Manifold().PlusJacobian(x, J6.data());
  Eigen::Map<Eigen::Matrix<double, 7, 3, Eigen::RowMajor>> J(jacobian);
  for (int k = 0; k < 3; ++k) J.col(k) = J6.col(kPlanarRows[k]);
  return true;
}

bool PlanarSE3Manifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  SE3d::Tangent d;
  if (!SE3Manifold().Minus(y, x, d.data())) return false;
  for (int k = 0; k < 3; ++k) y_minus_x[k] = d[kPlanarRows[k]];
  return true;
}

bool PlanarSE3Manifold::MinusJacobian(const double* x, double* jacobian) const {
  const Eigen::Matrix<double, 6, 7> P = plusJacobianPseudoInverse(x);
  Eigen::Map<Eigen::Matrix<double, 3, 7, Eigen::RowMajor>> J(jacobian);
  for (int k = 0; k < 3; ++k) J.row(k) = P.row(kPlanarRows[k]);
  return true;
}

Eigen::Matrix<double, 6, 7> plusJacobianPseudoInverse(const double* x) {
  Eigen::Matrix<double, 6, 7, Eigen::RowMajor> P;
  liftTangentJacobian<6>(x, Eigen::Matrix<double, 6, 6>::Identity(), P.data());
  return P;
}

}  // namespace lvi::backend
