// Degeneracy of a least-squares problem from the eigen-analysis of its information matrix, and
// the "solution remapping" that keeps a state from moving along ill-conditioned directions
// (J. Zhang, M. Kaess, S. Singh, "On degeneracy of optimization-based state estimation
// problems", ICRA 2016).
//
// For the information A = HᵀR⁻¹H (one block of it, e.g. the pose), A = V Λ Vᵀ with orthonormal
// eigenvectors. Directions with λᵢ below a threshold are barely observed: a step along them is
// driven by noise. Remapping replaces an increment δ by P δ with P = Σ_{λᵢ ≥ thr} vᵢ vᵢᵀ, the
// orthogonal projector onto the well-conditioned subspace (for symmetric A this is Zhang's
// V_f⁻¹ V_u). A corridor (translation along the axis unobserved) then keeps the prior's
// estimate along the axis instead of drifting with the noise of the walls.
#pragma once

#include <algorithm>
#include <limits>
#include <string>

#include <Eigen/Core>

#include "lvi/core/status.hpp"

namespace lvi {

struct DegeneracyConfig {
  bool enabled = false;         // analyse each update's measurement information
  bool project_update = false;  // remap the increment (requires `enabled`)
  int block_offset = 0;         // first tangent index of the analysed block (e.g. the pose)
  int block_size = 6;           // its size (1..N)
  // A direction is degenerate when λ < min_eigenvalue (absolute, in units of the information,
  // e.g. 1/m² for translation residuals in metres) or λ < min_relative_eigenvalue · λ_max.
  double min_eigenvalue = 100.0;
  double min_relative_eigenvalue = 0.0;

  Status validate(int state_dof) const {
    if (project_update && !enabled)
      return Status::InvalidArgument("DegeneracyConfig: project_update needs enabled = true");
    if (!enabled) return Status::Ok();
    if (block_size < 1 || block_offset < 0 || block_offset + block_size > state_dof)
      return Status::InvalidArgument(
          "DegeneracyConfig: block [offset " + std::to_string(block_offset) + ", size " +
          std::to_string(block_size) + "] does not fit a state of " + std::to_string(state_dof) +
          " DoF");
    if (!(min_eigenvalue >= 0.0) || !(min_relative_eigenvalue >= 0.0) ||
        !(min_relative_eigenvalue < 1.0))
      return Status::InvalidArgument(
          "DegeneracyConfig: thresholds must be >= 0 (relative one < 1)");
    return Status::Ok();
  }
};

// The analysis of one block: eigenvalues ascending, eigenvectors as columns in the same order.
struct DegeneracyReport {
  bool analysed = false;
  Eigen::VectorXd eigenvalues;
  Eigen::MatrixXd eigenvectors;
  int num_degenerate = 0;      // number of eigenvalues below the threshold
  Eigen::MatrixXd projector;   // P = Σ_{well-conditioned} vᵢvᵢᵀ (block_size²)
  double condition_number = 0.0;  // λ_max / λ_min (inf when λ_min <= 0)

  bool degenerate() const { return num_degenerate > 0; }
};

// Analyses the symmetric matrix `information` (size b × b). Compiled in src/filter/degeneracy.cpp:
// the eigen-solver's templates cost about 3 s of compile time in every file that includes the
// filter when they are instantiated here.
DegeneracyReport analyseDegeneracy(const Eigen::Ref<const Eigen::MatrixXd>& information,
                                   const DegeneracyConfig& config);

}  // namespace lvi
