#include "lvi/backend/optimality_certificate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace lvi::backend {

Status CertificateOptions::validate() const {
  if (!(eigenvalue_tolerance >= 0) || !std::isfinite(eigenvalue_tolerance)) {
    return Status::InvalidArgument("CertificateOptions: eigenvalue_tolerance must be finite and >= 0");
  }
  if (bisection_steps < 0) return Status::InvalidArgument("CertificateOptions: bisection_steps must be >= 0");
  return Status::Ok();
}

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using SpMat = Eigen::SparseMatrix<double>;

struct Edge {
  int i, j;
  MatrixXd R;   // d×d
  VectorXd t;   // d
  double kappa, tau;
};

// F(X) = Σ κ‖R_j − R_i R̃‖² + τ‖t_j − t_i − R_i t̃‖².
double objectiveOf(const std::vector<MatrixXd>& R, const std::vector<VectorXd>& t, const std::vector<Edge>& edges) {
  double f = 0;
  for (const Edge& e : edges) {
    f += e.kappa * (R[e.j] - R[e.i] * e.R).squaredNorm() + e.tau * (t[e.j] - t[e.i] - R[e.i] * e.t).squaredNorm();
  }
  return f;
}

}  // namespace

Expected<OptimalityCertificate> certifyOptimality(const std::vector<SE3d>& poses,
                                                  const std::vector<ChordalEdge>& in_edges, int d,
                                                  const CertificateOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  LVI_RETURN_IF_ERROR(options.validate());
  if (d != 2 && d != 3) return Status::InvalidArgument("certifyOptimality: dimension must be 2 or 3");
  const int n = static_cast<int>(poses.size());
  if (n < 2) return Status::InvalidArgument("certifyOptimality: need at least two poses");
  if (in_edges.empty()) return Status::InvalidArgument("certifyOptimality: no edges");

  std::vector<MatrixXd> R(n);
  std::vector<VectorXd> t(n);
  for (int k = 0; k < n; ++k) {
    const Eigen::Matrix3d Rk = poses[k].rotationMatrix();
    if (!Rk.allFinite() || !poses[k].translation().allFinite()) {
      return Status::InvalidArgument("certifyOptimality: non-finite pose " + std::to_string(k));
    }
    R[k] = Rk.topLeftCorner(d, d);
    t[k] = poses[k].translation().head(d);
  }
  std::vector<Edge> edges;
  edges.reserve(in_edges.size());
  for (const ChordalEdge& e : in_edges) {
    if (e.i < 0 || e.j < 0 || e.i >= n || e.j >= n || e.i == e.j) {
      return Status::InvalidArgument("certifyOptimality: edge with an invalid pose index");
    }
    if (!(e.kappa > 0) || !(e.tau > 0) || !std::isfinite(e.kappa) || !std::isfinite(e.tau) ||
        !e.R_i_j.allFinite() || !e.t_i_j.allFinite()) {
      return Status::InvalidArgument("certifyOptimality: edge with a non-positive weight or non-finite data");
    }
    edges.push_back({e.i, e.j, e.R_i_j.topLeftCorner(d, d), e.t_i_j.head(d), e.kappa, e.tau});
  }

  OptimalityCertificate c;
  c.dimension = d;
  c.num_poses = n;
  c.objective_input = objectiveOf(R, t, edges);

  // Unknowns of one row of X: translations of poses 1..n-1 (pose 0 anchored), then the rows of
  // the R_i's: index (n − 1) + d·i + col.
  const int nt = n - 1;
  const int N = nt + d * n;
  c.matrix_size = N;
  auto tix = [](int k) { return k - 1; };  // −1 for the anchor
  auto rix = [nt, d](int k, int col) { return nt + d * k + col; };

  // Weighted translation Laplacian (anchored), for the optimal translations.
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(edges.size() * (4 + 2 * d + 2 * d * d + d * d));
  for (const Edge& e : edges) {
    const int a = tix(e.i), b = tix(e.j);
    if (a >= 0) trip.emplace_back(a, a, e.tau);
    if (b >= 0) trip.emplace_back(b, b, e.tau);
    if (a >= 0 && b >= 0) {
      trip.emplace_back(a, b, -e.tau);
      trip.emplace_back(b, a, -e.tau);
    }
  }
  if (options.optimal_translations) {
    SpMat L(nt, nt);
    L.setFromTriplets(trip.begin(), trip.end());
    MatrixXd rhs = MatrixXd::Zero(nt, d);
    for (const Edge& e : edges) {
      const VectorXd cvec = R[e.i] * e.t;
      if (tix(e.i) >= 0) rhs.row(tix(e.i)) -= e.tau * cvec.transpose();
      if (tix(e.j) >= 0) rhs.row(tix(e.j)) += e.tau * cvec.transpose();
    }
    Eigen::SimplicialLDLT<SpMat> ldlt(L);
    if (ldlt.info() != Eigen::Success || (ldlt.vectorD().array() <= 0.0).any()) {
      return Status::NumericalError("certifyOptimality: translation Laplacian is singular (graph not connected?)");
    }
    const MatrixXd T = ldlt.solve(rhs);
    t[0].setZero();
    for (int k = 1; k < n; ++k) t[k] = T.row(tix(k)).transpose();
    if (!T.allFinite()) return Status::NumericalError("certifyOptimality: non-finite optimal translations");
  }
  c.objective = objectiveOf(R, t, edges);

  // Data matrix M (row formulation: y_i = row of R_i, F = Σ_rows xᵀ M x) and the gradient
  // (X M) edge by edge: G_i = (X M)_{rot i} (d×d), g_i = (X M)_{t i} (d).
  std::vector<MatrixXd> G(n, MatrixXd::Zero(d, d));
  std::vector<VectorXd> g(n, VectorXd::Zero(d));
  auto addBlock = [&trip](int r0, int c0, const MatrixXd& B) {
    for (int u = 0; u < B.rows(); ++u)
      for (int v = 0; v < B.cols(); ++v)
        if (B(u, v) != 0.0) trip.emplace_back(r0 + u, c0 + v, B(u, v));
  };
  const MatrixXd I = MatrixXd::Identity(d, d);
  for (const Edge& e : edges) {
    const double k = e.kappa, w = e.tau;
    // κ‖y_j − y_i R̃‖²: (i,i) κI (R̃R̃ᵀ = I), (j,j) κI, (i,j) −κR̃, (j,i) −κR̃ᵀ.
    addBlock(rix(e.i, 0), rix(e.i, 0), k * I + w * e.t * e.t.transpose());
    addBlock(rix(e.j, 0), rix(e.j, 0), k * I);
    addBlock(rix(e.i, 0), rix(e.j, 0), -k * e.R);
    addBlock(rix(e.j, 0), rix(e.i, 0), -k * e.R.transpose());
    // τ(t_j − t_i − y_i t̃)²: the Laplacian (already in trip) and the couplings t ↔ y_i.
    const MatrixXd tt = w * e.t.transpose();  // 1×d
    if (tix(e.i) >= 0) {
      addBlock(tix(e.i), rix(e.i, 0), tt);
      addBlock(rix(e.i, 0), tix(e.i), tt.transpose());
    }
    if (tix(e.j) >= 0) {
      addBlock(tix(e.j), rix(e.i, 0), -tt);
      addBlock(rix(e.i, 0), tix(e.j), -tt.transpose());
    }
    const MatrixXd Er = R[e.j] - R[e.i] * e.R;
    const VectorXd et = t[e.j] - t[e.i] - R[e.i] * e.t;
    G[e.j] += k * Er;
    G[e.i] -= k * Er * e.R.transpose() + w * et * e.t.transpose();
    g[e.j] += w * et;
    g[e.i] -= w * et;
  }
  // Λ_i = Sym(R_iᵀ G_i); S = M − blkdiag(0, Λ).
  double grad_sq = 0;
  for (int k = 0; k < n; ++k) {
    const MatrixXd RtG = R[k].transpose() * G[k];
    const MatrixXd Lk = 0.5 * (RtG + RtG.transpose());
    c.dual_bound += Lk.trace();
    grad_sq += (G[k] - R[k] * Lk).squaredNorm();
    if (k > 0) grad_sq += g[k].squaredNorm();  // the anchor's translation is not an unknown
    addBlock(rix(k, 0), rix(k, 0), -Lk);
  }
  c.gradient_norm = std::sqrt(grad_sq);
  for (int r = 0; r < N; ++r) trip.emplace_back(r, r, 0.0);  // every diagonal entry stored
  SpMat S(N, N);
  S.setFromTriplets(trip.begin(), trip.end());  // sums duplicates
  S.makeCompressed();
  // Pointers to the rotation diagonal entries (present: κI blocks minus Λ, kept even if 0).
  std::vector<double*> diag;
  std::vector<double> diag0;
  double scale = 0;
  for (int r = 0; r < N; ++r) {
    double& v = S.coeffRef(r, r);
    scale = std::max(scale, std::abs(v));
    if (r >= nt) {
      diag.push_back(&v);
      diag0.push_back(v);
    }
  }
  if (!(scale > 0) || !std::isfinite(scale)) return Status::NumericalError("certifyOptimality: degenerate data matrix");

  Eigen::SimplicialLDLT<SpMat> ldlt;
  ldlt.analyzePattern(S);
  auto positiveDefinite = [&](double delta) {
    for (size_t q = 0; q < diag.size(); ++q) *diag[q] = diag0[q] + delta;
    ldlt.factorize(S);
    ++c.factorizations;
    return ldlt.info() == Eigen::Success && (ldlt.vectorD().array() > 0.0).all();
  };

  const double eta = options.eigenvalue_tolerance;
  c.certified = positiveDefinite(eta);
  c.lower_bound = c.certified ? c.dual_bound - eta * d * n : -std::numeric_limits<double>::infinity();
  // Bracket λ_min: PD at δ ⇔ λ_min > −δ.
  double lo_fail = 0, hi_pd = 0;  // δ values: largest known failing, smallest known PD
  bool have_fail = false, have_pd = false;
  if (c.certified) {
    hi_pd = eta;
    have_pd = true;
  } else {
    lo_fail = eta;
    have_fail = true;
  }
  if (options.bisection_steps > 0) {
    const double floor_delta = 1e-14 * scale;
    if (!have_pd) {
      double delta = std::max(eta, floor_delta) * 10;
      for (int s = 0; s < 80 && !have_pd; ++s, delta *= 10) {
        if (positiveDefinite(delta)) {
          hi_pd = delta;
          have_pd = true;
        } else {
          lo_fail = delta;
          have_fail = true;
        }
      }
      if (!have_pd) return Status::NumericalError("certifyOptimality: no shift makes S definite (graph not connected?)");
    }
    if (!have_fail) {
      if (!(hi_pd > floor_delta) || positiveDefinite(floor_delta)) {
        hi_pd = std::min(hi_pd, floor_delta);
      } else {
        lo_fail = floor_delta;
        have_fail = true;
      }
    }
    for (int s = 0; have_fail && s < options.bisection_steps && hi_pd > 1.05 * lo_fail; ++s) {
      const double mid = std::sqrt(std::max(lo_fail, 1e-300) * hi_pd);
      if (positiveDefinite(mid)) hi_pd = mid;
      else lo_fail = mid;
    }
  }
  c.lambda_min_lower = have_pd ? -hi_pd : -std::numeric_limits<double>::infinity();
  c.lambda_min_upper = have_fail ? -lo_fail : 0.0;
  c.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return c;
}

Expected<OptimalityCertificate> certifyOptimality(const PoseGraphFile& graph, const std::map<PoseId, SE3d>& poses,
                                                  const CertificateOptions& options) {
  std::map<PoseId, int> index;
  std::vector<SE3d> X;
  for (const auto& [id, T] : graph.vertices) {
    auto it = poses.find(id);
    if (it == poses.end()) return Status::NotFound("certifyOptimality: no estimate for vertex " + std::to_string(id));
    index[id] = static_cast<int>(X.size());
    X.push_back(it->second);
  }
  std::vector<ChordalEdge> edges;
  edges.reserve(graph.edges.size());
  for (const GraphEdge& e : graph.edges) {
    auto a = index.find(e.i), b = index.find(e.j);
    if (a == index.end() || b == index.end()) return Status::NotFound("certifyOptimality: edge to an unknown vertex");
    ChordalEdge ce;
    ce.i = a->second;
    ce.j = b->second;
    ce.R_i_j = e.T_i_j.rotationMatrix();
    ce.t_i_j = e.T_i_j.translation();
    ce.kappa = e.kappa;
    ce.tau = e.tau;
    edges.push_back(ce);
  }
  return certifyOptimality(X, edges, graph.planar ? 2 : 3, options);
}

}  // namespace lvi::backend
