// Geometric verification of a loop candidate: registers the query keyframe's cloud to the match
// keyframe's, starting from the candidate's guess (T_match_query when the detector has one, else
// the yaw about z), and accepts the pair only when the registration converged with a small
// residual and enough of the query's points found a plane in the match.
//
// Objective (the paper's Eq. 11 with the LIO's point-to-plane term of Eq. 1): over the query's
// downsampled points p (LiDAR frame) and the match's local planes (n, q) fitted by the lidar
// module's kernels (VoxelMap + fitPlane, associatePlanes),
//   f(T) = Σ_planes (nᵀ(T p − q))² + w_edge Σ_edges ‖(I − d dᵀ)(T p_e − c)‖²,
// the edge term (optional) using LOAM edge points (lvi/loop/loam_features.hpp, Eq. 9–10) of both
// clouds and lines (centre c, direction d) fitted to the match's nearest edge points.
// Gauss–Newton with right perturbations T ← T · Exp(δ), δ = [ω; v], in coarse-to-fine stages
// (large neighbourhoods first, so a guess a few metres off still converges).
//
// Outputs (LoopConstraint): T_match_query maps query LiDAR-frame points into the match LiDAR
// frame; fitness = RMS [m] of the inlier point-to-plane residuals; inlier_ratio = inliers /
// query points used; information = JᵀJ / σ̂² (Gauss–Newton Hessian of the final stage scaled by the
// residual variance σ̂² = Σ r² / (N − 6)) times `information_scale`, for the tangent [ω; v] of a
// right perturbation of T_match_query.
#pragma once

#include <string>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/point_cloud.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"
#include "lvi/loop/loam_features.hpp"
#include "lvi/loop/loop_detector.hpp"

namespace lvi::loop {

struct VerificationConfig {
  // Input conditioning.
  double query_voxel_size = 0.5;  // [m] query downsampling grid
  double match_voxel_size = 0.3;  // [m] match downsampling before it enters the voxel maps
  double min_range = 2.0;         // [m] closer points (the vehicle) are ignored in both clouds
  double max_range = 80.0;        // [m] further points are ignored in both clouds
  // Coarse stage: neighbours within coarse_neighbour_distance, residual gate coarse_max_residual.
  double coarse_neighbour_distance = 3.0;  // [m]
  double coarse_max_residual = 1.5;        // [m]
  double coarse_plane_thickness = 0.3;     // [m] largest neighbour distance from the fitted plane
  // Fine stage (and the acceptance tests).
  double fine_neighbour_distance = 1.5;    // [m] (a sparse LiDAR's rings are ~1 m apart at 15 m)
  double fine_max_residual = 0.5;          // [m]
  double fine_plane_thickness = 0.1;       // [m]
  int num_neighbours = 8;                  // k of the plane fits
  // Line-like neighbourhoods (one ring of a sparse LiDAR crossing a wall) give an arbitrary
  // normal: rejected when λ_mid < min_plane_spread · λ_max (scatter eigenvalues).
  double min_plane_spread = 0.02;
  int max_iterations = 30;                 // Gauss–Newton iterations per stage
  double convergence_translation = 1e-3;   // [m] |δv| below this (and |δω| below the next) stops
  double convergence_rotation = 1e-4;      // [rad]
  // Speed (docs/loop_closure.md, "Verification cost"): the coarse stage uses every n-th query
  // point (it only has to bring the guess within the fine stage's reach), and a pair whose inlier
  // ratio after the coarse stage is below early_reject_ratio · min_inlier_ratio is rejected
  // without the fine stage (0: never; wrong places measure ≤ 0.07, true pairs ≥ 0.15).
  int coarse_point_stride = 2;
  double early_reject_ratio = 0.5;
  // Edge term (Eq. 11), in the fine stage.
  bool use_edge_features = true;
  double edge_weight = 1.0;                // y₁ of Eq. 11 relative to the plane term (y₂ = 1)
  double edge_neighbour_distance = 1.0;    // [m] line fits use match edges within this distance
  LoamFeatureConfig loam;                  // edge extraction (β etc.)
  // Acceptance.
  double inlier_distance = 0.2;       // [m] |point-to-plane residual| of an inlier
  double max_fitness = 0.1;           // [m] accept only if RMS of inlier residuals ≤ this
  // Measured (tests/loop/test_verification.cpp): true pairs 0.21–0.31 on the simulator's VLP-16,
  // 0.47–0.52 on KITTI/HDL-32E scans; wrong places ≤ 0.07.
  double min_inlier_ratio = 0.15;     // accept only if inliers / query points ≥ this
  std::size_t min_inliers = 200;      // and at least this many inliers
  // Inliers on non-horizontal surfaces (|n_z| < 0.7 in the match frame: walls, poles, facades)
  // over the query points: the ground alone matches almost anywhere, so a wrong place aligned on
  // the ground only is rejected here.
  // Measured: true pairs ≥ 0.15 (sim and KITTI), wrong places ≤ 0.06.
  double min_structure_ratio = 0.08;
  double max_correction_translation = 10.0;  // [m] reject if registration moved the guess further
  double min_information_eigenvalue = 0.0;   // reject degenerate solutions (0: not tested)
  // Self-similar places (a tunnel, a corridor) align anywhere along their axis: reject when
  // λ_min / λ_max of the information's translation block is below this (0: not tested).
  double min_translation_observability = 0.02;
  double information_scale = 1.0;     // multiplies the information (e.g. < 1 for correlated noise)

  Status validate() const;
};

struct LoopConstraint {
  KeyframeId query_id = 0, match_id = 0;
  SE3d T_match_query;  // maps query LiDAR-frame points into the match LiDAR frame
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Zero();  // [ω; v]
  double fitness = 0;       // [m] RMS of inlier residuals
  double inlier_ratio = 0;  // inliers / query points used
  bool accepted = false;
  std::string reason;       // why accepted or rejected, with the numbers
  // Added fields.
  bool converged = false;
  int iterations = 0;             // Gauss–Newton iterations over all stages
  std::size_t num_inliers = 0;
  std::size_t num_query_points = 0;
  std::size_t num_edge_matches = 0;
  double structure_ratio = 0;     // inliers with |n_z| < 0.7 / query points used
  double translation_observability = 0;  // λ_min / λ_max of the information's translation block
  SE3d T_match_query_initial;     // the guess registration started from
};

class LoopVerifier {
 public:
  static Expected<LoopVerifier> create(const VerificationConfig& config);

  // Registers query onto match from the candidate's guess. Returns a constraint (accepted or not,
  // with the reason); an error status only for unusable input (empty clouds, no point in range,
  // a non-finite guess).
  Expected<LoopConstraint> verify(const PointCloud& query_lidar, const PointCloud& match_lidar,
                                  const LoopCandidate& candidate) const;

  const VerificationConfig& config() const { return config_; }

 private:
  explicit LoopVerifier(const VerificationConfig& c) : config_(c) {}
  VerificationConfig config_;
};

// The initial guess of a candidate: T_match_query when present, else a rotation by `yaw` about z.
SE3d initialGuess(const LoopCandidate& candidate);

}  // namespace lvi::loop
