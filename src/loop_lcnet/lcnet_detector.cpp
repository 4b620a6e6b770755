#include "lvi/loop/lcnet_detector.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <numeric>

#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>

#ifndef LVI_LCNET_DEFAULT_MODEL_DIR
#define LVI_LCNET_DEFAULT_MODEL_DIR "tools/lcnet/models"
#endif

namespace lvi::loop {

namespace {

constexpr char kMagic[4] = {'L', 'C', 'N', 'T'};
constexpr std::uint32_t kBlobVersion = 1;

void normalize(float* v, std::size_t n, std::size_t stride) {
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) s += double(v[i * stride]) * v[i * stride];
  const float inv = static_cast<float>(1.0 / (std::sqrt(s) + 1e-6));  // as lcnet_model.py
  for (std::size_t i = 0; i < n; ++i) v[i * stride] *= inv;
}

Status checkReadable(const std::string& path, const char* what) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return Status::IoError(std::string("LcNetDetector: cannot open the ") + what + " model '" + path + "'");
  char c = 0;
  if (!f.get(c)) return Status::ParseError(std::string("LcNetDetector: the ") + what + " model '" + path + "' is empty");
  return Status::Ok();
}

template <typename T>
void put(std::vector<std::uint8_t>* out, const T* v, std::size_t n = 1) {
  const auto* b = reinterpret_cast<const std::uint8_t*>(v);
  out->insert(out->end(), b, b + n * sizeof(T));
}

struct Reader {
  const std::vector<std::uint8_t>& in;
  std::size_t pos = 0;
  template <typename T>
  bool get(T* v, std::size_t n = 1) {
    if (n > (in.size() - pos) / sizeof(T)) return false;
    if (n > 0) std::memcpy(v, in.data() + pos, n * sizeof(T));
    pos += n * sizeof(T);
    return true;
  }
};

Status runEncoder(cv::dnn::Net& net, const PolarBevConfig& p, const std::vector<float>& bev, LcNetDescriptor* out,
                  std::size_t* c, std::size_t* w);

}  // namespace

std::string defaultLcNetModelDir() {
  const char* env = std::getenv("LVI_LCNET_MODEL_DIR");
  if (env != nullptr && env[0] != '\0') return env;
  return LVI_LCNET_DEFAULT_MODEL_DIR;
}

Status LcNetConfig::validate() const {
  LVI_RETURN_IF_ERROR(projection.validate());
  if (retrieval_candidates == 0) return Status::InvalidArgument("LcNetConfig: retrieval_candidates must be > 0");
  if (!(min_score >= 0.0 && min_score <= 1.0)) return Status::InvalidArgument("LcNetConfig: min_score must be in [0, 1]");
  return Status::Ok();
}

struct LcNetDetector::Nets {
  cv::dnn::Net encoder;
  cv::dnn::Net head;
};

LcNetDetector::LcNetDetector(const LcNetConfig& config, std::unique_ptr<Nets> nets)
    : config_(config), nets_(std::move(nets)) {}

LcNetDetector::~LcNetDetector() = default;

Expected<std::unique_ptr<LcNetDetector>> LcNetDetector::create(const LcNetConfig& config_in) {
  LVI_RETURN_IF_ERROR(config_in.validate());
  LcNetConfig config = config_in;
  if (config.encoder_path.empty()) config.encoder_path = defaultLcNetModelDir() + "/lcnet_encoder.onnx";
  if (config.head_path.empty()) config.head_path = defaultLcNetModelDir() + "/lcnet_head.onnx";
  LVI_RETURN_IF_ERROR(checkReadable(config.encoder_path, "encoder"));
  LVI_RETURN_IF_ERROR(checkReadable(config.head_path, "head"));
  auto nets = std::make_unique<Nets>();
  try {
    nets->encoder = cv::dnn::readNetFromONNX(config.encoder_path);
  } catch (const std::exception& e) {
    return Status::ParseError("LcNetDetector: cannot load the encoder model '" + config.encoder_path + "': " + e.what());
  }
  try {
    nets->head = cv::dnn::readNetFromONNX(config.head_path);
  } catch (const std::exception& e) {
    return Status::ParseError("LcNetDetector: cannot load the head model '" + config.head_path + "': " + e.what());
  }
  if (nets->encoder.empty() || nets->head.empty())
    return Status::ParseError("LcNetDetector: a model file holds no network");
  for (auto* n : {&nets->encoder, &nets->head}) {
    n->setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    n->setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  }
  std::unique_ptr<LcNetDetector> d(new LcNetDetector(config, std::move(nets)));
  // Probe: the encoder must accept the configured projection, and the head the encoder's output.
  const std::vector<float> zero(config.projection.size(), 0.0f);
  LcNetDescriptor probe;
  const Status st = runEncoder(d->nets_->encoder, config.projection, zero, &probe, &d->local_channels_, &d->local_width_);
  if (!st.ok())
    return Status::FailedPrecondition("LcNetDetector: the encoder does not fit the configured projection (" +
                                      std::to_string(config.projection.rings) + " x " +
                                      std::to_string(config.projection.sectors) + "): " + st.message());
  d->global_dim_ = probe.global.size();
  auto ok = d->compare(probe, probe);
  if (!ok.ok()) return Status::FailedPrecondition("LcNetDetector: the head does not fit the encoder: " + ok.status().message());
  return d;
}

namespace {

// The encoder on one projection: raw outputs and their shape (C, W).
Status runEncoder(cv::dnn::Net& net, const PolarBevConfig& p, const std::vector<float>& bev, LcNetDescriptor* out,
                  std::size_t* c, std::size_t* w) {
  try {
    const int shape[4] = {1, PolarBevConfig::kChannels, p.rings, p.sectors};
    cv::Mat in(4, shape, CV_32F, const_cast<float*>(bev.data()));
    net.setInput(in, "bev");
    std::vector<cv::Mat> outs;
    net.forward(outs, std::vector<cv::String>{"local", "global"});
    if (outs.size() != 2 || outs[0].dims != 3 || outs[0].size[0] != 1 || outs[1].total() == 0)
      return Status::FailedPrecondition("LcNetDetector: the encoder's outputs are not (1, C, W) and (1, G)");
    *c = outs[0].size[1];
    *w = outs[0].size[2];
    const cv::Mat loc = outs[0].isContinuous() ? outs[0] : outs[0].clone();
    const cv::Mat glo = outs[1].isContinuous() ? outs[1] : outs[1].clone();
    out->local.assign(loc.ptr<float>(), loc.ptr<float>() + (*c) * (*w));
    out->global.assign(glo.ptr<float>(), glo.ptr<float>() + glo.total());
  } catch (const std::exception& e) {
    return Status::FailedPrecondition(std::string("LcNetDetector: encoder failed: ") + e.what());
  }
  for (float v : out->local)
    if (!std::isfinite(v)) return Status::NumericalError("LcNetDetector: non-finite encoder output");
  for (float v : out->global)
    if (!std::isfinite(v)) return Status::NumericalError("LcNetDetector: non-finite encoder output");
  return Status::Ok();
}

}  // namespace

Expected<LcNetDescriptor> LcNetDetector::describeImage(const std::vector<float>& bev, bool raw) const {
  const auto& p = config_.projection;
  if (bev.size() != p.size())
    return Status::InvalidArgument("LcNetDetector: projection has " + std::to_string(bev.size()) + " values, expected " +
                                   std::to_string(p.size()));
  LcNetDescriptor out;
  std::size_t c = 0, w = 0;
  LVI_RETURN_IF_ERROR(runEncoder(nets_->encoder, p, bev, &out, &c, &w));
  if (c != local_channels_ || w != local_width_ || out.global.size() != global_dim_)
    return Status::Internal("LcNetDetector: encoder output shape changed");
  if (!raw) {
    for (std::size_t j = 0; j < w; ++j) normalize(out.local.data() + j, c, w);  // per column
    normalize(out.global.data(), out.global.size(), 1);
  }
  return out;
}

Expected<LcNetDescriptor> LcNetDetector::describe(const PointCloud& cloud) const {
  auto bev = projectPolarBev(cloud, config_.projection);
  if (!bev.ok()) return bev.status();
  return describeImage(*bev);
}

Expected<LcNetPairScore> LcNetDetector::compare(const LcNetDescriptor& q, const LcNetDescriptor& c) const {
  const std::size_t nl = local_channels_ * local_width_;
  if (q.local.size() != nl || c.local.size() != nl || q.global.size() != global_dim_ || c.global.size() != global_dim_)
    return Status::InvalidArgument("LcNetDetector::compare: descriptor sizes do not match the model");
  LcNetPairScore s;
  try {
    const int sl[3] = {1, static_cast<int>(local_channels_), static_cast<int>(local_width_)};
    const int sg[2] = {1, static_cast<int>(global_dim_)};
    nets_->head.setInput(cv::Mat(3, sl, CV_32F, const_cast<float*>(q.local.data())), "fq");
    nets_->head.setInput(cv::Mat(3, sl, CV_32F, const_cast<float*>(c.local.data())), "fc");
    nets_->head.setInput(cv::Mat(2, sg, CV_32F, const_cast<float*>(q.global.data())), "gq");
    nets_->head.setInput(cv::Mat(2, sg, CV_32F, const_cast<float*>(c.global.data())), "gc");
    std::vector<cv::Mat> outs;
    nets_->head.forward(outs, std::vector<cv::String>{"overlap", "yaw_cs"});
    if (outs.size() != 2 || outs[0].total() != 1 || outs[1].total() != 2)
      return Status::FailedPrecondition("LcNetDetector: the head's outputs are not (1, 1) and (1, 2)");
    const cv::Mat cs = outs[1].isContinuous() ? outs[1] : outs[1].clone();
    s.logit = outs[0].ptr<float>()[0];
    s.cos_yaw = cs.ptr<float>()[0];
    s.sin_yaw = cs.ptr<float>()[1];
  } catch (const std::exception& e) {
    return Status::FailedPrecondition(std::string("LcNetDetector: head failed: ") + e.what());
  }
  if (!std::isfinite(s.logit) || !std::isfinite(s.cos_yaw) || !std::isfinite(s.sin_yaw))
    return Status::NumericalError("LcNetDetector: non-finite head output");
  s.overlap = 1.0 / (1.0 + std::exp(-s.logit));
  s.yaw = std::atan2(s.sin_yaw, s.cos_yaw);  // the network regresses (cos, sin): atan2 here
  return s;
}

Status LcNetDetector::addKeyframe(const LoopKeyframe& kf) {
  if (kf.cloud == nullptr || kf.cloud->empty()) return Status::InvalidArgument("LcNetDetector: keyframe without a cloud");
  if (!entries_.empty() && kf.id <= entries_.back().id)
    return Status::InvalidArgument("LcNetDetector: keyframe ids must increase");
  auto d = describe(*kf.cloud);
  if (!d.ok()) return d.status();
  entries_.push_back({kf.id, kf.stamp, std::move(d).value()});
  return Status::Ok();
}

Expected<std::vector<LoopCandidate>> LcNetDetector::query(const LoopKeyframe& kf, const LoopQueryOptions& options) const {
  LVI_RETURN_IF_ERROR(options.validate());
  if (kf.cloud == nullptr || kf.cloud->empty()) return Status::InvalidArgument("LcNetDetector: query without a cloud");
  auto qd = describe(*kf.cloud);
  if (!qd.ok()) return qd.status();
  const std::size_t n = entries_.size();
  // Retrieval: brute-force cosine over the global descriptors (normalised: a dot product).
  std::vector<std::pair<float, std::size_t>> sims;
  sims.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (n - i <= options.exclude_recent_keyframes) continue;
    if (std::abs(kf.stamp - entries_[i].stamp) < options.exclude_recent_seconds) continue;
    const auto& g = entries_[i].descriptor.global;
    const float dot = std::inner_product(g.begin(), g.end(), qd->global.begin(), 0.0f);
    sims.emplace_back(-dot, i);
  }
  const std::size_t k = std::min(config_.retrieval_candidates, sims.size());
  std::partial_sort(sims.begin(), sims.begin() + k, sims.end());
  // Re-ranking by the head's overlap probability.
  std::vector<LoopCandidate> out;
  for (std::size_t r = 0; r < k; ++r) {
    const auto& e = entries_[sims[r].second];
    auto s = compare(*qd, e.descriptor);
    if (!s.ok()) return s.status();
    if (s->overlap < config_.min_score) continue;
    LoopCandidate c;
    c.query_id = kf.id;
    c.match_id = e.id;
    c.score = s->overlap;
    c.yaw = s->yaw;
    out.push_back(c);
  }
  std::stable_sort(out.begin(), out.end(), [](const LoopCandidate& a, const LoopCandidate& b) { return a.score > b.score; });
  if (out.size() > options.max_candidates) out.resize(options.max_candidates);
  return out;
}

std::size_t LcNetDetector::size() const { return entries_.size(); }

void LcNetDetector::clear() { entries_.clear(); }

// Blob: "LCNT", u32 version, u32 C, u32 W, u32 G, u64 count, then per keyframe
// u64 id, f64 stamp, C·W f32 local, G f32 global (little-endian hosts).
Status LcNetDetector::save(std::vector<std::uint8_t>* blob) const {
  if (blob == nullptr) return Status::InvalidArgument("LcNetDetector::save: null blob");
  blob->clear();
  put(blob, kMagic, 4);
  const std::uint32_t hdr[4] = {kBlobVersion, static_cast<std::uint32_t>(local_channels_),
                                static_cast<std::uint32_t>(local_width_), static_cast<std::uint32_t>(global_dim_)};
  put(blob, hdr, 4);
  const std::uint64_t count = entries_.size();
  put(blob, &count);
  for (const auto& e : entries_) {
    put(blob, &e.id);
    put(blob, &e.stamp);
    put(blob, e.descriptor.local.data(), e.descriptor.local.size());
    put(blob, e.descriptor.global.data(), e.descriptor.global.size());
  }
  return Status::Ok();
}

Status LcNetDetector::load(const std::vector<std::uint8_t>& blob) {
  Reader r{blob};
  char magic[4];
  std::uint32_t hdr[4];
  std::uint64_t count = 0;
  if (!r.get(magic, 4) || std::memcmp(magic, kMagic, 4) != 0)
    return Status::DataLoss("LcNetDetector::load: not an LC-Net database (bad magic)");
  if (!r.get(hdr, 4) || !r.get(&count)) return Status::DataLoss("LcNetDetector::load: truncated header");
  if (hdr[0] != kBlobVersion)
    return Status::Unsupported("LcNetDetector::load: database version " + std::to_string(hdr[0]) + ", expected " +
                               std::to_string(kBlobVersion));
  if (hdr[1] != local_channels_ || hdr[2] != local_width_ || hdr[3] != global_dim_)
    return Status::FailedPrecondition("LcNetDetector::load: the database was made by a model with other descriptor sizes");
  const std::size_t nl = local_channels_ * local_width_;
  const std::size_t per = sizeof(std::uint64_t) + sizeof(double) + (nl + global_dim_) * sizeof(float);
  if (count > r.in.size() / per) return Status::DataLoss("LcNetDetector::load: blob claims more keyframes than it holds");
  std::vector<Entry> entries(count);
  for (auto& e : entries) {
    e.descriptor.local.resize(nl);
    e.descriptor.global.resize(global_dim_);
    if (!r.get(&e.id) || !r.get(&e.stamp) || !r.get(e.descriptor.local.data(), nl) ||
        !r.get(e.descriptor.global.data(), global_dim_))
      return Status::DataLoss("LcNetDetector::load: truncated database");
  }
  if (r.pos != blob.size()) return Status::DataLoss("LcNetDetector::load: trailing bytes after the database");
  for (std::size_t i = 1; i < entries.size(); ++i)
    if (entries[i].id <= entries[i - 1].id) return Status::DataLoss("LcNetDetector::load: keyframe ids not increasing");
  entries_ = std::move(entries);
  return Status::Ok();
}

}  // namespace lvi::loop
