// PoseGraph: SE(3) poses (keyframes) and the factors between them (the paper's Eq. 4–8),
// solved with Ceres in local coordinates (SE3Manifold, right perturbation, tangent [ω; v]).
//
//   PoseGraph graph;
//   graph.addPose(0, T_world_kf0);  graph.addPose(1, T_world_kf1);
//   graph.addOdometry(0, 1, T_0_1, information);            // information over [ω; v]
//   graph.addLoop(7, 1, T_7_1, information);                // robust per PoseGraphOptions
//   graph.addPositionPrior(3, p_world_gps, info_gps);       // GPS
//   graph.initialize(Initialization::kChordal);             // global-optimum initial guess
//   auto summary = graph.optimize(options);                 // warm start from the current poses
//   auto P = graph.marginalCovariance(1);                   // 6x6 over [ω; v]
//
// The estimates live in the graph between calls, so adding a loop and calling optimize() again
// is a warm-started re-optimisation. Gauge: poses marked fixed are held constant; when nothing
// fixes the gauge (no fixed pose, no prior), optimize() holds the pose with the smallest id.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <ceres/types.h>

#include "lvi/backend/graph_io.hpp"
#include "lvi/backend/robust_loss.hpp"
#include "lvi/backend/se3_manifold.hpp"
#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/imu/preintegration.hpp"

namespace lvi::backend {

using FactorId = std::int64_t;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

enum class FactorType { kPosePrior, kPositionPrior, kOdometry, kLoop, kImu, kMotionPrior };

// The motion state of a keyframe for IMU factors: world velocity and IMU biases, the 9-vector
// [v_world (m/s), b_g (rad/s), b_a (m/s²)] of ImuCostFunction's motion blocks.
struct MotionState {
  Eigen::Vector3d v_world = Eigen::Vector3d::Zero();
  imu::ImuBias bias;
};
enum class RobustKernel { kNone, kHuber, kCauchy, kDcs };
enum class Initialization { kNone, kOdometry, kChordal };
// kGeodesic: Σ ‖U Log(T̃⁻¹ X_i⁻¹ X_j)‖² (the usual pose-graph objective, default).
// kChordal: the SE-Sync objective Σ κ‖R_j − R_i R̃‖²_F + τ‖t_j − t_i − R_i t̃‖² for between
// factors (the problem SE-Sync certifies), priors unchanged.
enum class Objective { kGeodesic, kChordal };

struct GncOptions {
  double inlier_threshold_sq = 16.81;  // c²: χ²(6 dof) at 99 %, the GNC surrogate's scale
  // After the last round, a loop is rejected when its χ² exceeds this (χ²(6 dof) at 1 − 1e-5):
  // looser than c² so that the 1 % tail of true loops is kept; false loops sit far above.
  double reject_threshold_sq = 33.1;
  double mu_divisor = 1.4;             // μ ← μ / divisor each round (Yang et al. 2020)
  int max_rounds = 60;
  int iterations_per_round = 3;        // LM iterations per GNC round (warm started)
  bool refit_inliers = true;           // final plain least-squares solve over the kept loops
};

struct PoseGraphOptions {
  int max_iterations = 100;
  double function_tolerance = 1e-9;   // relative cost decrease to stop (Ceres' option)
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  // Levenberg–Marquardt's first trust-region radius (Ceres' option and default, 1e4: damping
  // μ = 1/radius on diag(JᵀJ)). A larger radius starts closer to Gauss–Newton, which pays off
  // after a chordal initialisation (docs/backend.md, "trust region").
  double initial_trust_region_radius = 1e4;
  // Measured in docs/backend.md: SPARSE_NORMAL_CHOLESKY with SuiteSparse (CHOLMOD) is fastest
  // on every benchmark graph.
  ceres::LinearSolverType linear_solver = ceres::SPARSE_NORMAL_CHOLESKY;
  ceres::SparseLinearAlgebraLibraryType sparse_library = ceres::SUITE_SPARSE;
  // With SPARSE_NORMAL_CHOLESKY + SUITE_SPARSE: eliminate the parameter blocks in the order of
  // CHOLMOD's analysis of the block graph with AMD and METIS (the one with fewer nonzeros in L),
  // passed to Ceres as linear_solver_ordering, instead of Ceres' own block AMD. Fewer flops per
  // factorisation on the larger graphs (docs/backend.md, session 6). No effect without CHOLMOD.
  bool fill_reducing_ordering = true;
  int num_threads = 1;                 // deterministic by default
  Objective objective = Objective::kGeodesic;
  // Loop factors: kernel and its scale (√χ² units for Huber/Cauchy, Φ in χ² units for DCS).
  RobustKernel loop_kernel = RobustKernel::kNone;
  double loop_kernel_scale = 1.0;
  bool gnc = false;                    // graduated non-convexity over loop factors
  GncOptions gnc_options;
  bool full_report = false;            // keep Ceres' FullReport() of the last solve in the summary
  // 2D problems (graphs lifted from SE(2)): every free pose moves only in its horizontal plane
  // (PlanarSE3Manifold: 3 unknowns per pose instead of 6); optimize() first removes any roll
  // and pitch from the free poses' rotations, keeping yaw, x, y and z. Marginal covariances
  // stay 6×6. Off by default; lvi_pose_graph turns it on for 2D files.
  bool planar = false;
  Status validate() const;
};

struct OptimizationSummary {
  double initial_cost = 0.0;  // Ceres' convention: ½ Σ ρ(‖r‖²)
  double final_cost = 0.0;
  int iterations = 0;         // LM iterations, all GNC rounds included
  double time_s = 0.0;        // wall time of optimize(), initialisation excluded
  bool usable = false;        // ceres::Solver::Summary::IsSolutionUsable() of the last solve
  std::string termination;    // Ceres' termination message of the last solve
  int gnc_rounds = 0;
  std::vector<FactorId> rejected_loops;  // loops GNC classified as outliers
  std::string full_report;    // Ceres' FullReport() of the last solve, if options.full_report
};

class PoseGraph {
 public:
  PoseGraph();
  ~PoseGraph();
  PoseGraph(PoseGraph&&) noexcept;
  PoseGraph& operator=(PoseGraph&&) noexcept;
  PoseGraph(const PoseGraph&) = delete;
  PoseGraph& operator=(const PoseGraph&) = delete;

  // Keyframes. Errors: duplicate id, non-finite pose.
  Status addPose(PoseId id, const SE3d& T_world_pose, bool fixed = false);
  // Removes the pose, its motion state and every factor attached to it.
  Status removePose(PoseId id);
  Status setPose(PoseId id, const SE3d& T_world_pose);
  Status setFixed(PoseId id, bool fixed);
  bool hasPose(PoseId id) const { return poses_.count(id) > 0; }
  Expected<SE3d> pose(PoseId id) const;
  std::map<PoseId, SE3d> poses() const;
  size_t numPoses() const { return poses_.size(); }

  // Factors. The information matrix is over [ω; v] (rotation first) for SE(3) factors and over
  // the world position (1/m²) for the position prior; it must be symmetric positive definite.
  Expected<FactorId> addOdometry(PoseId i, PoseId j, const SE3d& T_i_j, const Matrix6d& information);
  Expected<FactorId> addLoop(PoseId i, PoseId j, const SE3d& T_i_j, const Matrix6d& information);
  Expected<FactorId> addPosePrior(PoseId id, const SE3d& T_world_pose, const Matrix6d& information);
  Expected<FactorId> addPositionPrior(PoseId id, const Eigen::Vector3d& p_world,
                                      const Eigen::Matrix3d& information);
  // IMU factors (the paper's IMU factors; Forster et al. 2017): the preintegrated residual
  // (lvi/imu/imu_factor.hpp) between the poses and motion states of keyframes i and j. Both
  // keyframes need a motion state (addMotionState) first. Initialisation (initialize()) ignores
  // IMU factors; optimize() estimates poses, velocities and biases jointly.
  Status addMotionState(PoseId id, const MotionState& state);
  bool hasMotionState(PoseId id) const { return motion_.count(id) > 0; }
  Expected<MotionState> motionState(PoseId id) const;
  Expected<FactorId> addImuFactor(PoseId i, PoseId j, const imu::PreintegratedImu& preintegrated);
  // A prior on a motion state; information over [v_world, b_g, b_a] (9×9, SPD).
  Expected<FactorId> addMotionPrior(PoseId id, const MotionState& prior,
                                    const Eigen::Matrix<double, 9, 9>& information);
  Status removeFactor(FactorId id);
  // SE-Sync weights of a between factor (default: from its information, see seSyncWeights()).
  Status setChordalWeights(FactorId id, double kappa, double tau);
  size_t numFactors() const { return factors_.size(); }
  Expected<FactorType> factorType(FactorId id) const;

  // Replaces the current estimates: kOdometry composes odometry factors outward from the gauge
  // pose (then any between factor for the rest); kChordal runs chordalInitialization() over all
  // between factors and places the result at the gauge pose's current value.
  Status initialize(Initialization method);

  // Levenberg–Marquardt from the current estimates (warm start); the estimates are updated.
  Expected<OptimizationSummary> optimize(const PoseGraphOptions& options = {});

  // ½ Σ ρ(‖r‖²) at the current estimates, with the options' objective and kernels.
  Expected<double> cost(const PoseGraphOptions& options = {}) const;

  // Marginal covariances (6x6, over the right perturbation [ω; v]) of the chosen poses at the
  // current estimates, from the non-robust Gauss–Newton Hessian (ceres::Covariance, SuiteSparse
  // QR). Fixed poses have zero covariance.
  Expected<std::map<PoseId, Matrix6d>> marginalCovariances(const std::vector<PoseId>& ids) const;
  Expected<Matrix6d> marginalCovariance(PoseId id) const;

 private:
  struct Factor;
  struct Problem;
  Expected<FactorId> addBetween(FactorType type, PoseId i, PoseId j, const SE3d& T_i_j,
                                const Matrix6d& information);
  PoseId gaugePose() const;
  bool hasPrior() const;
  // Adds every factor (except `excluded`) over the state arrays `states` to `problem`.
  void build(const PoseGraphOptions& options, std::map<PoseId, std::array<double, 7>>* states,
             std::map<PoseId, std::array<double, 9>>* motion, const std::vector<FactorId>& excluded,
             GncGemanMcClureLoss* gnc_loss, Problem* problem) const;

  std::map<PoseId, std::array<double, 7>> poses_;
  std::map<PoseId, bool> fixed_;
  std::map<PoseId, std::array<double, 9>> motion_;  // [v_world, b_g, b_a]
  std::map<FactorId, std::unique_ptr<Factor>> factors_;
  FactorId next_factor_id_ = 0;
  std::unique_ptr<SE3Manifold> manifold_;
  std::unique_ptr<PlanarSE3Manifold> planar_manifold_;
};

}  // namespace lvi::backend
