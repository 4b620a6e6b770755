// Information of the odometry factor between consecutive keyframes i → j from the front end's
// pose covariances, which are over [δθ (right, rad); δp (world, m)] (LioFrame::pose_covariance).
//
//   1. each to the SE(3) right tangent [ω; v]: v = R_world_imuᵀ δp, so Σ_se3 = J Σ Jᵀ,
//      J = diag(I, Rᵀ) (the small coupling of the SE(3) tangent's left Jacobian is neglected);
//   2. relative: Σ_ij ≈ Σ_j − Σ_i (the filter's absolute uncertainty grows by what the motion
//      between them added; correlations are not exported), symmetrised;
//   3. eigenvalues floored at σ_rot² (rotation block) / σ_pos² (translation block) so that the
//      result is positive definite, then inverted.
#pragma once

#include <Eigen/Core>

#include "lvi/core/se3.hpp"

namespace lvi::slam {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

// [δθ; δp_world] → [ω; v] covariance at the pose T_world_imu.
Matrix6d toSe3Covariance(const Matrix6d& cov_rot_pos, const SE3d& T_world_imu);

// Information over [ω; v] of T_i_j. Non-finite input gives the floor's information.
Matrix6d odometryInformation(const Matrix6d& cov_i_se3, const Matrix6d& cov_j_se3,
                             double min_sigma_rot, double min_sigma_pos);

}  // namespace lvi::slam
