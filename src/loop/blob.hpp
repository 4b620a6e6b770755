// Internal: little-endian byte writer/reader for the detectors' database blobs. Every blob starts
// with a 4-byte magic and a uint32 version; the reader never reads past the end (a truncated or
// corrupt blob is a DataLoss status, never a crash).
#pragma once

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "lvi/core/status.hpp"

namespace lvi::loop::detail {

class BlobWriter {
 public:
  explicit BlobWriter(std::vector<std::uint8_t>* out) : out_(out) { out_->clear(); }
  template <typename T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>, "POD only");
    const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
    out_->insert(out_->end(), b, b + sizeof(T));
  }
  template <typename T>
  void putArray(const T* v, std::size_t n) {
    const auto* b = reinterpret_cast<const std::uint8_t*>(v);
    out_->insert(out_->end(), b, b + n * sizeof(T));
  }

 private:
  std::vector<std::uint8_t>* out_;
};

class BlobReader {
 public:
  BlobReader(const std::vector<std::uint8_t>& in, std::string what) : in_(in), what_(std::move(what)) {}
  template <typename T>
  Status get(T* v) {
    return getArray(v, 1);
  }
  template <typename T>
  Status getArray(T* v, std::size_t n) {
    static_assert(std::is_trivially_copyable_v<T>, "POD only");
    if (n > (in_.size() - pos_) / sizeof(T))
      return Status::DataLoss(what_ + ": blob truncated at byte " + std::to_string(pos_) + " of " +
                              std::to_string(in_.size()));
    if (n > 0) std::memcpy(v, in_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return Status::Ok();
  }
  std::size_t remaining() const { return in_.size() - pos_; }
  const std::string& what() const { return what_; }

 private:
  const std::vector<std::uint8_t>& in_;
  std::string what_;
  std::size_t pos_ = 0;
};

// Writes magic + version; checks them on reading.
inline void putHeader(BlobWriter& w, const char magic[4], std::uint32_t version) {
  w.putArray(magic, 4);
  w.put(version);
}
inline Status checkHeader(BlobReader& r, const char magic[4], std::uint32_t version) {
  char m[4] = {0, 0, 0, 0};
  std::uint32_t v = 0;
  if (!r.getArray(m, 4).ok() || std::memcmp(m, magic, 4) != 0)
    return Status::DataLoss(r.what() + ": not a " + std::string(magic, 4) + " database blob");
  LVI_RETURN_IF_ERROR(r.get(&v));
  if (v != version)
    return Status::Unsupported(r.what() + ": blob version " + std::to_string(v) +
                               ", this build reads version " + std::to_string(version));
  return Status::Ok();
}

}  // namespace lvi::loop::detail
