#include "lvi/slam/odometry_information.hpp"

#include <algorithm>

#include <Eigen/Eigenvalues>

namespace lvi::slam {

Matrix6d toSe3Covariance(const Matrix6d& cov_rot_pos, const SE3d& T_world_imu) {
  Matrix6d J = Matrix6d::Identity();
  J.bottomRightCorner<3, 3>() = T_world_imu.rotationMatrix().transpose();
  return J * cov_rot_pos * J.transpose();
}

Matrix6d odometryInformation(const Matrix6d& cov_i_se3, const Matrix6d& cov_j_se3,
                             double min_sigma_rot, double min_sigma_pos) {
  Matrix6d S = cov_j_se3 - cov_i_se3;
  if (!S.allFinite()) S.setZero();
  S = 0.5 * (S + S.transpose());
  // Floor each block's eigenvalues (rotation and translation separately keep the units apart).
  Matrix6d out = Matrix6d::Zero();
  const double floors[2] = {min_sigma_rot * min_sigma_rot, min_sigma_pos * min_sigma_pos};
  for (int b = 0; b < 2; ++b) {
    const Eigen::Matrix3d block = S.block<3, 3>(3 * b, 3 * b);
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(block);
    Eigen::Vector3d ev = es.eigenvalues();
    for (int k = 0; k < 3; ++k) ev[k] = std::max(ev[k], floors[b]);
    const Eigen::Matrix3d V = es.eigenvectors();
    out.block<3, 3>(3 * b, 3 * b) = V * ev.cwiseInverse().asDiagonal() * V.transpose();
  }
  // Cross terms are dropped: the floored block-diagonal form is always positive definite.
  return 0.5 * (out + out.transpose());
}

}  // namespace lvi::slam
