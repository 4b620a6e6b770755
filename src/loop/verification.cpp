#include "lvi/loop/verification.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Eigenvalues>

#include "lvi/lidar/plane_fit.hpp"
#include "lvi/lidar/point_to_plane.hpp"
#include "lvi/lidar/preprocess.hpp"
#include "lvi/lidar/scan_to_map.hpp"
#include "lvi/lidar/voxel_map.hpp"

#if LVI_LOOP_HAVE_NANOFLANN
#include <nanoflann.hpp>
#endif

namespace lvi::loop {

namespace {
using Mat6 = Eigen::Matrix<double, 6, 6>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec3 = Eigen::Vector3d;

bool positive(double x) { return x > 0.0 && std::isfinite(x); }

// Range-gated, downsampled points as double vectors.
std::vector<Vec3> condition(const PointCloud& in, double min_range, double max_range, double voxel) {
  PointCloud gated;
  gated.reserve(in.size());
  for (const LidarPoint& p : in.points) {
    if (!p.p.allFinite()) continue;
    const double r = p.p.cast<double>().norm();
    if (r >= min_range && r <= max_range) gated.push_back(p);
  }
  PointCloud ds;
  if (voxel > 0.0) voxelDownsample(gated, voxel, &ds);
  else ds = std::move(gated);
  std::vector<Vec3> out;
  out.reserve(ds.size());
  for (const LidarPoint& p : ds.points) out.push_back(p.p.cast<double>());
  return out;
}

#if !LVI_LOOP_HAVE_NANOFLANN
Expected<VoxelMap> makeMap(const std::vector<Vec3>& pts, double voxel, int layers) {
  VoxelMapConfig mc;
  mc.voxel_size = voxel;
  mc.neighbour_layers = layers;
  mc.max_points_per_voxel = 20;
  mc.min_point_distance = 0.05;
  mc.max_distance = 1e4;  // removeFar() is never called: only the index range matters
  auto map = VoxelMap::create(mc);
  if (!map.ok()) return map.status();
  map->insert(pts);
  return map;
}
#endif

// k nearest match points within a radius. With nanoflann: one k-d tree over all the (downsampled)
// match points, shared by the coarse and fine stages — a query costs O(log n) instead of the ~125
// voxel probes of a VoxelMap with two neighbour layers, which dominated the verification's time
// (callgrind/perf: VoxelMap::knn ~95 %). Without nanoflann: a VoxelMap of cell `voxel`.
class NeighbourIndex {
 public:
  static Expected<NeighbourIndex> create(std::vector<Vec3> pts, double voxel, int layers) {
    NeighbourIndex n;
#if LVI_LOOP_HAVE_NANOFLANN
    (void)voxel;
    (void)layers;
    n.tree_ = std::make_unique<Tree>(std::move(pts));
#else
    auto map = makeMap(pts, voxel, layers);
    if (!map.ok()) return map.status();
    n.map_.emplace(std::move(map).value());
#endif
    return n;
  }
  // Like VoxelMap::knn: up to k neighbours within max_dist, sorted by distance; returns the count.
  int knn(const Vec3& q, int k, double max_dist, Vec3* out, double* d2) const {
#if LVI_LOOP_HAVE_NANOFLANN
    constexpr int kMax = 32;
    k = std::min(k, kMax);
    if (tree_->pts.empty() || k <= 0) return 0;
    std::uint32_t idx[kMax];
    double dist[kMax];
    nanoflann::KNNResultSet<double, std::uint32_t, int> rs(k);
    rs.init(idx, dist);
    dist[k - 1] = max_dist * max_dist;  // radius bound: farther points are never admitted
    tree_->index.findNeighbors(rs, q.data(), nanoflann::SearchParams(32, 0.0f, false));
    const int n = rs.size();
    for (int i = 0; i < n; ++i) {
      out[i] = tree_->pts[idx[i]];
      d2[i] = dist[i];
    }
    return n;
#else
    return map_->knn(q, k, max_dist, out, d2);
#endif
  }

 private:
#if LVI_LOOP_HAVE_NANOFLANN
  struct Tree {
    explicit Tree(std::vector<Vec3> p) : pts(std::move(p)), adaptor{&pts},
        index(3, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10)) { index.buildIndex(); }
    struct Adaptor {
      const std::vector<Vec3>* p;
      std::size_t kdtree_get_point_count() const { return p->size(); }
      double kdtree_get_pt(std::size_t i, std::size_t d) const { return (*p)[i][static_cast<int>(d)]; }
      template <class BBox>
      bool kdtree_get_bbox(BBox&) const { return false; }
    };
    std::vector<Vec3> pts;
    Adaptor adaptor;
    nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Adaptor>, Adaptor, 3,
                                        std::uint32_t> index;
  };
  std::unique_ptr<Tree> tree_;  // heap: the index points at pts and adaptor, which must not move
#else
  std::optional<VoxelMap> map_;
#endif
};

// associatePlanes() (lvi/lidar/scan_to_map.hpp) on a NeighbourIndex, for the points
// q[first], q[first + stride], ...: plane fits to k neighbours, gated by |r| ≤ max_residual.
void associate(const NeighbourIndex& index, const std::vector<Vec3>& q, std::size_t stride,
               const SE3d& T, const ScanToMapConfig& sc, std::vector<PlaneCorrespondence>* out) {
  out->clear();
  constexpr int kMax = 32;
  Vec3 nb[kMax];
  double d2[kMax];
  const int k = std::min(sc.num_neighbours, kMax);
  const Eigen::Matrix3d R = T.rotationMatrix();
  const Vec3 t = T.translation();
  Plane<double> plane;
  for (std::size_t i = 0; i < q.size(); i += stride) {
    const Vec3 p = R * q[i] + t;
    if (index.knn(p, k, sc.max_neighbour_distance, nb, d2) < k) continue;
    if (fitPlane(nb, static_cast<std::size_t>(k), sc.plane, &plane) != PlaneFitResult::kOk) continue;
    if (!(std::abs(plane.signedDistance(p)) <= sc.max_residual)) continue;
    PlaneCorrespondence c;
    c.index = static_cast<std::uint32_t>(i);
    c.n_world = plane.normal;
    c.q_world = plane.centroid;
    c.variance = 1.0;
    out->push_back(c);
  }
}

struct EdgeLine {
  std::uint32_t index;
  Vec3 c, d;  // centre and unit direction (match frame)
};

// Lines through the match's edge points near each transformed query edge point.
void associateEdges(const NeighbourIndex& edge_map, const std::vector<Vec3>& q_edges, const SE3d& T,
                    double max_dist, double max_residual, std::vector<EdgeLine>* out) {
  out->clear();
  Vec3 nb[5];
  double d2[5];
  for (std::uint32_t i = 0; i < q_edges.size(); ++i) {
    const Vec3 p = T * q_edges[i];
    const int n = edge_map.knn(p, 5, max_dist, nb, d2);
    if (n < 3) continue;
    Vec3 c = Vec3::Zero();
    for (int k = 0; k < n; ++k) c += nb[k];
    c /= n;
    Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
    for (int k = 0; k < n; ++k) S += (nb[k] - c) * (nb[k] - c).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(S);
    const Vec3 ev = es.eigenvalues();  // ascending
    if (!(ev[2] > 3.0 * ev[1])) continue;  // not a line
    const Vec3 d = es.eigenvectors().col(2).normalized();
    const Vec3 e = (Eigen::Matrix3d::Identity() - d * d.transpose()) * (p - c);
    if (e.norm() > max_residual) continue;
    out->push_back({i, c, d});
  }
}

std::string fmt(const char* f, double a, double b) {
  char buf[160];
  std::snprintf(buf, sizeof(buf), f, a, b);
  return buf;
}
}  // namespace

Status VerificationConfig::validate() const {
  const char* w = "VerificationConfig: ";
  if (!(query_voxel_size >= 0.0) || !(match_voxel_size >= 0.0))
    return Status::InvalidArgument(std::string(w) + "voxel sizes must be >= 0 [m]");
  if (!(min_range >= 0.0) || !(max_range > min_range))
    return Status::InvalidArgument(std::string(w) + "need 0 <= min_range < max_range [m]");
  if (!positive(coarse_neighbour_distance) || !positive(coarse_max_residual) ||
      !positive(coarse_plane_thickness) || !positive(fine_neighbour_distance) ||
      !positive(fine_max_residual) || !positive(fine_plane_thickness))
    return Status::InvalidArgument(std::string(w) + "stage distances must be > 0 [m]");
  if (num_neighbours < 3 || num_neighbours > 32)
    return Status::InvalidArgument(std::string(w) + "num_neighbours must be in [3, 32]");
  if (!(min_plane_spread >= 0.0 && min_plane_spread < 1.0))
    return Status::InvalidArgument(std::string(w) + "min_plane_spread must be in [0, 1)");
  if (max_iterations < 1) return Status::InvalidArgument(std::string(w) + "max_iterations must be >= 1");
  if (coarse_point_stride < 1)
    return Status::InvalidArgument(std::string(w) + "coarse_point_stride must be >= 1");
  if (!(early_reject_ratio >= 0.0 && early_reject_ratio <= 1.0))
    return Status::InvalidArgument(std::string(w) + "early_reject_ratio must be in [0, 1]");
  if (!positive(convergence_translation) || !positive(convergence_rotation))
    return Status::InvalidArgument(std::string(w) + "convergence thresholds must be > 0");
  if (use_edge_features) {
    if (!(edge_weight >= 0.0) || !positive(edge_neighbour_distance))
      return Status::InvalidArgument(std::string(w) + "edge_weight >= 0 and edge_neighbour_distance > 0");
    LVI_RETURN_IF_ERROR(loam.validate());
  }
  if (!positive(inlier_distance) || !positive(max_fitness))
    return Status::InvalidArgument(std::string(w) + "inlier_distance and max_fitness must be > 0 [m]");
  if (!(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0))
    return Status::InvalidArgument(std::string(w) + "min_inlier_ratio must be in [0, 1]");
  if (!positive(max_correction_translation))
    return Status::InvalidArgument(std::string(w) + "max_correction_translation must be > 0 [m]");
  if (!(min_structure_ratio >= 0.0 && min_structure_ratio <= 1.0))
    return Status::InvalidArgument(std::string(w) + "min_structure_ratio must be in [0, 1]");
  if (!(min_translation_observability >= 0.0 && min_translation_observability <= 1.0))
    return Status::InvalidArgument(std::string(w) + "min_translation_observability must be in [0, 1]");
  if (!(min_information_eigenvalue >= 0.0) || !positive(information_scale))
    return Status::InvalidArgument(std::string(w) + "min_information_eigenvalue >= 0, information_scale > 0");
  return Status::Ok();
}

Expected<LoopVerifier> LoopVerifier::create(const VerificationConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  return LoopVerifier(config);
}

SE3d initialGuess(const LoopCandidate& c) {
  if (c.T_match_query) return *c.T_match_query;
  return SE3d(SO3d::exp(Vec3(0.0, 0.0, c.yaw)), Vec3::Zero());
}

Expected<LoopConstraint> LoopVerifier::verify(const PointCloud& query_lidar,
                                              const PointCloud& match_lidar,
                                              const LoopCandidate& candidate) const {
  const VerificationConfig& cfg = config_;
  if (query_lidar.empty()) return Status::InvalidArgument("LoopVerifier: empty query cloud");
  if (match_lidar.empty()) return Status::InvalidArgument("LoopVerifier: empty match cloud");
  const SE3d T0 = initialGuess(candidate);
  if (!T0.isFinite()) return Status::InvalidArgument("LoopVerifier: non-finite initial guess");

  const std::vector<Vec3> q = condition(query_lidar, cfg.min_range, cfg.max_range, cfg.query_voxel_size);
  const std::vector<Vec3> m = condition(match_lidar, cfg.min_range, cfg.max_range, cfg.match_voxel_size);
  if (q.size() < 10 || m.size() < 10)
    return Status::InvalidArgument("LoopVerifier: fewer than 10 points within [min_range, max_range] (query " +
                                   std::to_string(q.size()) + ", match " + std::to_string(m.size()) + ")");

  LoopConstraint out;
  out.query_id = candidate.query_id;
  out.match_id = candidate.match_id;
  out.T_match_query_initial = T0;
  out.num_query_points = q.size();

  auto coarse = NeighbourIndex::create(m, 0.5 * cfg.coarse_neighbour_distance, 2);
  if (!coarse.ok()) return coarse.status();
#if LVI_LOOP_HAVE_NANOFLANN
  const NeighbourIndex* fine = &coarse.value();  // one k-d tree serves every search radius
#else
  auto fine_map = NeighbourIndex::create(m, 0.5 * cfg.fine_neighbour_distance, 2);
  if (!fine_map.ok()) return fine_map.status();
  const NeighbourIndex* fine = &fine_map.value();
#endif

  // Edge features (from the raw clouds: the ring order matters).
  std::vector<Vec3> q_edges;
  std::optional<NeighbourIndex> edge_map;
  if (cfg.use_edge_features && cfg.edge_weight > 0.0) {
    LoamFeatures fq, fm;
    LVI_RETURN_IF_ERROR(extractLoamFeatures(query_lidar, cfg.loam, &fq));
    LVI_RETURN_IF_ERROR(extractLoamFeatures(match_lidar, cfg.loam, &fm));
    auto in_range = [&](const Vec3& p) { const double r = p.norm(); return r >= cfg.min_range && r <= cfg.max_range; };
    for (const Vec3& p : fq.edges) if (in_range(p)) q_edges.push_back(p);
    std::vector<Vec3> me;
    for (const Vec3& p : fm.edges) if (in_range(p)) me.push_back(p);
    auto em = NeighbourIndex::create(std::move(me), cfg.edge_neighbour_distance, 1);
    if (!em.ok()) return em.status();
    edge_map.emplace(std::move(em).value());
  }

  SE3d T = T0;
  std::vector<PlaneCorrespondence> corr;
  std::vector<EdgeLine> lines;
  for (int stage = 0; stage < 2; ++stage) {
    const bool is_fine = stage == 1;
    ScanToMapConfig sc;
    sc.num_neighbours = cfg.num_neighbours;
    sc.max_neighbour_distance = is_fine ? cfg.fine_neighbour_distance : cfg.coarse_neighbour_distance;
    sc.max_residual = is_fine ? cfg.fine_max_residual : cfg.coarse_max_residual;
    sc.plane.max_point_distance = is_fine ? cfg.fine_plane_thickness : cfg.coarse_plane_thickness;
    sc.point_sigma = 1.0;
    sc.plane.min_spread_ratio = cfg.min_plane_spread;
    const NeighbourIndex& map = is_fine ? *fine : *coarse;
    const std::size_t stride = is_fine ? 1 : static_cast<std::size_t>(cfg.coarse_point_stride);
    bool converged = false;
    for (int it = 0; it < cfg.max_iterations; ++it) {
      associate(map, q, stride, T, sc, &corr);
      if (corr.size() < 6) {
        out.T_match_query = T;
        out.reason = "rejected: only " + std::to_string(corr.size()) + " plane correspondences";
        return out;
      }
      if (is_fine && it == 0 && cfg.early_reject_ratio > 0.0) {
        // After the coarse stage: a true pair is already close to its final inlier ratio.
        std::size_t near = 0;
        for (const PlaneCorrespondence& c : corr)
          if (std::abs(c.n_world.dot(T * q[c.index] - c.q_world)) <= cfg.inlier_distance) ++near;
        const double ratio = static_cast<double>(near) / static_cast<double>(q.size());
        if (ratio < cfg.early_reject_ratio * cfg.min_inlier_ratio) {
          out.T_match_query = T;
          out.inlier_ratio = ratio;
          out.reason = fmt("rejected early: inlier ratio %.3f after the coarse stage (< %.3f)", ratio,
                           cfg.early_reject_ratio * cfg.min_inlier_ratio);
          return out;
        }
      }
      Mat6 H = Mat6::Zero();
      Vec6 b = Vec6::Zero();
      Eigen::Matrix<double, 1, 6> J;
      const SE3d I;
      for (const PlaneCorrespondence& c : corr) {
        const PointToPlaneResidual<double> res(q[c.index], c.n_world, c.q_world);
        const double r = res(T, I, &J);
        H.noalias() += J.transpose() * J;
        b.noalias() += J.transpose() * r;
      }
      if (is_fine && edge_map) {
        associateEdges(*edge_map, q_edges, T, cfg.edge_neighbour_distance, sc.max_residual, &lines);
        const Eigen::Matrix3d R = T.rotationMatrix();
        for (const EdgeLine& l : lines) {
          const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - l.d * l.d.transpose();
          const Vec3 e = P * (T * q_edges[l.index] - l.c);
          Eigen::Matrix<double, 3, 6> Je;
          Je.leftCols<3>() = -P * R * SO3d::hat(q_edges[l.index]);
          Je.rightCols<3>() = P * R;
          H.noalias() += cfg.edge_weight * Je.transpose() * Je;
          b.noalias() += cfg.edge_weight * Je.transpose() * e;
        }
        out.num_edge_matches = lines.size();
      }
      const Vec6 delta = -H.ldlt().solve(b);
      if (!delta.allFinite()) return Status::NumericalError("LoopVerifier: singular normal equations");
      T = T * SE3d::exp(delta);
      ++out.iterations;
      if (delta.head<3>().norm() < cfg.convergence_rotation &&
          delta.tail<3>().norm() < cfg.convergence_translation) {
        converged = true;
        break;
      }
    }
    if (is_fine) out.converged = converged;
  }

  // Final association at the solution: inliers, fitness, information.
  {
    ScanToMapConfig sc;
    sc.num_neighbours = cfg.num_neighbours;
    sc.max_neighbour_distance = cfg.fine_neighbour_distance;
    sc.max_residual = cfg.fine_max_residual;
    sc.plane.max_point_distance = cfg.fine_plane_thickness;
    sc.plane.min_spread_ratio = cfg.min_plane_spread;
    associate(*fine, q, 1, T, sc, &corr);
  }
  Mat6 H = Mat6::Zero();
  double sum_r2 = 0.0;
  std::size_t inliers = 0, structure = 0;
  Eigen::Matrix<double, 1, 6> J;
  const SE3d I;
  for (const PlaneCorrespondence& c : corr) {
    const PointToPlaneResidual<double> res(q[c.index], c.n_world, c.q_world);
    const double r = res(T, I, &J);
    if (std::abs(r) > cfg.inlier_distance) continue;
    if (std::abs(c.n_world.z()) < 0.7) ++structure;
    H.noalias() += J.transpose() * J;
    sum_r2 += r * r;
    ++inliers;
  }
  out.T_match_query = T;
  out.num_inliers = inliers;
  out.inlier_ratio = static_cast<double>(inliers) / static_cast<double>(q.size());
  out.structure_ratio = static_cast<double>(structure) / static_cast<double>(q.size());
  out.fitness = inliers > 0 ? std::sqrt(sum_r2 / inliers) : 0.0;
  if (inliers > 6) {
    const double var = std::max(sum_r2 / static_cast<double>(inliers - 6), 1e-8);
    out.information = cfg.information_scale * H / var;
  }
  {
    const Eigen::Vector3d ev =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(out.information.bottomRightCorner<3, 3>()).eigenvalues();
    out.translation_observability = ev[2] > 0.0 ? std::max(0.0, ev[0]) / ev[2] : 0.0;
  }
  const double correction = (T0.inverse() * T).translation().norm();
  const double min_eig = Eigen::SelfAdjointEigenSolver<Mat6>(out.information).eigenvalues()[0];

  const std::string nums = fmt("fitness %.3f m, inlier ratio %.2f", out.fitness, out.inlier_ratio) +
                           ", " + std::to_string(inliers) + " inliers, " +
                           std::to_string(out.iterations) + " iterations" +
                           fmt(", structure ratio %.2f, observability %.4f", out.structure_ratio,
                               out.translation_observability);
  if (!out.converged) out.reason = "rejected: not converged (" + nums + ")";
  else if (inliers < cfg.min_inliers || inliers <= 6) out.reason = "rejected: too few inliers (" + nums + ")";
  else if (out.fitness > cfg.max_fitness) out.reason = "rejected: fitness above max (" + nums + ")";
  else if (out.inlier_ratio < cfg.min_inlier_ratio) out.reason = "rejected: inlier ratio below min (" + nums + ")";
  else if (out.structure_ratio < cfg.min_structure_ratio)
    out.reason = "rejected: structure ratio below min (" + nums + ")";
  else if (out.translation_observability < cfg.min_translation_observability)
    out.reason = "rejected: translation not observable (" + nums + ")";
  else if (correction > cfg.max_correction_translation)
    out.reason = "rejected: moved " + fmt("%.2f m from the guess (max %.2f m)", correction, cfg.max_correction_translation);
  else if (cfg.min_information_eigenvalue > 0.0 && min_eig < cfg.min_information_eigenvalue)
    out.reason = "rejected: degenerate (smallest information eigenvalue " + fmt("%.3g < %.3g)", min_eig, cfg.min_information_eigenvalue);
  else {
    out.accepted = true;
    out.reason = "accepted (" + nums + ")";
  }
  return out;
}

}  // namespace lvi::loop
