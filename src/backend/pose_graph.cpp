#include "lvi/backend/pose_graph.hpp"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <deque>
#include <set>
#include <utility>

#include <ceres/covariance.h>
#include <ceres/loss_function.h>
#include <ceres/problem.h>
#include <ceres/solver.h>

#include "lvi/backend/between_factor.hpp"
#include "lvi/backend/chordal_between_factor.hpp"
#include "lvi/backend/chordal_initialization.hpp"
#include "lvi/backend/imu_cost_function.hpp"
#include "lvi/backend/information.hpp"
#include "lvi/backend/pose_prior_factor.hpp"
#include "lvi/backend/position_prior_factor.hpp"

#ifdef LVI_HAVE_CHOLMOD
#include <unordered_map>

#include <cholmod.h>
#include <ceres/ordered_groups.h>
#endif

namespace lvi::backend {

struct PoseGraph::Factor {
  FactorType type = FactorType::kOdometry;
  PoseId i = 0;
  PoseId j = 0;
  SE3d T;                        // T_i_j (between) or T_world_pose (pose prior)
  Eigen::Vector3d p_world = Eigen::Vector3d::Zero();  // position prior
  Matrix6d sqrt_information = Matrix6d::Identity();
  Eigen::Matrix3d sqrt_information3 = Eigen::Matrix3d::Identity();
  double kappa = 1.0;
  double tau = 1.0;
  std::shared_ptr<const imu::ImuFactor> imu;                    // kImu
  Eigen::Matrix<double, 9, 1> motion = Eigen::Matrix<double, 9, 1>::Zero();  // kMotionPrior
  Eigen::Matrix<double, 9, 9> sqrt_information9 = Eigen::Matrix<double, 9, 9>::Identity();
  bool isBetween() const { return type == FactorType::kOdometry || type == FactorType::kLoop; }
  bool isBinary() const { return isBetween() || type == FactorType::kImu; }
};

struct PoseGraph::Problem {
  Problem() {
    ceres::Problem::Options o;
    o.cost_function_ownership = ceres::TAKE_OWNERSHIP;
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    // build() adds every parameter block once, with its size, and every residual over distinct
    // blocks (addBetween rejects i == j), so Ceres' per-call consistency checks are redundant.
    o.disable_all_safety_checks = true;
    problem = std::make_unique<ceres::Problem>(o);
  }
  std::unique_ptr<ceres::Problem> problem;
  std::vector<std::unique_ptr<ceres::LossFunction>> losses;
  std::vector<std::pair<FactorId, ceres::ResidualBlockId>> loops;
};

Status PoseGraphOptions::validate() const {
  if (max_iterations < 1) return Status::InvalidArgument("PoseGraphOptions: max_iterations must be >= 1");
  if (!(function_tolerance >= 0) || !(gradient_tolerance >= 0) || !(parameter_tolerance >= 0)) {
    return Status::InvalidArgument("PoseGraphOptions: tolerances must be >= 0");
  }
  if (num_threads < 1) return Status::InvalidArgument("PoseGraphOptions: num_threads must be >= 1");
  if (!(initial_trust_region_radius > 0) || !std::isfinite(initial_trust_region_radius)) {
    return Status::InvalidArgument("PoseGraphOptions: initial_trust_region_radius must be finite and > 0");
  }
  if (loop_kernel != RobustKernel::kNone && !(loop_kernel_scale > 0)) {
    return Status::InvalidArgument("PoseGraphOptions: loop_kernel_scale must be > 0");
  }
  if (gnc && (!(gnc_options.inlier_threshold_sq > 0) || !(gnc_options.reject_threshold_sq > 0) || !(gnc_options.mu_divisor > 1) ||
              gnc_options.max_rounds < 1 || gnc_options.iterations_per_round < 1)) {
    return Status::InvalidArgument(
        "PoseGraphOptions: GNC needs inlier_threshold_sq > 0, mu_divisor > 1, max_rounds >= 1, "
        "iterations_per_round >= 1");
  }
  return Status::Ok();
}

PoseGraph::PoseGraph()
    : manifold_(std::make_unique<SE3Manifold>()), planar_manifold_(std::make_unique<PlanarSE3Manifold>()) {}
PoseGraph::~PoseGraph() = default;
PoseGraph::PoseGraph(PoseGraph&&) noexcept = default;
PoseGraph& PoseGraph::operator=(PoseGraph&&) noexcept = default;

Status PoseGraph::addPose(PoseId id, const SE3d& T_world_pose, bool fixed) {
  if (poses_.count(id)) return Status::InvalidArgument("addPose: pose " + std::to_string(id) + " already exists");
  if (!T_world_pose.isFinite()) return Status::InvalidArgument("addPose: pose " + std::to_string(id) + " is not finite");
  std::array<double, 7> x;
  T_world_pose.toArray(x.data());
  poses_[id] = x;
  fixed_[id] = fixed;
  return Status::Ok();
}

Status PoseGraph::removePose(PoseId id) {
  if (!poses_.count(id)) return Status::NotFound("removePose: no pose " + std::to_string(id));
  for (auto it = factors_.begin(); it != factors_.end();) {
    const Factor& f = *it->second;
    const bool attached = f.i == id || (f.isBinary() && f.j == id);
    it = attached ? factors_.erase(it) : std::next(it);
  }
  poses_.erase(id);
  fixed_.erase(id);
  motion_.erase(id);
  return Status::Ok();
}

Status PoseGraph::setPose(PoseId id, const SE3d& T_world_pose) {
  auto it = poses_.find(id);
  if (it == poses_.end()) return Status::NotFound("setPose: no pose " + std::to_string(id));
  if (!T_world_pose.isFinite()) return Status::InvalidArgument("setPose: pose is not finite");
  T_world_pose.toArray(it->second.data());
  return Status::Ok();
}

Status PoseGraph::setFixed(PoseId id, bool fixed) {
  if (!poses_.count(id)) return Status::NotFound("setFixed: no pose " + std::to_string(id));
  fixed_[id] = fixed;
  return Status::Ok();
}

Expected<SE3d> PoseGraph::pose(PoseId id) const {
  auto it = poses_.find(id);
  if (it == poses_.end()) return Status::NotFound("pose: no pose " + std::to_string(id));
  return SE3d::fromArray(it->second.data());
}

std::map<PoseId, SE3d> PoseGraph::poses() const {
  std::map<PoseId, SE3d> out;
  for (const auto& [id, x] : poses_) out.emplace(id, SE3d::fromArray(x.data()));
  return out;
}

Expected<FactorId> PoseGraph::addBetween(FactorType type, PoseId i, PoseId j, const SE3d& T_i_j,
                                         const Matrix6d& information) {
  if (!poses_.count(i) || !poses_.count(j)) {
    return Status::NotFound("between factor " + std::to_string(i) + " -> " + std::to_string(j) +
                            ": unknown pose (add the poses first)");
  }
  if (i == j) return Status::InvalidArgument("between factor from pose " + std::to_string(i) + " to itself");
  if (!T_i_j.isFinite()) return Status::InvalidArgument("between factor: measurement is not finite");
  auto U = sqrtInformation<6>(information);
  if (!U.ok()) return U.status().withContext("between factor " + std::to_string(i) + " -> " + std::to_string(j));
  auto f = std::make_unique<Factor>();
  f->type = type;
  f->i = i;
  f->j = j;
  f->T = T_i_j;
  f->sqrt_information = *U;
  seSyncWeights(information, &f->kappa, &f->tau);
  const FactorId id = next_factor_id_++;
  factors_.emplace(id, std::move(f));
  return id;
}

Expected<FactorId> PoseGraph::addOdometry(PoseId i, PoseId j, const SE3d& T_i_j, const Matrix6d& information) {
  return addBetween(FactorType::kOdometry, i, j, T_i_j, information);
}

Expected<FactorId> PoseGraph::addLoop(PoseId i, PoseId j, const SE3d& T_i_j, const Matrix6d& information) {
  return addBetween(FactorType::kLoop, i, j, T_i_j, information);
}

Expected<FactorId> PoseGraph::addPosePrior(PoseId id, const SE3d& T_world_pose, const Matrix6d& information) {
  if (!poses_.count(id)) return Status::NotFound("pose prior: no pose " + std::to_string(id));
  if (!T_world_pose.isFinite()) return Status::InvalidArgument("pose prior: measurement is not finite");
  auto U = sqrtInformation<6>(information);
  if (!U.ok()) return U.status().withContext("pose prior on pose " + std::to_string(id));
  auto f = std::make_unique<Factor>();
  f->type = FactorType::kPosePrior;
  f->i = f->j = id;
  f->T = T_world_pose;
  f->sqrt_information = *U;
  const FactorId fid = next_factor_id_++;
  factors_.emplace(fid, std::move(f));
  return fid;
}

Expected<FactorId> PoseGraph::addPositionPrior(PoseId id, const Eigen::Vector3d& p_world,
                                               const Eigen::Matrix3d& information) {
  if (!poses_.count(id)) return Status::NotFound("position prior: no pose " + std::to_string(id));
  if (!p_world.allFinite()) return Status::InvalidArgument("position prior: position is not finite");
  auto U = sqrtInformation<3>(information);
  if (!U.ok()) return U.status().withContext("position prior on pose " + std::to_string(id));
  auto f = std::make_unique<Factor>();
  f->type = FactorType::kPositionPrior;
  f->i = f->j = id;
  f->p_world = p_world;
  f->sqrt_information3 = *U;
  const FactorId fid = next_factor_id_++;
  factors_.emplace(fid, std::move(f));
  return fid;
}

namespace {

// A motion prior: r = U (m − m̃), m = [v_world, b_g, b_a].
class MotionPriorCost final : public ceres::SizedCostFunction<9, 9> {
 public:
  MotionPriorCost(const Eigen::Matrix<double, 9, 1>& prior, const Eigen::Matrix<double, 9, 9>& U)
      : prior_(prior), U_(U) {}
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Map<const Eigen::Matrix<double, 9, 1>> m(parameters[0]);
    Eigen::Map<Eigen::Matrix<double, 9, 1>> r(residuals);
    r = U_ * (m - prior_);
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 9, 9, Eigen::RowMajor>> J(jacobians[0]);
      J = U_;
    }
    return true;
  }

 private:
  Eigen::Matrix<double, 9, 1> prior_;
  Eigen::Matrix<double, 9, 9> U_;
};

std::array<double, 9> toMotionArray(const MotionState& m) {
  return {m.v_world.x(), m.v_world.y(), m.v_world.z(), m.bias.gyro.x(), m.bias.gyro.y(),
          m.bias.gyro.z(), m.bias.acc.x(),  m.bias.acc.y(),  m.bias.acc.z()};
}

bool isFiniteMotion(const MotionState& m) {
  return m.v_world.allFinite() && m.bias.gyro.allFinite() && m.bias.acc.allFinite();
}

}  // namespace

Status PoseGraph::addMotionState(PoseId id, const MotionState& state) {
  if (!poses_.count(id)) return Status::NotFound("addMotionState: no pose " + std::to_string(id));
  if (motion_.count(id)) return Status::InvalidArgument("addMotionState: pose " + std::to_string(id) + " already has one");
  if (!isFiniteMotion(state)) return Status::InvalidArgument("addMotionState: the state is not finite");
  motion_[id] = toMotionArray(state);
  return Status::Ok();
}

Expected<MotionState> PoseGraph::motionState(PoseId id) const {
  auto it = motion_.find(id);
  if (it == motion_.end()) return Status::NotFound("motionState: pose " + std::to_string(id) + " has none");
  const auto& a = it->second;
  MotionState m;
  m.v_world = Eigen::Vector3d(a[0], a[1], a[2]);
  m.bias.gyro = Eigen::Vector3d(a[3], a[4], a[5]);
  m.bias.acc = Eigen::Vector3d(a[6], a[7], a[8]);
  return m;
}

Expected<FactorId> PoseGraph::addImuFactor(PoseId i, PoseId j, const imu::PreintegratedImu& preintegrated) {
  const std::string which = "IMU factor " + std::to_string(i) + " -> " + std::to_string(j);
  if (!poses_.count(i) || !poses_.count(j)) return Status::NotFound(which + ": unknown pose (add the poses first)");
  if (i == j) return Status::InvalidArgument(which + ": from a pose to itself");
  if (!motion_.count(i) || !motion_.count(j)) {
    return Status::FailedPrecondition(which + ": both keyframes need a motion state (addMotionState)");
  }
  auto factor = imu::ImuFactor::create(preintegrated);
  if (!factor.ok()) return factor.status().withContext(which);
  auto f = std::make_unique<Factor>();
  f->type = FactorType::kImu;
  f->i = i;
  f->j = j;
  f->imu = std::make_shared<const imu::ImuFactor>(std::move(*factor));
  const FactorId fid = next_factor_id_++;
  factors_.emplace(fid, std::move(f));
  return fid;
}

Expected<FactorId> PoseGraph::addMotionPrior(PoseId id, const MotionState& prior,
                                             const Eigen::Matrix<double, 9, 9>& information) {
  if (!motion_.count(id)) return Status::NotFound("motion prior: pose " + std::to_string(id) + " has no motion state");
  if (!isFiniteMotion(prior)) return Status::InvalidArgument("motion prior: the prior is not finite");
  auto U = sqrtInformation<9>(information);
  if (!U.ok()) return U.status().withContext("motion prior on pose " + std::to_string(id));
  auto f = std::make_unique<Factor>();
  f->type = FactorType::kMotionPrior;
  f->i = f->j = id;
  const auto a = toMotionArray(prior);
  f->motion = Eigen::Map<const Eigen::Matrix<double, 9, 1>>(a.data());
  f->sqrt_information9 = *U;
  const FactorId fid = next_factor_id_++;
  factors_.emplace(fid, std::move(f));
  return fid;
}

Status PoseGraph::removeFactor(FactorId id) {
  if (factors_.erase(id) == 0) return Status::NotFound("removeFactor: no factor " + std::to_string(id));
  return Status::Ok();
}

Status PoseGraph::setChordalWeights(FactorId id, double kappa, double tau) {
  auto it = factors_.find(id);
  if (it == factors_.end()) return Status::NotFound("setChordalWeights: no factor " + std::to_string(id));
  if (!it->second->isBetween()) return Status::InvalidArgument("setChordalWeights: not a between factor");
  if (!(kappa > 0) || !(tau > 0)) return Status::InvalidArgument("setChordalWeights: weights must be > 0");
  it->second->kappa = kappa;
  it->second->tau = tau;
  return Status::Ok();
}

Expected<FactorType> PoseGraph::factorType(FactorId id) const {
  auto it = factors_.find(id);
  if (it == factors_.end()) return Status::NotFound("factorType: no factor " + std::to_string(id));
  return it->second->type;
}

PoseId PoseGraph::gaugePose() const {
  for (const auto& [id, fixed] : fixed_)
    if (fixed) return id;
  return poses_.begin()->first;
}

bool PoseGraph::hasPrior() const {
  for (const auto& [id, f] : factors_)
    if (f->type == FactorType::kPosePrior || f->type == FactorType::kPositionPrior) return true;
  return false;
}

void PoseGraph::build(const PoseGraphOptions& options, std::map<PoseId, std::array<double, 7>>* states,
                      std::map<PoseId, std::array<double, 9>>* motion, const std::vector<FactorId>& excluded,
                      GncGemanMcClureLoss* gnc_loss, Problem* out) const {
  ceres::Problem& problem = *out->problem;
  ceres::LossFunction* loop_loss = nullptr;
  if (gnc_loss != nullptr) {
    loop_loss = gnc_loss;
  } else if (options.loop_kernel != RobustKernel::kNone) {
    switch (options.loop_kernel) {
      case RobustKernel::kHuber: out->losses.emplace_back(new ceres::HuberLoss(options.loop_kernel_scale)); break;
      case RobustKernel::kCauchy: out->losses.emplace_back(new ceres::CauchyLoss(options.loop_kernel_scale)); break;
      case RobustKernel::kDcs: out->losses.emplace_back(new DcsLoss(options.loop_kernel_scale)); break;
      case RobustKernel::kNone: break;
    }
    loop_loss = out->losses.back().get();
  }
  auto block = [&](PoseId id) {
    double* x = (*states)[id].data();
    if (!problem.HasParameterBlock(x)) {
      problem.AddParameterBlock(x, 7,
                                options.planar ? static_cast<ceres::Manifold*>(planar_manifold_.get())
                                               : static_cast<ceres::Manifold*>(manifold_.get()));
      if (fixed_.at(id)) problem.SetParameterBlockConstant(x);
    }
    return x;
  };
  for (const auto& [fid, fp] : factors_) {
    if (std::find(excluded.begin(), excluded.end(), fid) != excluded.end()) continue;
    const Factor& f = *fp;
    switch (f.type) {
      case FactorType::kPosePrior:
        problem.AddResidualBlock(new PosePriorFactor(f.T, f.sqrt_information), nullptr, block(f.i));
        break;
      case FactorType::kPositionPrior:
        problem.AddResidualBlock(new PositionPriorFactor(f.p_world, f.sqrt_information3), nullptr, block(f.i));
        break;
      case FactorType::kOdometry:
      case FactorType::kLoop: {
        ceres::CostFunction* cost =
            options.objective == Objective::kChordal
                ? static_cast<ceres::CostFunction*>(new ChordalBetweenFactor(f.T, f.kappa, f.tau))
                : new BetweenFactor(f.T, f.sqrt_information);
        ceres::LossFunction* loss = f.type == FactorType::kLoop ? loop_loss : nullptr;
        const ceres::ResidualBlockId rid = problem.AddResidualBlock(cost, loss, block(f.i), block(f.j));
        if (f.type == FactorType::kLoop) out->loops.emplace_back(fid, rid);
        break;
      }
      case FactorType::kImu:
        problem.AddResidualBlock(new ImuCostFunction(*f.imu), nullptr, block(f.i), (*motion)[f.i].data(),
                                 block(f.j), (*motion)[f.j].data());
        break;
      case FactorType::kMotionPrior:
        problem.AddResidualBlock(new MotionPriorCost(f.motion, f.sqrt_information9), nullptr,
                                 (*motion)[f.i].data());
        break;
    }
  }
  // Gauge: hold the smallest-id pose when nothing else fixes it.
  bool any_fixed = false;
  for (const auto& [id, fixed] : fixed_) any_fixed = any_fixed || fixed;
  if (!any_fixed && !hasPrior()) {
    double* x = (*states)[gaugePose()].data();
    if (problem.HasParameterBlock(x)) problem.SetParameterBlockConstant(x);
  }
}

namespace {

#ifdef LVI_HAVE_CHOLMOD
// Elimination order for SPARSE_NORMAL_CHOLESKY: CHOLMOD analyses the block graph of JᵀJ (one node
// per non-constant parameter block, an edge per pair of blocks sharing a residual) with AMD; where
// that factor is dense (flops / nnz(L) ≥ kMetisMinFlopsPerNonzero) METIS is tried as well and the
// ordering with fewer nonzeros in L is kept. One group per block, so Ceres' constrained AMD keeps
// the order; constant blocks go last (Ceres drops them). nullptr (Ceres' own block AMD) below
// kMinBlocksForOrdering free blocks, when AMD's factor is sparse, or on failure. Measured
// (block graph, AMD flops/nnz(L)): garage 9, smallGrid3D 17 (METIS no better or worse);
// sphere2500 43, sphere_g2o_generated 65, torus3D 70 (METIS 16–40 % fewer flops).
constexpr int kMinBlocksForOrdering = 1000;
constexpr double kMetisMinFlopsPerNonzero = 30.0;
std::shared_ptr<ceres::ParameterBlockOrdering> fillReducingOrdering(ceres::Problem& problem) {
  std::vector<double*> blocks;
  problem.GetParameterBlocks(&blocks);
  std::unordered_map<const double*, int> index;
  std::vector<double*> free_blocks;
  for (double* b : blocks) {
    if (problem.IsParameterBlockConstant(b)) continue;
    index.emplace(b, static_cast<int>(free_blocks.size()));
    free_blocks.push_back(b);
  }
  const int n = static_cast<int>(free_blocks.size());
  if (n < kMinBlocksForOrdering) return nullptr;
  std::vector<std::vector<int>> upper(n);  // column j: rows i ≤ j
  for (int k = 0; k < n; ++k) upper[k].push_back(k);
  std::vector<ceres::ResidualBlockId> residuals;
  problem.GetResidualBlocks(&residuals);
  std::vector<double*> rb;
  std::vector<int> ids;
  for (ceres::ResidualBlockId rid : residuals) {
    problem.GetParameterBlocksForResidualBlock(rid, &rb);
    ids.clear();
    for (double* b : rb) {
      const auto it = index.find(b);
      if (it != index.end()) ids.push_back(it->second);
    }
    for (int a : ids)
      for (int c : ids)
        if (a < c) upper[c].push_back(a);
  }
  size_t nnz = 0;
  for (auto& col : upper) {
    std::sort(col.begin(), col.end());
    col.erase(std::unique(col.begin(), col.end()), col.end());
    nnz += col.size();
  }
  cholmod_common common;
  cholmod_start(&common);
  common.print = 0;
  common.nmethods = 1;
  common.method[0].ordering = CHOLMOD_AMD;
  std::shared_ptr<ceres::ParameterBlockOrdering> ordering;
  cholmod_sparse* A = cholmod_allocate_sparse(n, n, nnz, /*sorted=*/1, /*packed=*/1, /*stype=*/1, CHOLMOD_PATTERN, &common);
  if (A != nullptr) {
    int* Ap = static_cast<int*>(A->p);
    int* Ai = static_cast<int*>(A->i);
    int q = 0;
    for (int k = 0; k < n; ++k) {
      Ap[k] = q;
      for (int r : upper[k]) Ai[q++] = r;
    }
    Ap[n] = q;
    cholmod_factor* L = cholmod_analyze(A, &common);
    if (L != nullptr && common.status == CHOLMOD_OK && common.fl >= kMetisMinFlopsPerNonzero * common.lnz) {
      cholmod_free_factor(&L, &common);
      common.nmethods = 2;
      common.method[1].ordering = CHOLMOD_METIS;
      L = cholmod_analyze(A, &common);
    } else if (L != nullptr) {
      cholmod_free_factor(&L, &common);  // AMD's factor is sparse: Ceres' block AMD does as well
    }
    if (L != nullptr && common.status == CHOLMOD_OK) {
      const int* perm = static_cast<const int*>(L->Perm);
      ordering = std::make_shared<ceres::ParameterBlockOrdering>();
      for (int k = 0; k < n; ++k) ordering->AddElementToGroup(free_blocks[perm[k]], k);
      for (double* b : blocks)
        if (problem.IsParameterBlockConstant(b)) ordering->AddElementToGroup(b, n);
    }
    if (L != nullptr) cholmod_free_factor(&L, &common);
    cholmod_free_sparse(&A, &common);
  }
  cholmod_finish(&common);
  return ordering;
}
#endif

ceres::Solver::Options solverOptions(const PoseGraphOptions& o, int max_iterations) {
  ceres::Solver::Options s;
  s.minimizer_type = ceres::TRUST_REGION;
  s.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  s.linear_solver_type = o.linear_solver;
  s.sparse_linear_algebra_library_type = o.sparse_library;
  s.max_num_iterations = max_iterations;
  s.function_tolerance = o.function_tolerance;
  s.gradient_tolerance = o.gradient_tolerance;
  s.parameter_tolerance = o.parameter_tolerance;
  s.initial_trust_region_radius = o.initial_trust_region_radius;
  s.num_threads = o.num_threads;
  s.logging_type = ceres::SILENT;
  s.minimizer_progress_to_stdout = false;
  return s;
}

}  // namespace

Expected<OptimizationSummary> PoseGraph::optimize(const PoseGraphOptions& options) {
  LVI_RETURN_IF_ERROR(options.validate());
  if (poses_.empty()) return Status::FailedPrecondition("optimize: the pose graph has no poses");
  const auto t0 = std::chrono::steady_clock::now();
  if (options.planar) {
    // Onto the plane: R ← Rz(yaw of R), so that the planar steps keep roll = pitch = 0.
    for (auto& [id, x] : poses_) {
      if (fixed_.at(id)) continue;
      const SE3d T = SE3d::fromArray(x.data());
      const Eigen::Matrix3d R = T.rotationMatrix();
      const double yaw = std::atan2(R(1, 0), R(0, 0));
      SE3d(SO3d::exp(Eigen::Vector3d(0.0, 0.0, yaw)), T.translation()).toArray(x.data());
    }
  }
  OptimizationSummary out;
  std::string error;
  auto solve = [&](Problem& p, int max_iterations, bool first) -> bool {
    ceres::Solver::Summary summary;
    ceres::Solver::Options solver_options = solverOptions(options, max_iterations);
#ifdef LVI_HAVE_CHOLMOD
    if (options.fill_reducing_ordering && options.linear_solver == ceres::SPARSE_NORMAL_CHOLESKY &&
        options.sparse_library == ceres::SUITE_SPARSE) {
      solver_options.linear_solver_ordering = fillReducingOrdering(*p.problem);
    }
#endif
    ceres::Solve(solver_options, p.problem.get(), &summary);
    if (first) out.initial_cost = summary.initial_cost;
    out.final_cost = summary.final_cost;
    out.iterations += static_cast<int>(summary.iterations.size()) - 1;
    out.usable = summary.IsSolutionUsable();
    out.termination = summary.message;
    if (options.full_report) out.full_report = summary.FullReport();
    if (summary.termination_type == ceres::FAILURE) {
      error = summary.message;
      return false;
    }
    return true;
  };
  // A snapshot to restore if Ceres fails outright.
  const auto snapshot = poses_;
  const auto motion_snapshot = motion_;
  auto fail = [&]() -> Status {
    poses_ = snapshot;
    motion_ = motion_snapshot;
    return Status::NumericalError("optimize: Ceres failed: " + error);
  };

  if (!options.gnc) {
    Problem p;
    build(options, &poses_, &motion_, {}, nullptr, &p);
    if (p.problem->NumResidualBlocks() == 0) return Status::FailedPrecondition("optimize: the pose graph has no factors");
    if (!solve(p, options.max_iterations, true)) return fail();
  } else {
    // Graduated non-convexity over the loop factors (Geman–McClure surrogate).
    const GncOptions& g = options.gnc_options;
    GncGemanMcClureLoss loss(g.inlier_threshold_sq);
    Problem p;
    build(options, &poses_, &motion_, {}, &loss, &p);
    if (p.problem->NumResidualBlocks() == 0) return Status::FailedPrecondition("optimize: the pose graph has no factors");
    auto loopChi2 = [&](ceres::ResidualBlockId rid) {
      double c = 0.0;
      p.problem->EvaluateResidualBlock(rid, /*apply_loss_function=*/false, &c, nullptr, nullptr);
      return 2.0 * c;
    };
    loss.setMu(1e12);  // plain least squares first
    if (!solve(p, options.max_iterations, true)) return fail();
    double s_max = 0.0;
    for (const auto& [fid, rid] : p.loops) s_max = std::max(s_max, loopChi2(rid));
    double mu = std::max(1.0, 2.0 * s_max / g.inlier_threshold_sq);
    while (mu > 1.0 && out.gnc_rounds < g.max_rounds) {
      mu = std::max(1.0, mu / g.mu_divisor);
      loss.setMu(mu);
      if (!solve(p, g.iterations_per_round, false)) return fail();
      ++out.gnc_rounds;
    }
    for (const auto& [fid, rid] : p.loops)
      if (loopChi2(rid) > g.reject_threshold_sq) out.rejected_loops.push_back(fid);
    if (g.refit_inliers) {
      PoseGraphOptions refit = options;
      refit.gnc = false;
      Problem q;
      build(refit, &poses_, &motion_, out.rejected_loops, nullptr, &q);
      if (!solve(q, options.max_iterations, false)) return fail();
    }
  }
  out.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (const auto& [id, x] : poses_) {
    if (!Eigen::Map<const Eigen::Matrix<double, 7, 1>>(x.data()).allFinite()) {
      poses_ = snapshot;
      motion_ = motion_snapshot;
      return Status::NumericalError("optimize: the solution is not finite; estimates restored");
    }
  }
  for (const auto& [id, m] : motion_) {
    if (!Eigen::Map<const Eigen::Matrix<double, 9, 1>>(m.data()).allFinite()) {
      poses_ = snapshot;
      motion_ = motion_snapshot;
      return Status::NumericalError("optimize: the motion states are not finite; estimates restored");
    }
  }
  return out;
}

Expected<double> PoseGraph::cost(const PoseGraphOptions& options) const {
  LVI_RETURN_IF_ERROR(options.validate());
  auto states = poses_;
  auto motion = motion_;
  Problem p;
  build(options, &states, &motion, {}, nullptr, &p);
  double c = 0.0;
  if (!p.problem->Evaluate(ceres::Problem::EvaluateOptions(), &c, nullptr, nullptr, nullptr)) {
    return Status::NumericalError("cost: evaluation failed");
  }
  return c;
}

Status PoseGraph::initialize(Initialization method) {
  if (method == Initialization::kNone) return Status::Ok();
  if (poses_.empty()) return Status::FailedPrecondition("initialize: the pose graph has no poses");
  const PoseId anchor = gaugePose();
  if (method == Initialization::kOdometry) {
    // Breadth-first from the anchor, odometry factors first, then any between factor.
    std::map<PoseId, std::vector<const Factor*>> adjacency;
    for (const auto& [fid, f] : factors_) {
      if (!f->isBetween()) continue;
      adjacency[f->i].push_back(f.get());
      adjacency[f->j].push_back(f.get());
    }
    std::set<PoseId> done{anchor};
    for (const bool odometry_only : {true, false}) {
      std::deque<PoseId> queue(done.begin(), done.end());
      while (!queue.empty()) {
        const PoseId a = queue.front();
        queue.pop_front();
        const SE3d X_a = SE3d::fromArray(poses_[a].data());
        for (const Factor* f : adjacency[a]) {
          if (odometry_only && f->type != FactorType::kOdometry) continue;
          const PoseId b = f->i == a ? f->j : f->i;
          if (done.count(b)) continue;
          const SE3d X_b = f->i == a ? X_a * f->T : X_a * f->T.inverse();
          X_b.toArray(poses_[b].data());
          done.insert(b);
          queue.push_back(b);
        }
      }
    }
    return Status::Ok();
  }
  // Chordal relaxation over the poses that between factors connect.
  std::map<PoseId, int> index;
  for (const auto& [fid, f] : factors_) {
    if (!f->isBetween()) continue;
    index.emplace(f->i, 0);
    index.emplace(f->j, 0);
  }
  if (index.empty()) return Status::FailedPrecondition("initialize: no between factors");
  index.emplace(anchor, 0);
  int k = 0;
  std::vector<PoseId> ids;
  for (auto& [id, idx] : index) {
    idx = k++;
    ids.push_back(id);
  }
  std::vector<ChordalEdge> edges;
  edges.reserve(factors_.size());
  for (const auto& [fid, f] : factors_) {
    if (!f->isBetween()) continue;
    ChordalEdge e;
    e.i = index[f->i];
    e.j = index[f->j];
    e.R_i_j = f->T.rotationMatrix();
    e.t_i_j = f->T.translation();
    e.kappa = f->kappa;
    e.tau = f->tau;
    edges.push_back(e);
  }
  auto result = chordalInitialization(static_cast<int>(ids.size()), edges, index[anchor]);
  if (!result.ok()) return result.status();
  const SE3d T_world_anchor = SE3d::fromArray(poses_[anchor].data());
  for (size_t n = 0; n < ids.size(); ++n) {
    if (ids[n] == anchor) continue;
    (T_world_anchor * (*result)[n]).toArray(poses_[ids[n]].data());
  }
  return Status::Ok();
}

Expected<std::map<PoseId, Matrix6d>> PoseGraph::marginalCovariances(const std::vector<PoseId>& ids) const {
  for (PoseId id : ids)
    if (!poses_.count(id)) return Status::NotFound("marginalCovariances: no pose " + std::to_string(id));
  auto states = poses_;
  auto motion = motion_;
  Problem p;
  build(PoseGraphOptions{}, &states, &motion, {}, nullptr, &p);
  std::vector<std::pair<const double*, const double*>> blocks;
  std::map<PoseId, Matrix6d> out;
  for (PoseId id : ids) {
    const double* x = states[id].data();
    if (!p.problem->HasParameterBlock(x) || p.problem->IsParameterBlockConstant(x)) {
      out[id] = Matrix6d::Zero();
      continue;
    }
    blocks.emplace_back(x, x);
  }
  if (blocks.empty()) return out;
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::SPARSE_QR;
  co.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  co.num_threads = 1;
  ceres::Covariance covariance(co);
  if (!covariance.Compute(blocks, p.problem.get())) {
    return Status::NumericalError("marginalCovariances: the Hessian is rank deficient (is the gauge fixed?)");
  }
  for (PoseId id : ids) {
    if (out.count(id)) continue;
    Eigen::Matrix<double, 6, 6, Eigen::RowMajor> C;
    const double* x = states[id].data();
    if (!covariance.GetCovarianceBlockInTangentSpace(x, x, C.data())) {
      return Status::NumericalError("marginalCovariances: covariance block unavailable");
    }
    out[id] = C;
  }
  return out;
}

Expected<Matrix6d> PoseGraph::marginalCovariance(PoseId id) const {
  auto all = marginalCovariances({id});
  if (!all.ok()) return all.status();
  return all->at(id);
}

}  // namespace lvi::backend
