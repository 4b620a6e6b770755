// Scan-to-map point-to-plane measurements (the paper's Eq. 1) for lvi::IteratedKalmanFilter:
// each scan point, mapped to the world with the current linearisation point, is associated with
// a plane fitted to its k nearest map points (VoxelMap + fitPlane), and contributes
//   r = nᵀ(T_world_imu · T_imu_lidar · p_lidar − q),  H = [∂r/∂R_world_imu, ∂r/∂p_world_imu]
// to the normal equations (HᵀR⁻¹H, HᵀR⁻¹r): 100k points never form a dense H.
// Association is redone at every filter iteration (the iterated filter's re-linearisation).
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/filter/measurement.hpp"
#include "lvi/lidar/plane_fit.hpp"
#include "lvi/lidar/point_to_plane.hpp"
#include "lvi/lidar/voxel_map.hpp"

namespace lvi {

struct ScanToMapConfig {
  int num_neighbours = 5;              // k of the k-NN plane fit (3..32)
  double max_neighbour_distance = 1.0; // [m] neighbours further than this are not used; keep it
                                       // ≤ neighbour_layers · voxel_size for an exact search
  PlaneFitConfig plane;                // fitness test of the local plane
  double max_residual = 0.5;           // [m] |r| above this: not associated (outlier)
  double point_sigma = 0.05;           // [m] residual std when range_bearing_noise is off
  bool range_bearing_noise = false;    // per-point σ from range and bearing (pointToPlaneVariance)
  double sigma_range = 0.02;           // [m]
  double sigma_bearing = 0.002;        // [rad]
  double sigma_plane = 0.01;           // [m] plane thickness (range_bearing_noise)
  // Re-association: at each filter iteration the model searches neighbours again unless the
  // pose moved less than both of these since its last search (then it reuses the planes and
  // only re-evaluates residuals and Jacobians). 0 and 0: search at every iteration.
  double reassociate_translation = 0.01;  // [m]
  double reassociate_rotation = 0.002;    // [rad]

  Status validate() const;
};

// One associated point: index into the scan, the plane (world frame) and its noise variance.
struct PlaneCorrespondence {
  std::uint32_t index = 0;
  Eigen::Vector3d n_world = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d q_world = Eigen::Vector3d::Zero();
  double variance = 0.0;  // [m²]
};

struct AssociationStats {
  std::size_t points = 0;
  std::size_t no_neighbours = 0;  // fewer than num_neighbours within max_neighbour_distance
  std::size_t not_planar = 0;     // plane fit failed its fitness test
  std::size_t gated = 0;          // |r| > max_residual
  std::size_t matched = 0;
};

// Associates each of `points_lidar` [m, LiDAR frame] with a map plane for the pose
// T_world_lidar. Deterministic and single-threaded; `out` is cleared and refilled (its capacity
// is reused).
void associatePlanes(const VoxelMap& map, const std::vector<Eigen::Vector3d>& points_lidar,
                     const SE3d& T_world_lidar, const ScanToMapConfig& config,
                     std::vector<PlaneCorrespondence>* out, AssociationStats* stats);

// The filter's measurement model (NormalEquations form). `pose_of(x)` returns T_world_imu of a
// state; `rotation_offset`/`position_offset` are the tangent indices of R_world_imu (right
// perturbation) and p_world_imu (additive) in State. Holds references to map and points: they
// must outlive the model.
template <typename State, typename PoseOf>
class PointToPlaneMeasurement {
 public:
  static constexpr int N = State::kDoF;

  PointToPlaneMeasurement(const VoxelMap& map, const std::vector<Eigen::Vector3d>& points_lidar,
                          const SE3d& T_imu_lidar, const ScanToMapConfig& config, PoseOf pose_of,
                          int rotation_offset, int position_offset)
      : map_(map),
        points_(points_lidar),
        T_imu_lidar_(T_imu_lidar),
        config_(config),
        pose_of_(std::move(pose_of)),
        rot_(rotation_offset),
        pos_(position_offset) {
    LVI_ASSERT(rot_ >= 0 && rot_ + 3 <= N && pos_ >= 0 && pos_ + 3 <= N,
               "PointToPlaneMeasurement: pose offsets outside the state");
  }

  Status accumulate(const State& x, NormalEquations<N>& out) {
    const SE3d T_world_imu = pose_of_(x);
    if (!T_world_imu.isFinite())
      return Status::NumericalError("PointToPlaneMeasurement: non-finite pose");
    const bool reuse =
        associated_ &&
        (T_world_imu.translation() - T_associated_.translation()).norm() <
            config_.reassociate_translation &&
        T_world_imu.so3().minus(T_associated_.so3()).norm() < config_.reassociate_rotation;
    if (!reuse) {
      associatePlanes(map_, points_, T_world_imu * T_imu_lidar_, config_, &matches_, &stats_);
      T_associated_ = T_world_imu;
      associated_ = true;
      ++num_associations_;
      // The matched points in the IMU frame (fixed across iterations).
      const Eigen::Matrix3d R_il = T_imu_lidar_.rotationMatrix();
      const Eigen::Vector3d t_il = T_imu_lidar_.translation();
      points_imu_.resize(matches_.size());
      for (std::size_t m = 0; m < matches_.size(); ++m)
        points_imu_[m] = R_il * points_[matches_[m].index] + t_il;
    }
    // Accumulate the 6 × 6 pose block locally, then scatter it into the state's tangent. The
    // residual and Jacobian of PointToPlaneResidual::evaluate (Eq. 1), written out with the
    // pose's matrix computed once: r = nᵀ(R p_imu + p − q), ∂r/∂R = −nᵀR⌊p_imu⌋ₓ =
    // (p_imu × Rᵀn)ᵀ, ∂r/∂p = nᵀ.
    const Eigen::Matrix3d R_wi = T_world_imu.so3().matrix();
    const Eigen::Vector3d p_wi = T_world_imu.translation();
    Eigen::Matrix<double, 6, 6> A = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    double chi2 = 0.0;
    Eigen::Matrix<double, 6, 1> J;  // (∂r/∂[δθ; δp])ᵀ
    for (std::size_t m = 0; m < matches_.size(); ++m) {
      const PlaneCorrespondence& c = matches_[m];
      const Eigen::Vector3d& p_imu = points_imu_[m];
      const double r = c.n_world.dot(R_wi * p_imu + p_wi - c.q_world);
      J.template head<3>() = p_imu.cross(R_wi.transpose() * c.n_world);
      J.template tail<3>() = c.n_world;
      const double w = 1.0 / c.variance;
      A.noalias() += (w * J) * J.transpose();
      b.noalias() += (w * r) * J;
      chi2 += w * r * r;
    }
    const int idx[2] = {rot_, pos_};
    for (int bi = 0; bi < 2; ++bi) {
      out.HtRinvr.template segment<3>(idx[bi]) += b.template segment<3>(3 * bi);
      for (int bj = 0; bj < 2; ++bj)
        out.HtRinvH.template block<3, 3>(idx[bi], idx[bj]) +=
            A.template block<3, 3>(3 * bi, 3 * bj);
    }
    out.chi2 += chi2;
    out.num_residuals += static_cast<Eigen::Index>(matches_.size());
    return Status::Ok();
  }

  const AssociationStats& stats() const { return stats_; }
  const std::vector<PlaneCorrespondence>& correspondences() const { return matches_; }
  // How many times neighbours were searched (≤ the filter's iterations).
  int numAssociations() const { return num_associations_; }
  // Forget the planes (the next accumulate() searches again), e.g. after the map changed.
  void invalidate() { associated_ = false; }

 private:
  const VoxelMap& map_;
  const std::vector<Eigen::Vector3d>& points_;
  SE3d T_imu_lidar_;
  ScanToMapConfig config_;
  PoseOf pose_of_;
  int rot_, pos_;
  std::vector<PlaneCorrespondence> matches_;
  std::vector<Eigen::Vector3d> points_imu_;  // T_imu_lidar · p_lidar of each match [m]
  AssociationStats stats_;
  SE3d T_associated_;
  bool associated_ = false;
  int num_associations_ = 0;
};

}  // namespace lvi
