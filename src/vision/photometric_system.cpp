#include "lvi/vision/photometric_system.hpp"

#include <algorithm>
#include <cmath>

#include "lvi/vision/photometric_residual.hpp"

namespace lvi::vision {

Status PhotometricConfig::validate() const {
  if (patch_size < 2 || patch_size > 16)
    return Status::InvalidArgument("PhotometricConfig: patch_size must be in [2, 16] px");
  if (!(sigma > 0.0) || !std::isfinite(sigma))
    return Status::InvalidArgument("PhotometricConfig: sigma must be finite and > 0 grey levels");
  if (!std::isfinite(huber_delta))
    return Status::InvalidArgument("PhotometricConfig: huber_delta must be finite");
  if (!(min_ncc >= -1.0 && min_ncc < 1.0))
    return Status::InvalidArgument("PhotometricConfig: min_ncc must be in [-1, 1)");
  if (!(min_alpha > 0.0 && max_alpha > min_alpha))
    return Status::InvalidArgument("PhotometricConfig: need 0 < min_alpha < max_alpha");
  return Status::Ok();
}

double normalisedCrossCorrelation(const float* a, const float* b, int n) {
  double ma = 0, mb = 0;
  for (int k = 0; k < n; ++k) {
    ma += a[k];
    mb += b[k];
  }
  ma /= n;
  mb /= n;
  double sab = 0, saa = 0, sbb = 0;
  for (int k = 0; k < n; ++k) {
    const double da = a[k] - ma, db = b[k] - mb;
    sab += da * db;
    saa += da * da;
    sbb += db * db;
  }
  if (!(saa > 1e-9) || !(sbb > 1e-9)) return 0.0;
  return sab / std::sqrt(saa * sbb);
}

bool extractPatch(const ImageF& image, const Eigen::Vector2d& uv, int size, const Eigen::Matrix2d& A,
                  float* out) {
  for (int k = 0; k < size * size; ++k) {
    const Eigen::Vector2d u = uv + A * patchOffset(k, size);
    double v;
    if (!sampleBilinear<double>(image, u.x(), u.y(), &v)) return false;
    out[k] = static_cast<float>(v);
  }
  return true;
}

namespace {

// The body of both builders: D columns; project(term index, p_world, &uv, &J_uv) gives the patch centre and
// its 2 × D pixel Jacobian; Js holds them per used patch; H, b the D-column normal equations.
template <int D, typename ProjectFn>
void buildSystemImpl(const ImageF& image, const std::vector<PatchTerm>& terms,
                     const PhotometricConfig& config, const AffineBrightness& brightness,
                     const ProjectFn& project_fn, std::vector<Eigen::Matrix<double, 2, D>>& Js,
                     Eigen::Matrix<double, D, D>& H, Eigen::Matrix<double, D, 1>& b,
                     PhotometricSystem* out, PhotometricScratch* s) {
  const int n = config.patch_size * config.patch_size;
  out->H.setZero();
  out->b.setZero();
  H.setZero();
  b.setZero();
  out->chi2 = 0.0;
  out->mean_abs_residual = 0.0;
  out->num_residuals = 0;
  out->patches_used = out->patches_out_of_view = out->patches_gated = 0;
  out->brightness = brightness;
  out->status.assign(terms.size(), PatchStatus::kOutOfView);
  out->ncc.assign(terms.size(), 0.0f);
  s->value.clear();
  s->ref.clear();
  s->grad.clear();
  Js.clear();

  // Pass 1: sample every pixel of every patch in view, with its Jacobian (Eq. V3).
  float vals[256];
  Eigen::Vector2d gk[256];
  for (std::size_t t = 0; t < terms.size(); ++t) {
    const PatchTerm& term = terms[t];
    Eigen::Vector2d uv;
    Eigen::Matrix<double, 2, D> J_uv_pose;
    if (!project_fn(t, term.p_world, &uv, &J_uv_pose)) {
      ++out->patches_out_of_view;
      continue;
    }
    bool inside = true;
    for (int k = 0; k < n && inside; ++k) {
      const Eigen::Vector2d u = uv + term.A_cur_ref * patchOffset(k, config.patch_size);
      double v;
      Eigen::Vector2d g;
      if (!sampleBilinear<double>(image, u.x(), u.y(), &v, &g)) {
        inside = false;
        break;
      }
      vals[k] = static_cast<float>(v);
      gk[k] = g;
    }
    if (!inside) {
      ++out->patches_out_of_view;
      continue;
    }
    const double ncc = normalisedCrossCorrelation(vals, term.reference, n);
    out->ncc[t] = static_cast<float>(ncc);
    if (ncc < config.min_ncc) {
      out->status[t] = PatchStatus::kGated;
      ++out->patches_gated;
      continue;
    }
    out->status[t] = PatchStatus::kUsed;
    ++out->patches_used;
    Js.push_back(J_uv_pose);
    for (int k = 0; k < n; ++k) {
      s->value.push_back(vals[k]);
      s->ref.push_back(term.reference[k]);
      s->grad.push_back(gk[k]);
    }
  }
  const std::size_t m = s->value.size();
  if (m == 0) return;

  // Brightness (Eq. V4): robust closed-form fit, two reweighting rounds.
  AffineBrightness ab = brightness;
  const double hd = config.huber_delta;
  if (config.estimate_brightness) {
    s->weight.assign(m, 1.0f);
    for (int round = 0; round < 2; ++round) {
      AffineBrightness fit = ab;
      if (fitAffineBrightness(s->value.data(), s->ref.data(), s->weight.data(), m, &fit,
                              config.min_alpha, config.max_alpha))
        ab = fit;
      if (hd <= 0.0) break;
      for (std::size_t k = 0; k < m; ++k) {
        const double r = std::abs(s->value[k] - ab.apply(s->ref[k]));
        s->weight[k] = static_cast<float>(r > hd ? hd / r : 1.0);
      }
    }
  }
  out->brightness = ab;

  // Pass 2: residuals, Huber weights and the normal equations (Eq. V5). Per patch the pixel sums
  // G = Σ w ∇I ∇Iᵀ (2 × 2) and e = Σ w ∇I r (2) are formed first, then H += J_uvᵀ G J_uv / σ²,
  // b += J_uvᵀ e / σ² (the pixel Jacobians are ∇Iᵀ J_uv): one 6 × 6 product per patch.
  const double inv_var = 1.0 / (config.sigma * config.sigma);
  double sum_abs = 0.0;
  for (std::size_t pi = 0; pi < Js.size(); ++pi) {
    Eigen::Matrix2d G = Eigen::Matrix2d::Zero();
    Eigen::Vector2d e = Eigen::Vector2d::Zero();
    for (std::size_t k = pi * static_cast<std::size_t>(n); k < (pi + 1) * static_cast<std::size_t>(n); ++k) {
      const double r = s->value[k] - ab.apply(s->ref[k]);
      const double ar = std::abs(r);
      const double w = (hd > 0.0 && ar > hd) ? hd / ar : 1.0;
      const Eigen::Vector2d& g = s->grad[k];
      G.noalias() += (w * g) * g.transpose();
      e.noalias() += (w * r) * g;
      // Huber cost (2δ|r| − δ² beyond δ) keeps chi2 the robust objective.
      out->chi2 += (w < 1.0 ? (2.0 * hd * ar - hd * hd) : r * r) * inv_var;
      sum_abs += ar;
    }
    const Eigen::Matrix<double, 2, D>& Ju = Js[pi];
    H.noalias() += inv_var * (Ju.transpose() * G * Ju);
    b.noalias() += inv_var * (Ju.transpose() * e);
  }
  out->num_residuals = static_cast<int>(m);
  out->mean_abs_residual = sum_abs / static_cast<double>(m);
}

}  // namespace

void buildPhotometricSystem(const ImageF& image, const CameraIntrinsics& intr,
                            const SE3d& T_world_imu, const SE3d& T_imu_cam,
                            const std::vector<PatchTerm>& terms, const PhotometricConfig& config,
                            const AffineBrightness& brightness, PhotometricSystem* out,
                            PhotometricScratch* s) {
  const SE3d T_cam_imu = T_imu_cam.inverse();
  const SO3d& R = T_world_imu.so3();
  const Eigen::Vector3d& p = T_world_imu.translation();
  auto project_fn = [&](std::size_t, const Eigen::Vector3d& p_world, Eigen::Vector2d* uv,
                        Eigen::Matrix<double, 2, 6>* J_uv_pose) {
    return projectWithPoseJacobian<double>(intr, R, p, T_cam_imu, p_world, uv, J_uv_pose);
  };
  s->J_uv_calib.clear();
  out->H_calib.setZero();
  out->b_calib.setZero();
  buildSystemImpl<6>(image, terms, config, brightness, project_fn, s->J_uv_pose, out->H, out->b, out, s);
}

void buildCalibratedPhotometricSystem(const ImageF& image, const CameraIntrinsics& intr,
                                      const ImagePoseModel& model, const std::vector<PatchTerm>& terms,
                                      const PhotometricConfig& config, const AffineBrightness& brightness,
                                      PhotometricSystem* out, PhotometricScratch* s,
                                      const std::vector<PatchAnchor>* anchors) {
  auto project_fn = [&](std::size_t t, const Eigen::Vector3d& p_world, Eigen::Vector2d* uv,
                        CalibratedJacobian* J_uv) {
    if (anchors && t < anchors->size())
      return projectAnchoredWithCalibrationJacobian(intr, model, (*anchors)[t], uv, J_uv);
    return projectWithCalibrationJacobian(intr, model, p_world, uv, J_uv);
  };
  s->J_uv_pose.clear();
  buildSystemImpl<kCalibratedColumns>(image, terms, config, brightness, project_fn, s->J_uv_calib,
                                      out->H_calib, out->b_calib, out, s);
}

}  // namespace lvi::vision
