#include "lvi/loop/scan_context_detector.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#if LVI_LOOP_HAVE_NANOFLANN
#include <nanoflann.hpp>
#endif

#include "blob.hpp"

namespace lvi::loop {

namespace {
constexpr char kMagic[4] = {'L', 'S', 'C', 'D'};
constexpr std::uint32_t kVersion = 1;

Eigen::VectorXf ringKeyOf(const Eigen::MatrixXf& bins) {
  Eigen::VectorXf k(bins.rows());
  for (Eigen::Index r = 0; r < bins.rows(); ++r)
    k[r] = static_cast<float>((bins.row(r).array() > 0.0f).count()) / static_cast<float>(bins.cols());
  return k;
}
}  // namespace

// The k-d tree owns a copy of the ring keys it indexes (stable while the detector moves).
struct ScanContextDetector::Tree {
  int dim = 0;
  std::vector<float> keys;
#if LVI_LOOP_HAVE_NANOFLANN
  struct Adaptor {
    const Tree* t;
    std::size_t kdtree_get_point_count() const { return t->keys.size() / static_cast<std::size_t>(t->dim); }
    float kdtree_get_pt(std::size_t i, std::size_t d) const { return t->keys[i * t->dim + d]; }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const { return false; }
  };
  using Index = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<float, Adaptor>,
                                                    Adaptor, -1, std::uint32_t>;
  Adaptor adaptor{this};
  std::unique_ptr<Index> index;
  void build() {
    index = std::make_unique<Index>(dim, adaptor, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  }
  // k nearest (squared L2, ascending).
  void knn(const float* q, std::size_t k, std::vector<std::pair<float, std::uint32_t>>* out) const {
    std::vector<std::uint32_t> idx(k);
    std::vector<float> d2(k);
    const std::size_t n = index->knnSearch(q, k, idx.data(), d2.data());
    for (std::size_t i = 0; i < n; ++i) out->emplace_back(d2[i], idx[i]);
  }
#else
  void build() {}
  void knn(const float* q, std::size_t k, std::vector<std::pair<float, std::uint32_t>>* out) const {
    std::vector<std::pair<float, std::uint32_t>> all;
    const std::size_t n = keys.size() / dim;
    for (std::size_t i = 0; i < n; ++i) {
      float d2 = 0.0f;
      for (int j = 0; j < dim; ++j) { const float e = keys[i * dim + j] - q[j]; d2 += e * e; }
      all.emplace_back(d2, static_cast<std::uint32_t>(i));
    }
    k = std::min(k, all.size());
    std::partial_sort(all.begin(), all.begin() + k, all.end());
    out->insert(out->end(), all.begin(), all.begin() + k);
  }
#endif
};

Status ScanContextDetectorConfig::validate() const {
  LVI_RETURN_IF_ERROR(descriptor.validate());
  if (num_ring_key_candidates < 1)
    return Status::InvalidArgument("ScanContextDetectorConfig: num_ring_key_candidates must be >= 1");
  if (tree_rebuild_period < 1)
    return Status::InvalidArgument("ScanContextDetectorConfig: tree_rebuild_period must be >= 1");
  if (!(max_distance >= 0.0 && max_distance <= 1.0))
    return Status::InvalidArgument("ScanContextDetectorConfig: max_distance must be in [0, 1]");
  return Status::Ok();
}

ScanContextDetector::ScanContextDetector(const ScanContextDetectorConfig& c) : config_(c) {}
ScanContextDetector::ScanContextDetector(ScanContextDetector&&) noexcept = default;
ScanContextDetector& ScanContextDetector::operator=(ScanContextDetector&&) noexcept = default;
ScanContextDetector::~ScanContextDetector() = default;

Expected<ScanContextDetector> ScanContextDetector::create(const ScanContextDetectorConfig& config) {
  LVI_RETURN_IF_ERROR(config.validate());
  return ScanContextDetector(config);
}

Status ScanContextDetector::addKeyframe(const LoopKeyframe& kf) {
  if (kf.cloud == nullptr || kf.cloud->empty())
    return Status::InvalidArgument("ScanContextDetector: keyframe " + std::to_string(kf.id) +
                                   " has no cloud");
  auto sc = makeScanContext(*kf.cloud, config_.descriptor);
  if (!sc.ok()) return sc.status().withContext("ScanContextDetector: keyframe " + std::to_string(kf.id));
  return addDescriptor(kf.id, kf.stamp, *sc);
}

Status ScanContextDetector::addDescriptor(KeyframeId id, double stamp, const ScanContext& d) {
  if (d.num_rings != config_.descriptor.num_rings || d.num_sectors != config_.descriptor.num_sectors ||
      d.bins.rows() != d.num_rings || d.bins.cols() != d.num_sectors)
    return Status::InvalidArgument("ScanContextDetector: descriptor shape does not match the config");
  if (!ids_.empty() && id <= ids_.back())
    return Status::InvalidArgument("ScanContextDetector: keyframe ids must increase (got " +
                                   std::to_string(id) + " after " + std::to_string(ids_.back()) + ")");
  if (!std::isfinite(stamp)) return Status::InvalidArgument("ScanContextDetector: stamp not finite");
  ids_.push_back(id);
  stamps_.push_back(stamp);
  descriptors_.push_back(d);
  if (descriptors_.back().ring_key.size() != d.num_rings) descriptors_.back().ring_key = ringKeyOf(d.bins);
  if (descriptors_.back().sector_key.size() != d.num_sectors)
    descriptors_.back().sector_key = d.bins.colwise().mean().transpose();
  const auto& rk = descriptors_.back().ring_key;
  ring_keys_.insert(ring_keys_.end(), rk.data(), rk.data() + rk.size());
  maybeRebuild();
  return Status::Ok();
}

void ScanContextDetector::maybeRebuild() {
  if (ids_.size() - tree_size_ < static_cast<std::size_t>(config_.tree_rebuild_period)) return;
  auto t = std::make_unique<Tree>();
  t->dim = config_.descriptor.num_rings;
  t->keys = ring_keys_;
  t->build();
  tree_ = std::move(t);
  tree_size_ = ids_.size();
}

Expected<std::vector<LoopCandidate>> ScanContextDetector::query(const LoopKeyframe& kf,
                                                                const LoopQueryOptions& options) const {
  if (kf.cloud == nullptr || kf.cloud->empty())
    return Status::InvalidArgument("ScanContextDetector: query keyframe " + std::to_string(kf.id) +
                                   " has no cloud");
  auto sc = makeScanContext(*kf.cloud, config_.descriptor);
  if (!sc.ok()) return sc.status().withContext("ScanContextDetector: query " + std::to_string(kf.id));
  return queryDescriptor(kf.id, kf.stamp, *sc, options);
}

Expected<std::vector<LoopCandidate>> ScanContextDetector::queryDescriptor(
    KeyframeId id, double stamp, const ScanContext& d, const LoopQueryOptions& options) const {
  LVI_RETURN_IF_ERROR(options.validate());
  if (d.num_rings != config_.descriptor.num_rings || d.num_sectors != config_.descriptor.num_sectors ||
      d.ring_key.size() != d.num_rings)
    return Status::InvalidArgument("ScanContextDetector: query descriptor shape does not match");
  const std::size_t n = ids_.size();
  auto eligible = [&](std::size_t i) {
    if (n - i <= options.exclude_recent_keyframes) return false;
    return !(std::abs(stamp - stamps_[i]) < options.exclude_recent_seconds);
  };
  // Index bound of eligible keyframes (stamps non-decreasing): [0, limit).
  std::size_t limit = n;
  while (limit > 0 && !eligible(limit - 1)) --limit;
  if (limit == 0) return std::vector<LoopCandidate>{};
  const std::size_t k = static_cast<std::size_t>(config_.num_ring_key_candidates);
  const float* q = d.ring_key.data();
  const int R = d.num_rings;
  std::vector<std::pair<float, std::uint32_t>> pool;
  // Stage 1a: the tree over [0, tree_size_); ask for enough to survive the exclusion.
  if (tree_ && tree_size_ > 0) {
    const std::size_t excluded_in_tree = tree_size_ > limit ? tree_size_ - limit : 0;
    tree_->knn(q, std::min(tree_size_, k + excluded_in_tree), &pool);
    pool.erase(std::remove_if(pool.begin(), pool.end(),
                              [&](const auto& p) { return p.second >= limit || !eligible(p.second); }),
               pool.end());
  }
  // Stage 1b: linear over the keyframes added since the last rebuild.
  for (std::size_t i = tree_size_; i < limit; ++i) {
    if (!eligible(i)) continue;
    float d2 = 0.0f;
    for (int j = 0; j < R; ++j) {
      const float e = ring_keys_[i * R + j] - q[j];
      d2 += e * e;
    }
    pool.emplace_back(d2, static_cast<std::uint32_t>(i));
  }
  std::sort(pool.begin(), pool.end());
  if (pool.size() > k) pool.resize(k);
  // Stage 2: column-shift distance.
  std::vector<LoopCandidate> out;
  for (const auto& [d2, i] : pool) {
    const ScanContextMatch m = scanContextDistance(d, descriptors_[i], config_.descriptor.search_window);
    if (m.distance > config_.max_distance) continue;
    LoopCandidate c;
    c.query_id = id;
    c.match_id = ids_[i];
    c.score = 1.0 - m.distance;
    c.yaw = m.yaw;
    out.push_back(c);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const LoopCandidate& a, const LoopCandidate& b) { return a.score > b.score; });
  if (out.size() > options.max_candidates) out.resize(options.max_candidates);
  return out;
}

void ScanContextDetector::clear() {
  ids_.clear();
  stamps_.clear();
  descriptors_.clear();
  ring_keys_.clear();
  tree_.reset();
  tree_size_ = 0;
}

Status ScanContextDetector::save(std::vector<std::uint8_t>* blob) const {
  if (blob == nullptr) return Status::InvalidArgument("ScanContextDetector::save: null blob");
  detail::BlobWriter w(blob);
  detail::putHeader(w, kMagic, kVersion);
  const ScanContextConfig& c = config_.descriptor;
  w.put(static_cast<std::int32_t>(c.num_rings));
  w.put(static_cast<std::int32_t>(c.num_sectors));
  w.put(c.max_radius);
  w.put(c.min_radius);
  w.put(c.height_offset);
  w.put(static_cast<std::uint64_t>(ids_.size()));
  for (std::size_t i = 0; i < ids_.size(); ++i) {
    w.put(ids_[i]);
    w.put(stamps_[i]);
    w.putArray(descriptors_[i].bins.data(), static_cast<std::size_t>(descriptors_[i].bins.size()));
  }
  return Status::Ok();
}

Status ScanContextDetector::load(const std::vector<std::uint8_t>& blob) {
  detail::BlobReader r(blob, "ScanContextDetector::load");
  LVI_RETURN_IF_ERROR(detail::checkHeader(r, kMagic, kVersion));
  ScanContextConfig c = config_.descriptor;
  std::int32_t rings = 0, sectors = 0;
  LVI_RETURN_IF_ERROR(r.get(&rings));
  LVI_RETURN_IF_ERROR(r.get(&sectors));
  LVI_RETURN_IF_ERROR(r.get(&c.max_radius));
  LVI_RETURN_IF_ERROR(r.get(&c.min_radius));
  LVI_RETURN_IF_ERROR(r.get(&c.height_offset));
  c.num_rings = rings;
  c.num_sectors = sectors;
  Status v = c.validate();
  if (!v.ok()) return Status::DataLoss("ScanContextDetector::load: corrupt header (" + v.message() + ")");
  std::uint64_t n = 0;
  LVI_RETURN_IF_ERROR(r.get(&n));
  const std::size_t entry_bytes = 16 + sizeof(float) * static_cast<std::size_t>(rings) * sectors;
  if (n > r.remaining() / entry_bytes)
    return Status::DataLoss("ScanContextDetector::load: blob claims " + std::to_string(n) +
                            " keyframes but holds fewer");
  ScanContextDetectorConfig cfg = config_;
  cfg.descriptor = c;
  ScanContextDetector fresh(cfg);
  for (std::uint64_t i = 0; i < n; ++i) {
    KeyframeId id = 0;
    double stamp = 0.0;
    ScanContext d;
    d.num_rings = rings;
    d.num_sectors = sectors;
    d.bins.resize(rings, sectors);
    LVI_RETURN_IF_ERROR(r.get(&id));
    LVI_RETURN_IF_ERROR(r.get(&stamp));
    LVI_RETURN_IF_ERROR(r.getArray(d.bins.data(), static_cast<std::size_t>(d.bins.size())));
    if (!d.bins.allFinite() || (d.bins.array() < 0.0f).any())
      return Status::DataLoss("ScanContextDetector::load: corrupt descriptor " + std::to_string(i));
    Status s = fresh.addDescriptor(id, stamp, d);
    if (!s.ok()) return Status::DataLoss("ScanContextDetector::load: " + s.message());
  }
  if (r.remaining() != 0)
    return Status::DataLoss("ScanContextDetector::load: trailing bytes after the database");
  *this = std::move(fresh);
  return Status::Ok();
}

}  // namespace lvi::loop
