// Absolute trajectory error (ATE): the translation part of E_i = T_gt_i⁻¹ · T'_est_i after aligning
// the estimate, ‖t_gt_i − t'_est_i‖ [m], as evo_ape computes it with `-r trans_part` (its default)
// and `-a` (SE(3)) / `-as` (Sim(3)); also the rotation angle ‖Log(R_gt_iᵀ R'_est_i)‖ (evo's
// `-r angle_deg`). Sturm et al. 2012 (TUM RGB-D benchmark) define the same RMSE.
#pragma once

#include <vector>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/eval/error_statistics.hpp"
#include "lvi/eval/umeyama.hpp"

namespace lvi::eval {

enum class Alignment {
  kNone,    // compare as given
  kOrigin,  // T'_est_i = T_gt_0 · T_est_0⁻¹ · T_est_i (evo --align_origin; kitti-odom-eval's
            // re-basing of both trajectories to their first frame gives the same errors)
  kSE3,     // Umeyama without scale (evo -a, kitti-odom-eval --align 6dof)
  kSim3,    // Umeyama with scale (evo -as, kitti-odom-eval --align 7dof)
};
const char* toString(Alignment a);

// The alignment that maps `est` into the ground-truth world (identity for kNone). kSE3/kSim3:
// Umeyama on the positions; when the ground-truth positions lie on one line (a straight drive),
// the rotation about that line, which positions cannot determine, is taken from the orientations.
Expected<Sim3Alignment> computeAlignment(const std::vector<SE3d>& gt, const std::vector<SE3d>& est,
                                         Alignment alignment);
// T'_est_i for every pose.
std::vector<SE3d> applyAlignment(const Sim3Alignment& alignment, const std::vector<SE3d>& est);

struct AteResult {
  Alignment alignment_type = Alignment::kNone;
  Sim3Alignment alignment;              // what was applied to the estimate
  ErrorStatistics translation_m;        // [m]
  ErrorStatistics rotation_deg;         // [deg]
  std::vector<double> translation_errors_m;  // one per pair, in input order
};

// `gt[i]` and `est[i]` are associated (see association.hpp). Errors: empty or mismatched inputs,
// non-finite poses, a degenerate alignment (fewer than 3 poses, all at one place).
Expected<AteResult> computeAte(const std::vector<SE3d>& gt, const std::vector<SE3d>& est, Alignment alignment);

}  // namespace lvi::eval
