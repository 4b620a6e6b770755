#include "lvi/backend/chordal_initialization.hpp"

#include <string>

#include <Eigen/Cholesky>
#include <Eigen/OrderingMethods>
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace lvi::backend {
namespace {
// Up to this many unknown poses the two chordal systems are solved densely.
constexpr int kDenseChordalMaxPoses = 24;
}  // namespace

Eigen::Matrix3d projectToSO3(const Eigen::Matrix3d& M) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d U = svd.matrixU();
  const Eigen::Matrix3d V = svd.matrixV();
  if ((U * V.transpose()).determinant() < 0) U.col(2) *= -1.0;
  return U * V.transpose();
}

void seSyncWeights(const Eigen::Matrix<double, 6, 6>& information, double* kappa, double* tau) {
  const Eigen::Matrix3d info_R = information.topLeftCorner<3, 3>();
  const Eigen::Matrix3d info_t = information.bottomRightCorner<3, 3>();
  *kappa = 3.0 / (2.0 * info_R.inverse().trace());
  *tau = 3.0 / info_t.inverse().trace();
}

Expected<std::vector<SE3d>> chordalInitialization(int num_poses, const std::vector<ChordalEdge>& edges,
                                                  int anchor) {
  if (num_poses <= 0) return Status::InvalidArgument("chordal initialisation: no poses");
  if (anchor < 0 || anchor >= num_poses) {
    return Status::OutOfRange("chordal initialisation: anchor index out of range");
  }
  if (num_poses == 1) return std::vector<SE3d>{SE3d::identity()};
  // Unknown index of pose k (the anchor has none).
  std::vector<int> index(num_poses, -1);
  int n = 0;
  for (int k = 0; k < num_poses; ++k)
    if (k != anchor) index[k] = n++;
  for (const ChordalEdge& e : edges) {
    if (e.i < 0 || e.j < 0 || e.i >= num_poses || e.j >= num_poses || e.i == e.j) {
      return Status::InvalidArgument("chordal initialisation: edge with an invalid pose index");
    }
    if (!(e.kappa > 0) || !(e.tau > 0) || !e.R_i_j.allFinite() || !e.t_i_j.allFinite()) {
      return Status::InvalidArgument("chordal initialisation: edge with non-positive weight or non-finite data");
    }
  }

  // The pose-graph pattern (n×n, the translation Laplacian's): one fill-reducing ordering of it
  // serves both solves below, expanded to 3×3 blocks for the rotations (the rotation system has
  // exactly that block pattern), so AMD runs once, on n rather than 3n unknowns.
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(edges.size() * 4 + n);
  for (const ChordalEdge& e : edges) {
    const int bi = index[e.i], bj = index[e.j];
    const double w = e.tau;
    if (bi >= 0) trip.emplace_back(bi, bi, w);
    if (bj >= 0) trip.emplace_back(bj, bj, w);
    if (bi >= 0 && bj >= 0) {
      trip.emplace_back(bi, bj, -w);
      trip.emplace_back(bj, bi, -w);
    }
  }
  Eigen::SparseMatrix<double> L(n, n);
  L.setFromTriplets(trip.begin(), trip.end());
  // Small graphs: dense LDLᵀ (cheaper than any sparse analysis below ~30 poses).
  const bool dense = n <= kDenseChordalMaxPoses;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> P1, P3;  // new index = P·old
  if (!dense) {
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> amd_inverse;
    Eigen::AMDOrdering<int>()(L, amd_inverse);  // amd_inverse: new → old
    P1 = amd_inverse.inverse();
    P3.resize(3 * n);
    for (int k = 0; k < n; ++k)
      for (int u = 0; u < 3; ++u) P3.indices()[3 * k + u] = 3 * P1.indices()[k] + u;
  }
  // Solves A X = B (A symmetric positive definite, both triangles stored) with the ordering P.
  auto solveSpd = [dense](const Eigen::SparseMatrix<double>& A, const Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int>& P,
                          const Eigen::MatrixXd& B, Eigen::MatrixXd* X) -> bool {
    if (dense) {
      const Eigen::MatrixXd A_dense = A;
      const Eigen::LDLT<Eigen::MatrixXd> ldlt(A_dense);
      const Eigen::VectorXd d = ldlt.vectorD();
      if (ldlt.info() != Eigen::Success || (d.array() <= 1e-12 * d.cwiseAbs().maxCoeff()).any()) return false;
      *X = ldlt.solve(B);
      return true;
    }
    Eigen::SparseMatrix<double> Ap(A.rows(), A.cols());
    Ap.selfadjointView<Eigen::Lower>() = A.selfadjointView<Eigen::Lower>().twistedBy(P);
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::NaturalOrdering<int>> ldlt(Ap);
    if (ldlt.info() != Eigen::Success) return false;
    const Eigen::VectorXd d = ldlt.vectorD();
    if ((d.array() <= 1e-12 * d.cwiseAbs().maxCoeff()).any()) return false;
    const Eigen::MatrixXd PB = P * B;
    *X = P.transpose() * Eigen::MatrixXd(ldlt.solve(PB));
    return true;
  };

  // --- 1. rotations. Residual per row a of the R's: x_j − R̃ᵀ x_i (x_k = row a of R_k, as column).
  trip.clear();
  trip.reserve(edges.size() * 36);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(3 * n, 3);
  auto addBlock = [&trip](int r, int c, const Eigen::Matrix3d& B) {
    for (int u = 0; u < 3; ++u)
      for (int v = 0; v < 3; ++v)
        if (B(u, v) != 0.0) trip.emplace_back(3 * r + u, 3 * c + v, B(u, v));
  };
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  for (const ChordalEdge& e : edges) {
    const int bi = index[e.i], bj = index[e.j];
    const double k = e.kappa;
    if (bi >= 0) addBlock(bi, bi, k * I);
    if (bj >= 0) addBlock(bj, bj, k * I);
    if (bi >= 0 && bj >= 0) {
      addBlock(bj, bi, -k * e.R_i_j.transpose());
      addBlock(bi, bj, -k * e.R_i_j);
    } else if (bi < 0 && bj >= 0) {
      b.block<3, 3>(3 * bj, 0) += k * e.R_i_j.transpose();  // x_i^a = e_a
    } else if (bj < 0 && bi >= 0) {
      b.block<3, 3>(3 * bi, 0) += k * e.R_i_j;              // x_j^a = e_a
    }
  }
  Eigen::SparseMatrix<double> H(3 * n, 3 * n);
  H.setFromTriplets(trip.begin(), trip.end());
  Eigen::MatrixXd X;
  if (!solveSpd(H, P3, b, &X)) {
    return Status::NumericalError(
        "chordal initialisation: the rotation system is singular (is the pose graph connected?)");
  }
  std::vector<Eigen::Matrix3d> R(num_poses, I);
  for (int k = 0; k < num_poses; ++k) {
    if (index[k] < 0) continue;
    const Eigen::Matrix3d M = X.block<3, 3>(3 * index[k], 0).transpose();
    if (!M.allFinite()) return Status::NumericalError("chordal initialisation: non-finite rotation");
    R[k] = projectToSO3(M);
  }

  // --- 2. translations: residual t_j − t_i − R_i t̃_ij, weight τ; coordinates decouple (matrix L).
  Eigen::MatrixXd bt = Eigen::MatrixXd::Zero(n, 3);
  for (const ChordalEdge& e : edges) {
    const int bi = index[e.i], bj = index[e.j];
    const double w = e.tau;
    const Eigen::Vector3d c = R[e.i] * e.t_i_j;
    if (bi >= 0) bt.row(bi) -= w * c.transpose();
    if (bj >= 0) bt.row(bj) += w * c.transpose();
  }
  Eigen::MatrixXd T;
  if (!solveSpd(L, P1, bt, &T)) {
    return Status::NumericalError(
        "chordal initialisation: the translation system is singular (is the pose graph connected?)");
  }
  std::vector<SE3d> out(num_poses);
  for (int k = 0; k < num_poses; ++k) {
    const Eigen::Vector3d t = index[k] < 0 ? Eigen::Vector3d::Zero() : Eigen::Vector3d(T.row(index[k]).transpose());
    if (!t.allFinite()) return Status::NumericalError("chordal initialisation: non-finite translation");
    out[k] = SE3d(SO3d(R[k]), t);
  }
  return out;
}

}  // namespace lvi::backend
