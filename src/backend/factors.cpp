// Analytic Evaluate() of the pose-graph factors. Each computes the Jacobian w.r.t. the right
// perturbation δ = [ω; v] and lifts it to the 7-vector block with liftTangentJacobian.
#include <cmath>

#include <Eigen/Geometry>

#include "lvi/backend/between_factor.hpp"
#include "lvi/backend/chordal_between_factor.hpp"
#include "lvi/backend/pose_prior_factor.hpp"
#include "lvi/backend/position_prior_factor.hpp"
#include "lvi/backend/se3_manifold.hpp"

namespace lvi::backend {
namespace {

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return W;
}

// Jr⁻¹(ξ) of SE(3), tangent ξ = [ω; v]. For ‖ξ‖ < 0.05 the Bernoulli series
// Jr⁻¹ = I + ½ad_ξ + (1/12)ad_ξ² − (1/720)ad_ξ⁴ + (1/30240)ad_ξ⁶ … truncated after ad⁴ (odd terms
// above 1 vanish; the error is ≲ (√2‖ξ‖)⁶/30240 < 5e-12), with ad_ξ = [[ω^, 0], [v^, ω^]], so
// ad² = [[A, 0], [C, A]] (A = W², C = VW + WV) and ad⁴ = [[A², 0], [CA + AC, A²]]: six 3×3
// products instead of the closed form's trigonometry. Larger residuals use the closed form.
Matrix6d rightJacobianInverseFast(const Vector6d& xi) {
  if (xi.squaredNorm() >= 0.05 * 0.05) return SE3d::rightJacobianInverse(xi);
  const Eigen::Matrix3d W = hat(xi.head<3>()), V = hat(xi.tail<3>());
  const Eigen::Matrix3d A = W * W, C = V * W + W * V;
  const Eigen::Matrix3d A2 = A * A, C2 = C * A + A * C;
  const Eigen::Matrix3d D = Eigen::Matrix3d::Identity() + 0.5 * W + (1.0 / 12.0) * A - (1.0 / 720.0) * A2;
  Matrix6d J;
  J.topLeftCorner<3, 3>() = D;
  J.topRightCorner<3, 3>().setZero();
  J.bottomLeftCorner<3, 3>() = 0.5 * V + (1.0 / 12.0) * C - (1.0 / 720.0) * C2;
  J.bottomRightCorner<3, 3>() = D;
  return J;
}

}  // namespace

// 2 [qw I − [qv]×, −qv] (3×4): the rotation rows of P⁺ (se3_manifold.hpp) at x = [qx qy qz qw …].
static Eigen::Matrix<double, 3, 4> quaternionLift(const double* x) {
  const double qx = x[0], qy = x[1], qz = x[2], qw = x[3];
  Eigen::Matrix<double, 3, 4> Pq;
  Pq << 2 * qw, 2 * qz, -2 * qy, -2 * qx,  //
      -2 * qz, 2 * qw, 2 * qx, -2 * qy,    //
      2 * qy, -2 * qx, 2 * qw, -2 * qz;
  return Pq;
}

// ξ = Log(E) of E = (q, t), q a unit quaternion, with one atan2 and no other trigonometry:
// ω = (θ/s)·u, θ = 2·atan2(s, w), s = ‖u‖ (sign chosen so that w ≥ 0), and
// v = Jl⁻¹(ω)·t = t − ½ ω×t + d·ω×(ω×t), d = 1/θ² − cot(θ/2)/(2θ) = 1/θ² − w/(2θs)
// (cot(θ/2) = w/s). Small angles (s² < 1e-4, θ < 0.02) take SO3::log and the series of d.
// Equal to SE3::log() (tested against it through the factor tests).
static Vector6d se3LogFast(const Eigen::Quaterniond& q, const Eigen::Vector3d& t) {
  double w = q.w();
  Eigen::Vector3d u = q.vec();
  if (w < 0.0) {
    w = -w;
    u = -u;
  }
  const double s2 = u.squaredNorm();
  Eigen::Vector3d omega;
  double d;
  if (s2 < 1e-4) {
    omega = SO3d(q).log();
    const double t2 = omega.squaredNorm();
    d = 1.0 / 12.0 + t2 * (1.0 / 720.0 + t2 * (1.0 / 30240.0 + t2 * (1.0 / 1209600.0)));
  } else {
    const double s = std::sqrt(s2);
    const double theta = 2.0 * std::atan2(s, w);
    omega = (theta / s) * u;
    d = 1.0 / (theta * theta) - w / (2.0 * theta * s);
  }
  const Eigen::Vector3d wt = omega.cross(t);
  Vector6d xi;
  xi.head<3>() = omega;
  xi.tail<3>() = t - 0.5 * wt + d * omega.cross(wt);
  return xi;
}

bool BetweenFactor::Evaluate(double const* const* parameters, double* residuals,
                             double** jacobians) const {
  const double* a = parameters[0];
  const double* b = parameters[1];
  // Quaternions normalised as SE3::fromArray does.
  const Eigen::Quaterniond q_i = Eigen::Quaterniond(a[3], a[0], a[1], a[2]).normalized();
  const Eigen::Quaterniond q_j = Eigen::Quaterniond(b[3], b[0], b[1], b[2]).normalized();
  const Eigen::Vector3d t_i(a[4], a[5], a[6]), t_j(b[4], b[5], b[6]);
  // T_i_j = X_i⁻¹ X_j (estimated relative pose); E = T̃_i_j⁻¹ · T_i_j.
  const Eigen::Quaterniond q_i_inv = q_i.conjugate();
  const Eigen::Quaterniond q_ij = q_i_inv * q_j;
  const Eigen::Vector3d t_ij = q_i_inv * (t_j - t_i);
  const Vector6d xi = se3LogFast(q_ji_measured_ * q_ij, R_ji_measured_ * t_ij + t_ji_measured_);
  Eigen::Map<Vector6d> r(residuals);
  r = sqrt_information_ * xi;
  if (!r.allFinite()) return false;
  if (jacobians == nullptr) return true;
  // UJ = U·Jr⁻¹(ξ) = [A | B] (rotation | translation columns) is J_r_j over δ_j. With
  // Ad(X_j⁻¹X_i) = [[R_ji, 0], [t_ji^ R_ji, R_ji]], J_r_i = −UJ·Ad = −[(A + B t_ji^) R_ji | B R_ji].
  // Lifted by P⁺ (liftTangentJacobian): translation columns B R_jᵀ for j and −B R_ji R_iᵀ = −B R_jᵀ
  // for i (one product for both); rotation columns ·quaternionLift.
  const Matrix6d UJ = sqrt_information_ * rightJacobianInverseFast(xi);
  const Eigen::Matrix<double, 6, 3> J_v = UJ.rightCols<3>() * q_j.toRotationMatrix().transpose();
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[1]);
    J.leftCols<4>().noalias() = UJ.leftCols<3>() * quaternionLift(parameters[1]);
    J.rightCols<3>() = J_v;
  }
  if (jacobians[0] != nullptr) {
    const Eigen::Matrix3d R_ji = q_ij.toRotationMatrix().transpose();
    const Eigen::Vector3d t_ji = -(R_ji * t_ij);
    const Eigen::Matrix<double, 6, 3> J_w = -(UJ.leftCols<3>() + UJ.rightCols<3>() * hat(t_ji)) * R_ji;
    Eigen::Map<Eigen::Matrix<double, 6, 7, Eigen::RowMajor>> J(jacobians[0]);
    J.leftCols<4>().noalias() = J_w * quaternionLift(parameters[0]);
    J.rightCols<3>() = -J_v;
  }
  return true;
}

bool PosePriorFactor::Evaluate(double const* const* parameters, double* residuals,
                               double** jacobians) const {
  const SE3d X = SE3d::fromArray(parameters[0]);
  const Vector6d xi = (T_prior_inverse_ * X).log();
  Eigen::Map<Vector6d> r(residuals);
  r = sqrt_information_ * xi;
  if (!r.allFinite()) return false;
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    const Matrix6d J = sqrt_information_ * SE3d::rightJacobianInverse(xi);
    liftTangentJacobian<6>(parameters[0], J, jacobians[0]);
  }
  return true;
}

bool PositionPriorFactor::Evaluate(double const* const* parameters, double* residuals,
                                   double** jacobians) const {
  const double* x = parameters[0];
  const Eigen::Vector3d t(x[4], x[5], x[6]);
  Eigen::Map<Eigen::Vector3d> r(residuals);
  r = sqrt_information_ * (t - p_world_);
  if (!r.allFinite()) return false;
  if (jacobians != nullptr && jacobians[0] != nullptr) {
    // J_r_δ = [0, U R] lifted by P⁺ = blockdiag(·, Rᵀ) gives [0, U] exactly.
    Eigen::Map<Eigen::Matrix<double, 3, 7, Eigen::RowMajor>> J(jacobians[0]);
    J.leftCols<4>().setZero();
    J.rightCols<3>() = sqrt_information_;
  }
  return true;
}

ChordalBetweenFactor::ChordalBetweenFactor(const SE3d& T_i_j, double kappa, double tau)
    : R_i_j_(T_i_j.rotationMatrix()),
      t_i_j_(T_i_j.translation()),
      sqrt_kappa_(std::sqrt(kappa)),
      sqrt_tau_(std::sqrt(tau)) {}

bool ChordalBetweenFactor::Evaluate(double const* const* parameters, double* residuals,
                                    double** jacobians) const {
  const double* xi = parameters[0];
  const double* xj = parameters[1];
  const Eigen::Matrix3d R_i = Eigen::Quaterniond(xi[3], xi[0], xi[1], xi[2]).normalized().toRotationMatrix();
  const Eigen::Matrix3d R_j = Eigen::Quaterniond(xj[3], xj[0], xj[1], xj[2]).normalized().toRotationMatrix();
  const Eigen::Vector3d t_i(xi[4], xi[5], xi[6]);
  const Eigen::Vector3d t_j(xj[4], xj[5], xj[6]);
  const Eigen::Matrix3d R_i_meas = R_i * R_i_j_;
  Eigen::Map<Eigen::Matrix<double, 12, 1>> r(residuals);
  for (int c = 0; c < 3; ++c) r.segment<3>(3 * c) = sqrt_kappa_ * (R_j.col(c) - R_i_meas.col(c));
  r.tail<3>() = sqrt_tau_ * (t_j - t_i - R_i * t_i_j_);
  if (!r.allFinite()) return false;
  if (jacobians == nullptr) return true;
  if (jacobians[0] != nullptr) {
    Eigen::Matrix<double, 12, 6> J = Eigen::Matrix<double, 12, 6>::Zero();
    for (int c = 0; c < 3; ++c) {
      J.block<3, 3>(3 * c, 0) = sqrt_kappa_ * R_i * hat(R_i_j_.col(c));
    }
    J.block<3, 3>(9, 0) = sqrt_tau_ * R_i * hat(t_i_j_);
    J.block<3, 3>(9, 3) = -sqrt_tau_ * R_i;
    liftTangentJacobian<12>(xi, J, jacobians[0]);
  }
  if (jacobians[1] != nullptr) {
    Eigen::Matrix<double, 12, 6> J = Eigen::Matrix<double, 12, 6>::Zero();
    for (int c = 0; c < 3; ++c) {
      J.block<3, 3>(3 * c, 0) = -sqrt_kappa_ * R_j * hat(Eigen::Vector3d::Unit(c));
    }
    J.block<3, 3>(9, 3) = sqrt_tau_ * R_j;
    liftTangentJacobian<12>(xj, J, jacobians[1]);
  }
  return true;
}

}  // namespace lvi::backend
