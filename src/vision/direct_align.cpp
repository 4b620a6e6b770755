#include "lvi/vision/direct_align.hpp"

#include <cmath>
#include <string>

#include <Eigen/Cholesky>

#include "lvi/vision/visual_map.hpp"

namespace lvi::vision {

Status DirectAlignConfig::validate() const {
  if (max_iterations_per_level < 1)
    return Status::InvalidArgument("DirectAlignConfig: max_iterations_per_level must be >= 1");
  if (!(step_eps > 0.0) || !(initial_lambda >= 0.0))
    return Status::InvalidArgument("DirectAlignConfig: step_eps must be > 0 and initial_lambda >= 0");
  return photometric.validate().withContext("DirectAlignConfig.photometric");
}

std::vector<Eigen::Vector2i> selectGradientPixels(const ImageF& img, int cell, double min_gradient,
                                                  int border) {
  std::vector<Eigen::Vector2i> out;
  if (cell < 1) return out;
  const int b = std::max(border, 1);
  for (int cy = 0; cy < img.height; cy += cell)
    for (int cx = 0; cx < img.width; cx += cell) {
      double best = min_gradient;
      Eigen::Vector2i arg(-1, -1);
      for (int v = std::max(cy, b); v < std::min(cy + cell, img.height - b); ++v)
        for (int u = std::max(cx, b); u < std::min(cx + cell, img.width - b); ++u) {
          const double gx = 0.5 * (img.at(u + 1, v) - img.at(u - 1, v));
          const double gy = 0.5 * (img.at(u, v + 1) - img.at(u, v - 1));
          const double g = std::sqrt(gx * gx + gy * gy);
          if (g > best) {
            best = g;
            arg = Eigen::Vector2i(u, v);
          }
        }
      if (arg.x() >= 0) out.push_back(arg);
    }
  return out;
}

namespace {
SE3d applyStep(const SE3d& T, const Eigen::Matrix<double, 6, 1>& d) {
  return SE3d(T.so3().plus(d.head<3>()), T.translation() + d.tail<3>());
}

// Reference patches of `points` (in the frame of the camera that took `img`) on every level, with
// the warps into the other image at T_img_other. Pointers in `terms` refer to `patches`.
struct DirectionTerms {
  std::vector<float> patches;
  std::vector<std::vector<PatchTerm>> terms;
  std::size_t count = 0;
};

void makeTerms(const ImagePyramid& img, const CameraIntrinsics& intr,
               const std::vector<Eigen::Vector3d>& points, const SE3d& T_img_other,
               const DirectAlignConfig& config, DirectionTerms* out) {
  const int L = img.numLevels();
  const int ps = config.photometric.patch_size;
  const int np = ps * ps;
  std::vector<Eigen::Vector3d> kept;
  std::vector<Eigen::Matrix2d> warps;
  std::vector<float> buf(static_cast<std::size_t>(L * np));
  out->patches.clear();
  out->terms.assign(static_cast<std::size_t>(L), {});
  for (const auto& p : points) {
    Eigen::Vector2d uv;
    if (!(p.z() > 0.0) || !project(intr, p, &uv)) continue;
    bool ok = true;
    for (int l = 0; l < L && ok; ++l)
      ok = extractPatch(img.level(l), toLevel(uv, l), ps, Eigen::Matrix2d::Identity(),
                        buf.data() + static_cast<std::size_t>(l) * np);
    if (!ok) continue;
    Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
    if (config.warp_from_plane &&
        !affineWarp(intr, SE3d(), uv, T_img_other, p, Eigen::Vector3d::Zero(), &A))
      continue;
    out->patches.insert(out->patches.end(), buf.begin(), buf.end());
    kept.push_back(p);
    warps.push_back(A);
  }
  for (std::size_t i = 0; i < kept.size(); ++i)
    for (int l = 0; l < L; ++l) {
      PatchTerm t;
      t.p_world = kept[i];
      t.reference =
          out->patches.data() + (i * static_cast<std::size_t>(L) + static_cast<std::size_t>(l)) * np;
      t.A_cur_ref = warps[i];
      out->terms[static_cast<std::size_t>(l)].push_back(t);
    }
  out->count = kept.size();
}

// δ' = M δ: the step of T⁻¹ = (Rᵀ, −Rᵀt) for a step δ = [δθ; δt] of T = (R, t) under
// applyStep (R Exp(δθ), t + δt): δθ' = −R δθ, δt' = −[Rᵀt]× δθ − Rᵀ δt (first order).
Eigen::Matrix<double, 6, 6> inverseStepJacobian(const SE3d& T) {
  const Eigen::Matrix3d R = T.so3().matrix();
  const Eigen::Vector3d q = R.transpose() * T.translation();
  Eigen::Matrix3d qx;
  qx << 0, -q.z(), q.y(), q.z(), 0, -q.x(), -q.y(), q.x(), 0;
  Eigen::Matrix<double, 6, 6> M = Eigen::Matrix<double, 6, 6>::Zero();
  M.topLeftCorner<3, 3>() = -R;
  M.bottomLeftCorner<3, 3>() = -qx;
  M.bottomRightCorner<3, 3>() = -R.transpose();
  return M;
}

// Forward residuals (ref points in cur) and, when `bwd` is given, backward residuals (cur points
// in ref at T⁻¹), summed: H = H_f + Mᵀ H_b M, b = b_f + Mᵀ b_b.
struct JointSystem {
  PhotometricSystem f, b;
  Eigen::Matrix<double, 6, 6> H;
  Eigen::Matrix<double, 6, 1> g;
  double chi2 = 0.0;
  int num_residuals = 0;
  int patches_used = 0;
};

void buildJoint(const ImageF& cur_img, const ImageF& ref_img, const CameraIntrinsics& li,
                const SE3d& T, const std::vector<PatchTerm>& fwd, const std::vector<PatchTerm>* bwd,
                const PhotometricConfig& pc, const AffineBrightness& ab_f,
                const AffineBrightness& ab_b, JointSystem* out, PhotometricScratch* scratch) {
  const SE3d I;
  buildPhotometricSystem(cur_img, li, T, I, fwd, pc, ab_f, &out->f, scratch);
  out->H = out->f.H;
  out->g = out->f.b;
  out->chi2 = out->f.chi2;
  out->num_residuals = out->f.num_residuals;
  out->patches_used = out->f.patches_used;
  if (bwd == nullptr) return;
  buildPhotometricSystem(ref_img, li, T.inverse(), I, *bwd, pc, ab_b, &out->b, scratch);
  const Eigen::Matrix<double, 6, 6> M = inverseStepJacobian(T);
  out->H.noalias() += M.transpose() * out->b.H * M;
  out->g.noalias() += M.transpose() * out->b.b;
  out->chi2 += out->b.chi2;
  out->num_residuals += out->b.num_residuals;
  out->patches_used += out->b.patches_used;
}

Expected<DirectAlignResult> alignImpl(const ImagePyramid& ref, const ImagePyramid& cur,
                                      const CameraIntrinsics& intr,
                                      const std::vector<Eigen::Vector3d>& points_ref,
                                      const std::vector<Eigen::Vector3d>* points_cur,
                                      const SE3d& T_ref_cur_initial, const DirectAlignConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  LVI_RETURN_IF_ERROR(intr.validate().withContext("alignDirect"));
  if (points_ref.empty() || (points_cur != nullptr && points_cur->empty()))
    return Status::InvalidArgument("alignDirect: no points");
  if (ref.numLevels() != cur.numLevels() || ref.numLevels() < 1)
    return Status::InvalidArgument("alignDirect: the pyramids have different numbers of levels");
  if (ref.level(0).width != intr.width || ref.level(0).height != intr.height ||
      cur.level(0).width != intr.width || cur.level(0).height != intr.height)
    return Status::InvalidArgument("alignDirect: image sizes do not match the intrinsics");
  const int L = ref.numLevels();

  DirectionTerms fwd, bwd;
  makeTerms(ref, intr, points_ref, T_ref_cur_initial, config, &fwd);
  if (fwd.count < 6)
    return Status::InvalidArgument("alignDirect: fewer than 6 points have a full reference patch");
  const bool sym = points_cur != nullptr;
  if (sym) {
    makeTerms(cur, intr, *points_cur, T_ref_cur_initial.inverse(), config, &bwd);
    if (bwd.count < 6)
      return Status::InvalidArgument(
          "alignDirect: fewer than 6 current points have a full reference patch");
  }

  DirectAlignResult res;
  SE3d T = T_ref_cur_initial;
  JointSystem sys, trial;
  PhotometricScratch scratch;
  AffineBrightness ab_f, ab_b;
  for (int l = L - 1; l >= 0; --l) {
    const CameraIntrinsics li = levelIntrinsics(intr, l);
    const ImageF& img = cur.level(l);
    const ImageF& rimg = ref.level(l);
    const auto& tf = fwd.terms[static_cast<std::size_t>(l)];
    const std::vector<PatchTerm>* tb = sym ? &bwd.terms[static_cast<std::size_t>(l)] : nullptr;
    buildJoint(img, rimg, li, T, tf, tb, config.photometric, ab_f, ab_b, &sys, &scratch);
    if (sys.patches_used < 6) {
      if (l == L - 1 && l == 0)
        return Status::InvalidArgument("alignDirect: fewer than 6 patches in view at the start");
      continue;
    }
    double lambda = config.initial_lambda;
    res.converged = false;
    for (int it = 0; it < config.max_iterations_per_level; ++it) {
      ++res.iterations;
      Eigen::Matrix<double, 6, 6> A = sys.H;
      A.diagonal() += lambda * sys.H.diagonal() + Eigen::Matrix<double, 6, 1>::Constant(1e-9);
      const Eigen::Matrix<double, 6, 1> d = -A.ldlt().solve(sys.g);
      if (!d.allFinite()) break;
      const SE3d T_new = applyStep(T, d);
      buildJoint(img, rimg, li, T_new, tf, tb, config.photometric, sys.f.brightness,
                 sys.b.brightness, &trial, &scratch);
      const double c_old = sys.chi2 / std::max(sys.num_residuals, 1);
      const double c_new = trial.num_residuals > 0 ? trial.chi2 / trial.num_residuals : 1e300;
      if (trial.patches_used >= 6 && c_new <= c_old) {
        T = T_new;
        std::swap(sys, trial);
        lambda = std::max(lambda * 0.1, 1e-9);
        if (d.lpNorm<Eigen::Infinity>() < config.step_eps) {
          res.converged = true;
          break;
        }
      } else {
        lambda = std::max(lambda * 10.0, 1e-6);
        if (lambda > 1e6) {
          res.converged = true;  // no descent direction left: a minimum at this level
          break;
        }
      }
    }
    ab_f = sys.f.brightness;
    if (sym) ab_b = sys.b.brightness;
    if (l == 0) {
      res.patches_used = sys.patches_used;
      res.mean_abs_residual = sys.f.mean_abs_residual;
      if (sym && sys.num_residuals > 0)
        res.mean_abs_residual = (sys.f.mean_abs_residual * sys.f.num_residuals +
                                 sys.b.mean_abs_residual * sys.b.num_residuals) /
                                sys.num_residuals;
      res.brightness = sys.f.brightness;
    }
  }
  res.T_ref_cur = T;
  return res;
}
}  // namespace

Expected<DirectAlignResult> alignDirect(const ImagePyramid& ref, const ImagePyramid& cur,
                                        const CameraIntrinsics& intr,
                                        const std::vector<Eigen::Vector3d>& points_ref,
                                        const SE3d& T_ref_cur_initial,
                                        const DirectAlignConfig& config) {
  return alignImpl(ref, cur, intr, points_ref, nullptr, T_ref_cur_initial, config);
}

Expected<DirectAlignResult> alignDirectSymmetric(const ImagePyramid& ref, const ImagePyramid& cur,
                                                 const CameraIntrinsics& intr,
                                                 const std::vector<Eigen::Vector3d>& points_ref,
                                                 const std::vector<Eigen::Vector3d>& points_cur,
                                                 const SE3d& T_ref_cur_initial,
                                                 const DirectAlignConfig& config) {
  return alignImpl(ref, cur, intr, points_ref, &points_cur, T_ref_cur_initial, config);
}

}  // namespace lvi::vision
