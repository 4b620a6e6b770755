#include "lvi/eval/ate.hpp"

#include <cmath>
#include <string>

#include <Eigen/Eigenvalues>

#include "lvi/eval/association.hpp"
#include "lvi/eval/kitti_metrics.hpp"

namespace lvi::eval {
namespace {
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

Status checkPair(const std::vector<SE3d>& gt, const std::vector<SE3d>& est, const char* fn) {
  if (gt.empty() || est.empty()) return Status::InvalidArgument(std::string(fn) + ": empty trajectory");
  if (gt.size() != est.size()) {
    return Status::InvalidArgument(std::string(fn) + ": " + std::to_string(gt.size()) + " ground-truth poses but " +
                                   std::to_string(est.size()) + " estimated ones; associate them first");
  }
  LVI_RETURN_IF_ERROR(checkFinite(gt, "ground-truth"));
  return checkFinite(est, "estimated");
}

// Ground-truth positions on one line (a straight drive) leave Umeyama's rotation about that line
// free: the SVD returns an arbitrary roll, which then shows up in every rotation error. The
// orientations fix it: the rotation Q = Exp(φ·a) about the line's direction a that maximises
// Σ tr(Qᵀ R_gt,i (R R_est,i)ᵀ) is φ = atan2(−tr(K M), −tr(K² M)), K = ⌊a⌋ₓ, M = Σ R_gt,i (R R_est,i)ᵀ.
// Q turns about the line through the ground-truth centroid, so positions on the line stay put.
void fixRotationAboutLine(const std::vector<SE3d>& gt, const std::vector<SE3d>& est, Sim3Alignment* a) {
  constexpr double kCollinear = 1e-6;  // second / largest eigenvalue of the position scatter
  const double n = static_cast<double>(gt.size());
  Eigen::Vector3d c_gt = Eigen::Vector3d::Zero(), c_est = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < gt.size(); ++i) {
    c_gt += gt[i].translation() / n;
    c_est += est[i].translation() / n;
  }
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const SE3d& T : gt) scatter += (T.translation() - c_gt) * (T.translation() - c_gt).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(scatter);  // ascending eigenvalues
  const Eigen::Vector3d ev = es.eigenvalues();
  if (!(ev(2) > 0.0) || ev(1) > kCollinear * ev(2)) return;
  const Eigen::Vector3d axis = es.eigenvectors().col(2);
  Eigen::Matrix3d M = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < gt.size(); ++i)
    M += gt[i].rotationMatrix() * (a->R_gt_est * est[i].rotationMatrix()).transpose();
  Eigen::Matrix3d K;
  K << 0.0, -axis.z(), axis.y(), axis.z(), 0.0, -axis.x(), -axis.y(), axis.x(), 0.0;
  const double phi = std::atan2(-(K * M).trace(), -(K * K * M).trace());
  a->R_gt_est = Eigen::AngleAxisd(phi, axis).toRotationMatrix() * a->R_gt_est;
  a->t_gt_est = c_gt - a->scale * (a->R_gt_est * c_est);
}
}  // namespace

const char* toString(Alignment a) {
  switch (a) {
    case Alignment::kNone: return "none";
    case Alignment::kOrigin: return "origin";
    case Alignment::kSE3: return "se3";
    case Alignment::kSim3: return "sim3";
  }
  return "unknown";
}

Expected<Sim3Alignment> computeAlignment(const std::vector<SE3d>& gt, const std::vector<SE3d>& est,
                                         Alignment alignment) {
  LVI_RETURN_IF_ERROR(checkPair(gt, est, "computeAlignment"));
  switch (alignment) {
    case Alignment::kNone: return Sim3Alignment{};
    case Alignment::kOrigin: {
      const SE3d T = gt.front() * est.front().inverse();  // T_gtworld_estworld
      Sim3Alignment a;
      a.R_gt_est = T.rotationMatrix();
      a.t_gt_est = T.translation();
      return a;
    }
    case Alignment::kSE3:
    case Alignment::kSim3: {
      std::vector<Eigen::Vector3d> p_est(est.size()), p_gt(gt.size());
      for (std::size_t i = 0; i < gt.size(); ++i) {
        p_est[i] = est[i].translation();
        p_gt[i] = gt[i].translation();
      }
      Expected<Sim3Alignment> a = umeyamaAlignment(p_est, p_gt, alignment == Alignment::kSim3);
      if (a.ok()) fixRotationAboutLine(gt, est, &*a);
      return a;
    }
  }
  return Status::InvalidArgument("computeAlignment: unknown alignment");
}

std::vector<SE3d> applyAlignment(const Sim3Alignment& alignment, const std::vector<SE3d>& est) {
  std::vector<SE3d> out;
  out.reserve(est.size());
  for (const SE3d& T : est) out.push_back(alignment.apply(T));
  return out;
}

Expected<AteResult> computeAte(const std::vector<SE3d>& gt, const std::vector<SE3d>& est, Alignment alignment) {
  Expected<Sim3Alignment> a = computeAlignment(gt, est, alignment);
  if (!a.ok()) return a.status().withContext("computeAte");
  AteResult r;
  r.alignment_type = alignment;
  r.alignment = *a;
  std::vector<double> rot_deg(gt.size());
  r.translation_errors_m.resize(gt.size());
  for (std::size_t i = 0; i < gt.size(); ++i) {
    const Eigen::Vector3d p = r.alignment.apply(est[i].translation());
    r.translation_errors_m[i] = (gt[i].translation() - p).norm();
    const Eigen::Matrix3d R_err = gt[i].rotationMatrix().transpose() * r.alignment.R_gt_est * est[i].rotationMatrix();
    rot_deg[i] = rotationAngle(R_err) * kRadToDeg;
  }
  r.translation_m = computeStatistics(r.translation_errors_m);
  r.rotation_deg = computeStatistics(rot_deg);
  return r;
}

}  // namespace lvi::eval
