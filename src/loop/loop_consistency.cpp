#include "lvi/loop/loop_consistency.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace lvi::loop {
namespace {

bool finitePose(const SE3d& T) {
  return T.translation().allFinite() && T.so3().matrix().allFinite();
}

void setBit(std::vector<std::uint64_t>& row, std::size_t i) {
  if (row.size() <= i / 64) row.resize(i / 64 + 1, 0);
  row[i / 64] |= std::uint64_t{1} << (i % 64);
}

bool testBit(const std::vector<std::uint64_t>& row, std::size_t i) {
  return i / 64 < row.size() && ((row[i / 64] >> (i % 64)) & 1u) != 0;
}

std::size_t popcount(std::uint64_t x) { return static_cast<std::size_t>(__builtin_popcountll(x)); }

// |a ∩ b| over bitsets.
std::size_t countAnd(const std::vector<std::uint64_t>& a, const std::vector<std::uint64_t>& b) {
  std::size_t n = 0;
  for (std::size_t w = 0; w < std::min(a.size(), b.size()); ++w) n += popcount(a[w] & b[w]);
  return n;
}

}  // namespace

Status LoopConsistencyConfig::validate() const {
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!nonneg(odom_rotation_noise) || !nonneg(odom_translation_noise))
    return Status::InvalidArgument("LoopConsistencyConfig: odometry noise must be finite and >= 0");
  if (!(std::isfinite(loop_rotation_sigma) && loop_rotation_sigma > 0.0) ||
      !(std::isfinite(loop_translation_sigma) && loop_translation_sigma > 0.0))
    return Status::InvalidArgument("LoopConsistencyConfig: loop sigmas must be finite and > 0");
  if (!(std::isfinite(gate) && gate > 0.0))
    return Status::InvalidArgument("LoopConsistencyConfig: gate must be finite and > 0");
  if (!(support_max_sigma > 0.0))  // +inf allowed: every pair constrains
    return Status::InvalidArgument("LoopConsistencyConfig: support_max_sigma must be > 0");
  return Status::Ok();
}

Expected<LoopConsistencyChecker> LoopConsistencyChecker::create(const LoopConsistencyConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  return LoopConsistencyChecker(config);
}

Status LoopConsistencyChecker::addKeyframe(KeyframeId id, const SE3d& T_world_lidar_odom) {
  if (!finitePose(T_world_lidar_odom))
    return Status::InvalidArgument("LoopConsistencyChecker: non-finite odometry pose for keyframe " +
                                   std::to_string(id));
  if (nodes_.count(id) != 0)
    return Status::InvalidArgument("LoopConsistencyChecker: keyframe " + std::to_string(id) +
                                   " added twice");
  Node n;
  n.T_world_lidar = T_world_lidar_odom;
  n.path = have_last_ ? last_.path + (T_world_lidar_odom.translation() -
                                      last_.T_world_lidar.translation()).norm()
                      : 0.0;
  nodes_.emplace(id, n);
  last_ = n;
  have_last_ = true;
  return Status::Ok();
}

bool LoopConsistencyChecker::passes(const ConsistencyError& e) const {
  return e.rotation <= config_.gate * e.sigma_rotation &&
         e.translation <= config_.gate * e.sigma_translation;
}

ConsistencyError LoopConsistencyChecker::odometryError(std::size_t i) const {
  const LoopMeasurement& l = loops_.at(i);
  const Node& q = node(l.query_id);
  const Node& m = node(l.match_id);
  const SE3d T_match_query_odom = m.T_world_lidar.inverse() * q.T_world_lidar;
  const SE3d E = T_match_query_odom.inverse() * l.T_match_query;
  const double L = std::abs(q.path - m.path);
  const double qr = config_.odom_rotation_noise * config_.odom_rotation_noise;
  const double qt = config_.odom_translation_noise * config_.odom_translation_noise;
  const double sr = config_.loop_rotation_sigma, st = config_.loop_translation_sigma;
  ConsistencyError e;
  e.rotation = E.so3().log().norm();
  e.translation = E.translation().norm();
  e.sigma_rotation = std::sqrt(qr * L + sr * sr);
  e.sigma_translation = std::sqrt(qt * L + qr * L * L * L / 3.0 + st * st +
                                  sr * sr * l.T_match_query.translation().squaredNorm());
  return e;
}

ConsistencyError LoopConsistencyChecker::pairError(std::size_t ia, std::size_t ib) const {
  const LoopMeasurement& a = loops_.at(ia);
  const LoopMeasurement& b = loops_.at(ib);
  const Node& qa = node(a.query_id);
  const Node& ma = node(a.match_id);
  const Node& qb = node(b.query_id);
  const Node& mb = node(b.match_id);
  // ma ← qa ← qb ← mb ← ma.
  const SE3d T_qa_qb = qa.T_world_lidar.inverse() * qb.T_world_lidar;
  const SE3d T_mb_ma = mb.T_world_lidar.inverse() * ma.T_world_lidar;
  const SE3d E = a.T_match_query * T_qa_qb * b.T_match_query.inverse() * T_mb_ma;
  const double L = std::abs(qa.path - qb.path) + std::abs(ma.path - mb.path);
  const double qr = config_.odom_rotation_noise * config_.odom_rotation_noise;
  const double qt = config_.odom_translation_noise * config_.odom_translation_noise;
  const double sr = config_.loop_rotation_sigma, st = config_.loop_translation_sigma;
  // Lever arms of the loops' rotation errors: the translations they rotate.
  const double lever2 = a.T_match_query.translation().squaredNorm() +
                        b.T_match_query.translation().squaredNorm() + T_qa_qb.translation().squaredNorm();
  ConsistencyError e;
  e.rotation = E.so3().log().norm();
  e.translation = E.translation().norm();
  e.sigma_rotation = std::sqrt(qr * L + 2.0 * sr * sr);
  e.sigma_translation = std::sqrt(qt * L + qr * L * L * L / 3.0 + 2.0 * st * st + sr * sr * lever2);
  return e;
}

bool LoopConsistencyChecker::consistent(std::size_t a, std::size_t b) const {
  if (a == b) return true;
  return testBit(consistent_.at(a), b);
}

Expected<std::size_t> LoopConsistencyChecker::addLoop(const LoopMeasurement& loop) {
  if (loop.query_id == loop.match_id)
    return Status::InvalidArgument("LoopConsistencyChecker: loop from keyframe " +
                                   std::to_string(loop.query_id) + " to itself");
  if (!finitePose(loop.T_match_query))
    return Status::InvalidArgument("LoopConsistencyChecker: non-finite loop pose");
  for (KeyframeId id : {loop.query_id, loop.match_id})
    if (nodes_.count(id) == 0)
      return Status::NotFound("LoopConsistencyChecker: unknown keyframe " + std::to_string(id));
  const std::size_t i = loops_.size();
  loops_.push_back(loop);
  consistent_.emplace_back();
  constrains_.emplace_back();
  odom_ok_.push_back(!config_.odometry_test || passes(odometryError(i)));
  for (std::size_t j = 0; j < i; ++j) {
    const ConsistencyError e = pairError(j, i);
    if (!passes(e)) continue;
    setBit(consistent_[i], j);
    setBit(consistent_[j], i);
    if (e.sigma_translation <= config_.support_max_sigma) {
      setBit(constrains_[i], j);
      setBit(constrains_[j], i);
    }
  }
  return i;
}

std::vector<std::size_t> LoopConsistencyChecker::solve() const {
  const std::size_t n = loops_.size();
  const std::size_t words = (n + 63) / 64;
  std::vector<std::uint64_t> eligible(words, 0);
  for (std::size_t i = 0; i < n; ++i)
    if (odom_ok_[i]) setBit(eligible, i);
  // Neighbourhoods restricted to eligible loops.
  std::vector<std::vector<std::uint64_t>> nb(n, std::vector<std::uint64_t>(words, 0));
  std::vector<std::size_t> degree(n, 0);
  for (std::size_t i = 0; i < n; ++i) {
    if (!odom_ok_[i]) continue;
    for (std::size_t w = 0; w < words && w < consistent_[i].size(); ++w)
      nb[i][w] = consistent_[i][w] & eligible[w];
    degree[i] = countAnd(nb[i], nb[i]);
  }
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < n; ++i)
    if (odom_ok_[i]) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return degree[a] > degree[b]; });
  std::vector<std::size_t> best;
  // Greedy clique growth from every seed: add the candidate with the most neighbours among the
  // remaining candidates (ties: lowest index), then keep only its neighbours.
  for (std::size_t seed : order) {
    if (degree[seed] + 1 <= best.size()) break;  // sorted: no later seed can do better
    std::vector<std::size_t> clique{seed};
    std::vector<std::uint64_t> cand = nb[seed];
    for (;;) {
      std::size_t pick = n, pick_score = 0;
      bool any = false;
      for (std::size_t w = 0; w < words; ++w) {
        for (std::uint64_t bits = cand[w]; bits != 0; bits &= bits - 1) {
          const std::size_t u = w * 64 + static_cast<std::size_t>(__builtin_ctzll(bits));
          const std::size_t s = countAnd(nb[u], cand);
          if (!any || s > pick_score) {
            pick = u;
            pick_score = s;
            any = true;
          }
        }
      }
      if (!any) break;
      if (clique.size() + 1 + pick_score <= best.size()) break;  // cannot beat the best
      clique.push_back(pick);
      for (std::size_t w = 0; w < words; ++w) cand[w] &= nb[pick][w];
    }
    if (clique.size() > best.size()) best = clique;
  }
  std::sort(best.begin(), best.end());
  // Support: members of the set that constrain each loop; drop the unsupported until none is.
  std::vector<std::size_t> out = best;
  for (bool changed = true; changed;) {
    std::vector<std::uint64_t> in_set(words, 0);
    for (std::size_t i : out) setBit(in_set, i);
    std::vector<std::size_t> kept;
    for (std::size_t i : out)
      if (countAnd(constrains_[i], in_set) >= config_.min_support) kept.push_back(i);
    changed = kept.size() != out.size();
    out.swap(kept);
  }
  return out;
}

}  // namespace lvi::loop
