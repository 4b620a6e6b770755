// Certified global optimality of a pose-graph solution: SE-Sync's dual certificate (Rosen et al.,
// IJRR 2019, the verification step of SE-Sync), evaluated here for any solution X = [t_1..t_n | R_1..R_n].
//
// The SE-Sync objective F(X) = Σ κ‖R_j − R_i R̃_ij‖²_F + τ‖t_j − t_i − R_i t̃_ij‖² equals
// tr(X M X^T) for a sparse symmetric data matrix M of size n(1+d) (the d rows of X decouple and
// share M; rows of R_i are the unknowns). The first-order conditions give the Lagrange
// multipliers of R_iᵀR_i = I:  Λ_i = Sym(R_iᵀ (X M)_{rot i}), i.e. Λ = SymBlockDiag(Q Rᵀ R) of
// the paper once the translations are eliminated. With S = M − blkdiag(0, Λ):
//   F(Y) = tr(Y S Yᵀ) + Σ tr Λ_i  for every feasible Y, so  S ⪰ 0  ⇒  f* ≥ Σ tr Λ_i  (the dual
//   bound; the gap F(X) − Σ tr Λ_i is 0 at a certified critical point).
// S ⪰ 0 is tested on the translation-anchored matrix (the anchor's translation row/column removed,
// which only fixes the gauge): S + δ·blkdiag(0, I) ≻ 0 ⇔ λ_min(Q − Λ) > −δ, Q − Λ being SE-Sync's
// translation-eliminated certificate matrix. Each test is one sparse LDLᵀ (Eigen SimplicialLDLT,
// AMD ordering, symbolic analysis shared); all pivots positive ⇔ positive definite (Sylvester).
// certified ⇔ S + η·blkdiag(0, I) ≻ 0, η = eigenvalue_tolerance; then f* ≥ Σ tr Λ_i − η·d·n.
// λ_min(Q − Λ) is bracketed by bisection on δ (log scale) with the same factorisation.
#pragma once

#include <map>
#include <vector>

#include "lvi/backend/chordal_initialization.hpp"
#include "lvi/backend/graph_io.hpp"
#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"

namespace lvi::backend {

struct CertificateOptions {
  // Numerical tolerance η on λ_min(Q − Λ) (units of F per unit rotation², i.e. of κ): certified
  // when λ_min ≥ −η (SE-Sync accepts a small negative λ_min the same way).
  double eigenvalue_tolerance = 1e-5;
  // Replace the translations by the optimal ones for the given rotations before certifying
  // (SE-Sync certifies rotations with the translations eliminated, so this loses nothing).
  bool optimal_translations = true;
  // Bracket λ_min(Q − Λ) by bisection on δ (each step one LDLᵀ); 0 = certificate test only.
  int bisection_steps = 24;
  Status validate() const;
};

struct OptimalityCertificate {
  int dimension = 3;           // d: 3, or 2 for planar graphs
  int num_poses = 0;
  int matrix_size = 0;         // (n − 1) + d·n: the anchored S
  double objective_input = 0;  // F at the given poses
  double objective = 0;        // F at the certified X (= input, or with optimal translations)
  double dual_bound = 0;       // Σ tr Λ_i (a lower bound on f* when S ⪰ 0)
  double gradient_norm = 0;    // ‖(X M)_rot − R Λ‖_F + ‖(X M)_t‖: first-order residual of X
  // λ_min(Q − Λ) lies in [lambda_min_lower, lambda_min_upper]: lower = −δ of the smallest shift
  // found positive definite, upper = −δ of the largest that failed (0 when none failed: S has a
  // null space at a critical point, so λ_min ≤ 0 up to rounding).
  double lambda_min_lower = 0;
  double lambda_min_upper = 0;
  bool certified = false;      // λ_min ≥ −η
  // When certified: f* ≥ lower_bound = dual_bound − η·d·n, so F − f* ≤ objective − lower_bound.
  double lower_bound = 0;
  int factorizations = 0;
  double time_s = 0;           // wall time of the whole check
};

// Edges index 0..num_poses-1 (ChordalEdge: R̃, t̃, κ, τ). dimension 3, or 2 for planar graphs
// (the top-left 2×2 of the rotations and the x, y of the translations are used). Errors: bad
// sizes/indices/weights, non-finite poses, a disconnected graph.
Expected<OptimalityCertificate> certifyOptimality(const std::vector<SE3d>& poses,
                                                  const std::vector<ChordalEdge>& edges, int dimension,
                                                  const CertificateOptions& options = {});

// The same for a graph file and a solution keyed by vertex id (κ, τ from the file's edges;
// d = 2 for 2D files).
Expected<OptimalityCertificate> certifyOptimality(const PoseGraphFile& graph,
                                                  const std::map<PoseId, SE3d>& poses,
                                                  const CertificateOptions& options = {});

}  // namespace lvi::backend
