// SE3Manifold: the ceres::Manifold of an SE(3) pose stored as the 7-vector [qx qy qz qw tx ty tz]
// (lvi::SE3::fromArray / toArray), with the library's conventions (docs/conventions.md):
// rotation-first tangent δ = [ω; v] and right perturbation  x ⊞ δ = X · Exp(δ),
// y ⊟ x = Log(X⁻¹ · Y).
//
// Ambient Jacobians of our analytic cost functions. Ceres multiplies the Jacobian a cost function
// reports w.r.t. the 7-vector by PlusJacobian(x) (7x6) to get the Jacobian w.r.t. δ. Our factors
// compute J_r_δ (rows x 6) analytically and report  J_r_x = J_r_δ · P⁺(x), where P⁺ is the
// pseudo-inverse of PlusJacobian. With a unit quaternion P⁺·P = I₆ exactly, so Ceres recovers
// J_r_δ exactly (no approximation); P⁺ is also MinusJacobian(x). See docs/backend.md.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <ceres/manifold.h>

namespace lvi::backend {

class SE3Manifold final : public ceres::Manifold {
 public:
  static constexpr int kAmbientSize = 7;
  static constexpr int kTangentSize = 6;

  int AmbientSize() const override { return kAmbientSize; }
  int TangentSize() const override { return kTangentSize; }
  // x ⊞ δ = X · Exp(δ). Returns false (Ceres rejects the step) when the result is not finite.
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  // ∂(x ⊞ δ)/∂δ at δ = 0, 7x6 row-major: blockdiag(½ [qw I + [qv]×; −qvᵀ], R).
  bool PlusJacobian(const double* x, double* jacobian) const override;
  // y ⊟ x = Log(X⁻¹ · Y).
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  // ∂(y ⊟ x)/∂y at y = x, 6x7 row-major: blockdiag(2 [qw I − [qv]×, −qv], Rᵀ) = PlusJacobian⁺.
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// PlanarSE3Manifold: the same 7-vector, moving only in its own horizontal plane — tangent
// δ = [ω_z, v_x, v_y] mapped to [0, 0, ω_z, v_x, v_y, 0] of SE3Manifold (right perturbation).
// For a pose whose rotation is about z alone (roll = pitch = 0), every step keeps roll, pitch
// and z exactly as they are: the "held" coordinates of a 2D graph lifted to SE(3) are held by
// the parametrisation instead of by large information, and the normal equations shrink from
// 6 to 3 unknowns per pose (about 8× less Cholesky work). docs/backend.md measures it.
class PlanarSE3Manifold final : public ceres::Manifold {
 public:
  static constexpr int kAmbientSize = 7;
  static constexpr int kTangentSize = 3;

  int AmbientSize() const override { return kAmbientSize; }
  int TangentSize() const override { return kTangentSize; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  // Columns ω_z, v_x, v_y of SE3Manifold::PlusJacobian (7x3 row-major).
  bool PlusJacobian(const double* x, double* jacobian) const override;
  // The [ω_z, v_x, v_y] components of Log(X⁻¹ · Y).
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  // Rows ω_z, v_x, v_y of SE3Manifold::MinusJacobian (3x7 row-major).
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// P⁺(x): the 6x7 pseudo-inverse of PlusJacobian(x) (= MinusJacobian(x)).
Eigen::Matrix<double, 6, 7> plusJacobianPseudoInverse(const double* x);

// Writes J_r_x = J_r_δ · P⁺(x) into a row-major rows x 7 array (Ceres' jacobian layout).
template <int kRows>
inline void liftTangentJacobian(const double* x, const Eigen::Matrix<double, kRows, 6>& J_r_delta,
                                double* J_r_x) {
  Eigen::Map<Eigen::Matrix<double, kRows, 7, (kRows == 1 ? Eigen::ColMajor : Eigen::RowMajor)>>
      out(J_r_x);
  // Rotation part: J_ω · 2 [qw I − [qv]×, −qv]; translation part: J_v · Rᵀ.
  const double qx = x[0], qy = x[1], qz = x[2], qw = x[3];
  Eigen::Matrix<double, 3, 4> Pq;
  Pq << 2 * qw, 2 * qz, -2 * qy, -2 * qx,  //
      -2 * qz, 2 * qw, 2 * qx, -2 * qy,    //
      2 * qy, -2 * qx, 2 * qw, -2 * qz;
  const Eigen::Quaterniond q(qw, qx, qy, qz);
  out.template leftCols<4>().noalias() = J_r_delta.template leftCols<3>() * Pq;
  out.template rightCols<3>().noalias() =
      J_r_delta.template rightCols<3>() * q.toRotationMatrix().transpose();
}

}  // namespace lvi::backend
