// Point-to-plane measurement (the paper's Eq. 1) with the LiDAR–IMU extrinsic in the filter state,
// for online extrinsic estimation (LioConfig::estimate_extrinsic, docs/lio.md).
//
//   p_imu = R_imu_lidar p_lidar + t_imu_lidar,   p_world = R_world_imu p_imu + p_world_imu,
//   r = nᵀ (p_world − q_world)                                                  [m]
//
// Right perturbations of both rotations, additive positions (the ManifoldState convention):
//   ∂r/∂δθ_world_imu = −nᵀ R_world_imu ⌊p_imu⌋ₓ           ∂r/∂δp_world_imu = nᵀ
//   ∂r/∂δθ_imu_lidar = −nᵀ R_world_imu R_imu_lidar ⌊p_lidar⌋ₓ
//   ∂r/∂δt_imu_lidar = nᵀ R_world_imu
// (the rotation row is the SE(3) extrinsic Jacobian's of point_to_plane.hpp; the translation row
// differs from it because here t_imu_lidar is perturbed additively, not as SE(3)).
#pragma once

#include <cstddef>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/se3.hpp"
#include "lvi/core/so3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/filter/measurement.hpp"
#include "lvi/imu/nav_state.hpp"
#include "lvi/lidar/scan_to_map.hpp"
#include "lvi/lidar/voxel_map.hpp"

namespace lvi {

// r and its four 1 × 3 Jacobian rows (any may be null), in double.
inline double pointToPlaneWithExtrinsic(const SO3d& R_world_imu, const Eigen::Vector3d& p_world_imu,
                                        const SO3d& R_imu_lidar, const Eigen::Vector3d& t_imu_lidar,
                                        const Eigen::Vector3d& p_lidar, const Eigen::Vector3d& n_world,
                                        const Eigen::Vector3d& q_world,
                                        Eigen::Matrix<double, 1, 3>* J_r_R_world_imu,
                                        Eigen::Matrix<double, 1, 3>* J_r_p_world_imu,
                                        Eigen::Matrix<double, 1, 3>* J_r_R_imu_lidar,
                                        Eigen::Matrix<double, 1, 3>* J_r_t_imu_lidar) {
  const Eigen::Matrix3d R_wi = R_world_imu.matrix();
  const Eigen::Matrix3d R_il = R_imu_lidar.matrix();
  const Eigen::Vector3d p_imu = R_il * p_lidar + t_imu_lidar;
  const Eigen::Matrix<double, 1, 3> nR = n_world.transpose() * R_wi;
  if (J_r_R_world_imu) *J_r_R_world_imu = -nR * SO3d::hat(p_imu);
  if (J_r_p_world_imu) *J_r_p_world_imu = n_world.transpose();
  if (J_r_R_imu_lidar) *J_r_R_imu_lidar = -(nR * R_il) * SO3d::hat(p_lidar);
  if (J_r_t_imu_lidar) *J_r_t_imu_lidar = nR;
  return n_world.dot(R_wi * p_imu + p_world_imu - q_world);
}

// The filter's measurement model (NormalEquations form) on a state with the components
// imu::tag::R_world_imu, p_world_imu, R_imu_lidar, t_imu_lidar (e.g. imu::NavStateWithExtrinsics).
// Association (associatePlanes at T_world_imu · T_imu_lidar of the iterate) is redone when the
// LiDAR pose moved more than ScanToMapConfig::reassociate_* since the last search. Holds
// references to map and points: they must outlive the model.
template <typename State>
class PointToPlaneExtrinsicMeasurement {
 public:
  static constexpr int N = State::kDoF;

  PointToPlaneExtrinsicMeasurement(const VoxelMap& map, const std::vector<Eigen::Vector3d>& points_lidar,
                                   const ScanToMapConfig& config)
      : map_(map), points_(points_lidar), config_(config) {}

  Status accumulate(const State& x, NormalEquations<N>& out) {
    const SO3d& R_wi = x.template get<imu::tag::R_world_imu>();
    const Eigen::Vector3d& p_wi = x.template get<imu::tag::p_world_imu>();
    const SO3d& R_il = x.template get<imu::tag::R_imu_lidar>();
    const Eigen::Vector3d& t_il = x.template get<imu::tag::t_imu_lidar>();
    const SE3d T_world_lidar = SE3d(R_wi, p_wi) * SE3d(R_il, t_il);
    if (!T_world_lidar.isFinite())
      return Status::NumericalError("PointToPlaneExtrinsicMeasurement: non-finite pose");
    const bool reuse =
        associated_ &&
        (T_world_lidar.translation() - T_associated_.translation()).norm() <
            config_.reassociate_translation &&
        T_world_lidar.so3().minus(T_associated_.so3()).norm() < config_.reassociate_rotation;
    if (!reuse) {
      associatePlanes(map_, points_, T_world_lidar, config_, &matches_, &stats_);
      T_associated_ = T_world_lidar;
      associated_ = true;
      ++num_associations_;
    }
    // Local 12 × 12 system over [δθ_wi, δp_wi, δθ_il, δt_il], scattered into the state.
    Eigen::Matrix<double, 12, 12> A = Eigen::Matrix<double, 12, 12>::Zero();
    Eigen::Matrix<double, 12, 1> b = Eigen::Matrix<double, 12, 1>::Zero();
    Eigen::Matrix<double, 1, 12> J;
    Eigen::Matrix<double, 1, 3> J0, J1, J2, J3;
    double chi2 = 0.0;
    for (const PlaneCorrespondence& c : matches_) {
      const double r = pointToPlaneWithExtrinsic(R_wi, p_wi, R_il, t_il, points_[c.index], c.n_world,
                                                 c.q_world, &J0, &J1, &J2, &J3);
      J << J0, J1, J2, J3;
      const double w = 1.0 / c.variance;
      A.noalias() += (w * J.transpose()) * J;
      b.noalias() += (w * r) * J.transpose();
      chi2 += w * r * r;
    }
    const int idx[4] = {State::template offset<imu::tag::R_world_imu>(),
                        State::template offset<imu::tag::p_world_imu>(),
                        State::template offset<imu::tag::R_imu_lidar>(),
                        State::template offset<imu::tag::t_imu_lidar>()};
    for (int bi = 0; bi < 4; ++bi) {
      out.HtRinvr.template segment<3>(idx[bi]) += b.template segment<3>(3 * bi);
      for (int bj = 0; bj < 4; ++bj)
        out.HtRinvH.template block<3, 3>(idx[bi], idx[bj]) += A.template block<3, 3>(3 * bi, 3 * bj);
    }
    out.chi2 += chi2;
    out.num_residuals += static_cast<Eigen::Index>(matches_.size());
    return Status::Ok();
  }

  const AssociationStats& stats() const { return stats_; }
  const std::vector<PlaneCorrespondence>& correspondences() const { return matches_; }
  int numAssociations() const { return num_associations_; }

 private:
  const VoxelMap& map_;
  const std::vector<Eigen::Vector3d>& points_;
  ScanToMapConfig config_;
  std::vector<PlaneCorrespondence> matches_;
  AssociationStats stats_;
  SE3d T_associated_;
  bool associated_ = false;
  int num_associations_ = 0;
};

}  // namespace lvi
