// Chordal initialisation of a pose graph (Martinec & Pajdla 2007; Carlone et al., ICRA 2015;
// the initialiser of SE-Sync):
//  1. rotations: minimise Σ κ_ij ‖R_j − R_i R̃_ij‖²_F over unconstrained 3x3 matrices with the
//     anchor fixed to I (a sparse linear least-squares problem; the three rows of the R's
//     decouple and share one normal matrix), then project each onto SO(3) (SVD);
//  2. translations: with the rotations fixed, minimise Σ τ_ij ‖t_j − t_i − R_i t̃_ij‖² with the
//     anchor at 0 (a weighted graph Laplacian, one solve with three right-hand sides).
// The result is relative to the anchor (identity). Both solves are LDLᵀ: dense for ≤ 24 unknown
// poses, else Eigen's SimplicialLDLT with one AMD ordering of the n×n pose graph (expanded to 3×3
// blocks for the rotation system); a graph that is not connected gives an error.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"

namespace lvi::backend {

struct ChordalEdge {
  int i = 0;  // indices into 0 .. num_poses-1
  int j = 0;
  Eigen::Matrix3d R_i_j = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_i_j = Eigen::Vector3d::Zero();
  double kappa = 1.0;  // rotation weight (SE-Sync's κ)
  double tau = 1.0;    // translation weight (SE-Sync's τ)
};

Expected<std::vector<SE3d>> chordalInitialization(int num_poses, const std::vector<ChordalEdge>& edges,
                                                  int anchor = 0);

// SE-Sync's weights from an information matrix over [ω; v]: τ = 3/tr(Ω_t⁻¹),
// κ = 3/(2 tr(Ω_R⁻¹)), using the diagonal blocks as SE-Sync does.
void seSyncWeights(const Eigen::Matrix<double, 6, 6>& information, double* kappa, double* tau);

// Nearest rotation (Frobenius norm) to M, with det = +1.
Eigen::Matrix3d projectToSO3(const Eigen::Matrix3d& M);

}  // namespace lvi::backend
