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
}  // namespace

Expected<DirectAlignResult> alignDirect(const ImagePyramid& ref, const ImagePyramid& cur,
                                        const CameraIntrinsics& intr,
                                        const std::vector<Eigen::Vector3d>& points_ref,
                                        const SE3d& T_ref_cur_initial,
                                        const DirectAlignConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  LVI_RETURN_IF_ERROR(intr.validate().withContext("alignDirect"));
  if (points_ref.empty()) return Status::InvalidArgument("alignDirect: no points");
  if (ref.numLevels() != cur.numLevels() || ref.numLevels() < 1)
    return Status::InvalidArgument("alignDirect: the pyramids have different numbers of levels");
  if (ref.level(0).width != intr.width || ref.level(0).height != intr.height ||
      cur.level(0).width != intr.width || cur.level(0).height != intr.height)
    return Status::InvalidArgument("alignDirect: image sizes do not match the intrinsics");
  const int L = ref.numLevels();
  const int ps = config.photometric.patch_size;
  const int np = ps * ps;

  // Reference patches on every level, and the warps at the initial guess.
  std::vector<float> patches;
  std::vector<std::vector<PatchTerm>> terms(static_cast<std::size_t>(L));
  std::vector<Eigen::Vector3d> kept;
  std::vector<Eigen::Matrix2d> warps;
  std::vector<float> buf(static_cast<std::size_t>(L * np));
  for (const auto& p : points_ref) {
    Eigen::Vector2d uv;
    if (!(p.z() > 0.0) || !project(intr, p, &uv)) continue;
    bool ok = true;
    for (int l = 0; l < L && ok; ++l)
      ok = extractPatch(ref.level(l), toLevel(uv, l), ps, Eigen::Matrix2d::Identity(),
                        buf.data() + static_cast<std::size_t>(l) * np);
    if (!ok) continue;
    Eigen::Matrix2d A = Eigen::Matrix2d::Identity();
    if (config.warp_from_plane &&
        !affineWarp(intr, SE3d(), uv, T_ref_cur_initial, p, Eigen::Vector3d::Zero(), &A))
      continue;
    patches.insert(patches.end(), buf.begin(), buf.end());
    kept.push_back(p);
    warps.push_back(A);
  }
  for (std::size_t i = 0; i < kept.size(); ++i)
    for (int l = 0; l < L; ++l) {
      PatchTerm t;
      t.p_world = kept[i];
      t.reference = patches.data() + (i * static_cast<std::size_t>(L) + static_cast<std::size_t>(l)) * np;
      t.A_cur_ref = warps[i];
      terms[static_cast<std::size_t>(l)].push_back(t);
    }
  if (kept.size() < 6)
    return Status::InvalidArgument("alignDirect: fewer than 6 points have a full reference patch");

  DirectAlignResult res;
  SE3d T = T_ref_cur_initial;
  const SE3d I;  // T_imu_cam: the current camera is the "IMU"
  PhotometricSystem sys, trial;
  PhotometricScratch scratch;
  AffineBrightness ab;
  for (int l = L - 1; l >= 0; --l) {
    const CameraIntrinsics li = levelIntrinsics(intr, l);
    const ImageF& img = cur.level(l);
    const auto& tl = terms[static_cast<std::size_t>(l)];
    buildPhotometricSystem(img, li, T, I, tl, config.photometric, ab, &sys, &scratch);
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
      const Eigen::Matrix<double, 6, 1> d = -A.ldlt().solve(sys.b);
      if (!d.allFinite()) break;
      const SE3d T_new = applyStep(T, d);
      buildPhotometricSystem(img, li, T_new, I, tl, config.photometric, sys.brightness, &trial, &scratch);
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
    ab = sys.brightness;
    if (l == 0) {
      res.patches_used = sys.patches_used;
      res.mean_abs_residual = sys.mean_abs_residual;
      res.brightness = sys.brightness;
    }
  }
  res.T_ref_cur = T;
  return res;
}

}  // namespace lvi::vision
