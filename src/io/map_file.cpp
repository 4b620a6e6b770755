// Map file: serialisation, verification and the atomic write. Layout in docs/data_formats.md.
#include "lvi/io/map_file.hpp"

#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string_view>
#include <system_error>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include "lvi/core/so3.hpp"

namespace lvi::io {
namespace {

constexpr std::array<std::uint8_t, 8> kMagic = {'L', 'V', 'I', 'M', 'A', 'P', '\r', '\n'};
constexpr std::array<std::uint8_t, 8> kEndMagic = {'L', 'V', 'I', 'E', 'N', 'D', '\r', '\n'};
constexpr std::size_t kHeaderBytes = 32;         // magic, version, count, size, flags, crc
constexpr std::size_t kSectionHeaderBytes = 24;  // type, flags, length, payload crc, header crc
constexpr std::size_t kTrailerBytes = 12;        // end magic, crc of everything before the crc
constexpr std::size_t kKeyframeFixedBytes = 8 + 8 + 7 * 8 + 8;  // id, stamp, q, t, point count
constexpr std::size_t kPointBytes = 3 * 4;

enum SectionType : std::uint32_t {
  kMetadata = 1,
  kLoopDetectorName = 2,
  kLoopDatabase = 3,
  kKeyframes = 4,
};

const char* sectionName(std::uint32_t type) {
  switch (type) {
    case kMetadata: return "metadata";
    case kLoopDetectorName: return "loop detector name";
    case kLoopDatabase: return "loop database";
    case kKeyframes: return "keyframes";
    default: return "unknown";
  }
}

constexpr std::array<std::uint32_t, 256> makeCrcTable() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    table[i] = c;
  }
  return table;
}

// --- little-endian writing -------------------------------------------------------------------
class Writer {
 public:
  void u32(std::uint32_t v) { for (int i = 0; i < 4; ++i) bytes_.push_back(std::uint8_t(v >> (8 * i))); }
  void u64(std::uint64_t v) { for (int i = 0; i < 8; ++i) bytes_.push_back(std::uint8_t(v >> (8 * i))); }
  void f64(double v) { std::uint64_t b; std::memcpy(&b, &v, 8); u64(b); }
  void f32(float v) { std::uint32_t b; std::memcpy(&b, &v, 4); u32(b); }
  void raw(const std::uint8_t* p, std::size_t n) { bytes_.insert(bytes_.end(), p, p + n); }
  std::vector<std::uint8_t>& bytes() { return bytes_; }
 private:
  std::vector<std::uint8_t> bytes_;
};

void putU32At(std::vector<std::uint8_t>* b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = std::uint8_t(v >> (8 * i));
}

// --- little-endian reading with bounds -------------------------------------------------------
std::uint32_t getU32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= std::uint32_t(p[i]) << (8 * i);
  return v;
}
std::uint64_t getU64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= std::uint64_t(p[i]) << (8 * i);
  return v;
}
double getF64(const std::uint8_t* p) { const std::uint64_t b = getU64(p); double v; std::memcpy(&v, &b, 8); return v; }
float getF32(const std::uint8_t* p) { const std::uint32_t b = getU32(p); float v; std::memcpy(&v, &b, 4); return v; }

void appendSection(Writer* w, std::uint32_t type, const std::uint8_t* payload, std::size_t n) {
  const std::size_t start = w->bytes().size();
  w->u32(type);
  w->u32(0);  // flags
  w->u64(n);
  w->u32(crc32(payload, n));
  w->u32(crc32(w->bytes().data() + start, kSectionHeaderBytes - 4));
  w->raw(payload, n);
}

Status parseKeyframes(const std::uint8_t* p, std::size_t n, const std::string& name,
                      const MapFileLimits& limits, std::vector<MapKeyframe>* out) {
  if (n < 8) return Status::DataLoss(name + ": keyframes section is " + std::to_string(n) + " bytes, needs at least 8");
  const std::uint64_t count = getU64(p);
  std::size_t at = 8;
  if (count > limits.max_keyframes) {
    return Status::DataLoss(name + ": keyframe count " + std::to_string(count) + " exceeds the limit " +
                            std::to_string(limits.max_keyframes));
  }
  if (count > (n - at) / kKeyframeFixedBytes) {
    return Status::DataLoss(name + ": keyframe count " + std::to_string(count) +
                            " does not fit in the keyframes section (" + std::to_string(n) + " bytes)");
  }
  out->clear();
  out->reserve(static_cast<std::size_t>(count));
  for (std::uint64_t k = 0; k < count; ++k) {
    const std::string where = name + ": keyframe " + std::to_string(k);
    if (n - at < kKeyframeFixedBytes) return Status::DataLoss(where + " is truncated");
    MapKeyframe kf;
    kf.id = getU64(p + at);
    kf.stamp = getF64(p + at + 8);
    const double qx = getF64(p + at + 16), qy = getF64(p + at + 24), qz = getF64(p + at + 32),
                 qw = getF64(p + at + 40);
    const Eigen::Vector3d t(getF64(p + at + 48), getF64(p + at + 56), getF64(p + at + 64));
    const std::uint64_t npts = getU64(p + at + 72);
    at += kKeyframeFixedBytes;
    if (!std::isfinite(kf.stamp)) return Status::ParseError(where + ": stamp is not finite");
    if (!t.allFinite()) return Status::ParseError(where + ": translation is not finite");
    auto R = SO3d::fromQuaternion(Eigen::Quaterniond(qw, qx, qy, qz), 1e-6);
    if (!R.ok()) return Status::ParseError(where + ": " + R.status().message());
    kf.T_world_imu = SE3d(*R, t);
    if (npts > limits.max_points_per_keyframe) {
      return Status::DataLoss(where + ": point count " + std::to_string(npts) + " exceeds the limit " +
                              std::to_string(limits.max_points_per_keyframe));
    }
    if (npts > (n - at) / kPointBytes) {
      return Status::DataLoss(where + ": point count " + std::to_string(npts) +
                              " does not fit in the bytes left (" + std::to_string(n - at) + ")");
    }
    kf.points_imu.resize(static_cast<std::size_t>(npts));
    for (auto& q : kf.points_imu) {
      q = Eigen::Vector3f(getF32(p + at), getF32(p + at + 4), getF32(p + at + 8));
      at += kPointBytes;
      if (!q.allFinite()) return Status::ParseError(where + ": a point is not finite");
    }
    out->push_back(std::move(kf));
  }
  if (at != n) {
    return Status::DataLoss(name + ": keyframes section has " + std::to_string(n - at) + " bytes past its last keyframe");
  }
  return Status::Ok();
}

std::string errnoText(int e) { return std::error_code(e, std::generic_category()).message(); }

// Writes all of `bytes` to fd; `budget` (when > 0) simulates a full disk after that many bytes.
Status writeAll(int fd, const std::vector<std::uint8_t>& bytes, std::size_t budget,
                const std::string& tmp_name) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    std::size_t chunk = bytes.size() - done;
    if (budget > 0) {
      if (done >= budget) return Status::IoError(tmp_name + ": write failed: " + errnoText(ENOSPC) + " (simulated)");
      chunk = std::min(chunk, budget - done);
    }
    const ssize_t w = ::write(fd, bytes.data() + done, chunk);
    if (w < 0) {
      if (errno == EINTR) continue;
      return Status::IoError(tmp_name + ": write failed: " + errnoText(errno));
    }
    done += static_cast<std::size_t>(w);
  }
  return Status::Ok();
}

}  // namespace

std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc) {
  static constexpr std::array<std::uint32_t, 256> kTable = makeCrcTable();
  crc = ~crc;
  for (std::size_t i = 0; i < size; ++i) crc = kTable[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

Status MapFileLimits::validate() const {
  if (max_file_bytes < kHeaderBytes + kTrailerBytes) return Status::InvalidArgument("MapFileLimits::max_file_bytes is below the size of an empty map file (44 bytes)");
  return Status::Ok();
}

Expected<std::vector<std::uint8_t>> serializeMapFile(const MapFileContents& c) {
  Writer kf;
  kf.u64(c.keyframes.size());
  for (std::size_t k = 0; k < c.keyframes.size(); ++k) {
    const MapKeyframe& f = c.keyframes[k];
    if (!std::isfinite(f.stamp) || !f.T_world_imu.isFinite()) {
      return Status::InvalidArgument("writeMapFile: keyframe " + std::to_string(k) + " (id " + std::to_string(f.id) +
                                     ") has a non-finite stamp or pose");
    }
    kf.u64(f.id);
    kf.f64(f.stamp);
    const Eigen::Quaterniond q = f.T_world_imu.so3().quaternion().normalized();
    kf.f64(q.x()); kf.f64(q.y()); kf.f64(q.z()); kf.f64(q.w());
    const Eigen::Vector3d& t = f.T_world_imu.translation();
    kf.f64(t.x()); kf.f64(t.y()); kf.f64(t.z());
    kf.u64(f.points_imu.size());
    for (const auto& p : f.points_imu) {
      if (!p.allFinite()) {
        return Status::InvalidArgument("writeMapFile: keyframe " + std::to_string(k) + " (id " + std::to_string(f.id) +
                                       ") has a non-finite point");
      }
      kf.f32(p.x()); kf.f32(p.y()); kf.f32(p.z());
    }
  }
  Writer w;
  w.raw(kMagic.data(), kMagic.size());
  w.u32(kMapFileVersion);
  w.u32(4);  // sections
  w.u64(0);  // file size, patched below
  w.u32(0);  // flags
  w.u32(0);  // header crc, patched below
  const auto* meta = reinterpret_cast<const std::uint8_t*>(c.metadata.data());
  const auto* lname = reinterpret_cast<const std::uint8_t*>(c.loop_detector_name.data());
  appendSection(&w, kMetadata, meta, c.metadata.size());
  appendSection(&w, kLoopDetectorName, lname, c.loop_detector_name.size());
  appendSection(&w, kLoopDatabase, c.loop_database.data(), c.loop_database.size());
  appendSection(&w, kKeyframes, kf.bytes().data(), kf.bytes().size());
  w.raw(kEndMagic.data(), kEndMagic.size());
  std::vector<std::uint8_t>& b = w.bytes();
  const std::uint64_t total = b.size() + 4;
  for (int i = 0; i < 8; ++i) b[16 + i] = std::uint8_t(total >> (8 * i));
  putU32At(&b, 28, crc32(b.data(), 28));
  w.u32(crc32(b.data(), b.size()));
  return std::move(b);
}

Expected<MapFileContents> parseMapFile(const std::uint8_t* data, std::size_t size, const std::string& name,
                                       const MapFileLimits& limits) {
  LVI_RETURN_IF_ERROR(limits.validate());
  if (size < kHeaderBytes) {
    return Status::DataLoss(name + ": truncated map file: " + std::to_string(size) + " bytes, the header alone is " +
                            std::to_string(kHeaderBytes));
  }
  if (std::memcmp(data, kMagic.data(), kMagic.size()) != 0) {
    return Status::ParseError(name + ": not an lvi_slam map file (bad magic)");
  }
  if (getU32(data + 28) != crc32(data, 28)) return Status::DataLoss(name + ": header checksum mismatch (corrupted file)");
  const std::uint32_t version = getU32(data + 8);
  if (version != kMapFileVersion) {
    return Status::Unsupported(name + ": map file version " + std::to_string(version) + ", this build reads version " +
                               std::to_string(kMapFileVersion));
  }
  const std::uint32_t sections = getU32(data + 12);
  const std::uint64_t declared = getU64(data + 16);
  if (declared > limits.max_file_bytes) {
    return Status::DataLoss(name + ": declared size " + std::to_string(declared) + " exceeds the limit " +
                            std::to_string(limits.max_file_bytes));
  }
  if (declared != size) {
    return Status::DataLoss(name + ": " + (size < declared ? "truncated map file" : "map file has trailing bytes") +
                            ": " + std::to_string(size) + " bytes, the header says " + std::to_string(declared));
  }
  if (size < kHeaderBytes + kTrailerBytes) return Status::DataLoss(name + ": map file has no room for its trailer");
  const std::size_t trailer = size - kTrailerBytes;
  if (std::memcmp(data + trailer, kEndMagic.data(), kEndMagic.size()) != 0) {
    return Status::DataLoss(name + ": end marker missing (truncated or corrupted file)");
  }
  if (getU32(data + size - 4) != crc32(data, size - 4)) {
    return Status::DataLoss(name + ": file checksum mismatch (corrupted file)");
  }

  MapFileContents out;
  bool seen[5] = {false, false, false, false, false};
  std::size_t at = kHeaderBytes;
  for (std::uint32_t s = 0; s < sections; ++s) {
    const std::string where = name + ": section " + std::to_string(s);
    if (trailer - at < kSectionHeaderBytes) return Status::DataLoss(where + ": header is truncated");
    const std::uint8_t* h = data + at;
    if (getU32(h + 20) != crc32(h, 20)) return Status::DataLoss(where + ": header checksum mismatch");
    const std::uint32_t type = getU32(h);
    const std::uint64_t len = getU64(h + 8);
    at += kSectionHeaderBytes;
    if (len > trailer - at) {
      return Status::DataLoss(where + " (" + sectionName(type) + "): length " + std::to_string(len) +
                              " exceeds the bytes left (" + std::to_string(trailer - at) + ")");
    }
    const std::uint8_t* p = data + at;
    const std::size_t n = static_cast<std::size_t>(len);
    if (getU32(h + 16) != crc32(p, n)) {
      return Status::DataLoss(where + " (" + sectionName(type) + "): checksum mismatch (corrupted file)");
    }
    at += n;
    if (type >= kMetadata && type <= kKeyframes) {
      if (seen[type]) return Status::ParseError(where + ": duplicate " + sectionName(type) + " section");
      seen[type] = true;
    }
    if ((type == kMetadata || type == kLoopDetectorName) && len > limits.max_string_bytes) {
      return Status::DataLoss(where + " (" + sectionName(type) + "): " + std::to_string(len) + " bytes exceeds the limit " +
                              std::to_string(limits.max_string_bytes));
    }
    switch (type) {
      case kMetadata: out.metadata.assign(reinterpret_cast<const char*>(p), n); break;
      case kLoopDetectorName: out.loop_detector_name.assign(reinterpret_cast<const char*>(p), n); break;
      case kLoopDatabase: out.loop_database.assign(p, p + n); break;
      case kKeyframes: LVI_RETURN_IF_ERROR(parseKeyframes(p, n, name, limits, &out.keyframes)); break;
      default: break;  // unknown sections (a later writer's additions) are skipped, CRC checked
    }
  }
  if (at != trailer) {
    return Status::DataLoss(name + ": " + std::to_string(trailer - at) + " unaccounted bytes after the last section");
  }
  if (!seen[kKeyframes]) return Status::ParseError(name + ": map file has no keyframes section");
  return out;
}

Expected<MapFileContents> readMapFile(const std::filesystem::path& path) { return readMapFile(path, MapFileLimits{}); }

Expected<MapFileContents> readMapFile(const std::filesystem::path& path, const MapFileLimits& limits) {
  LVI_RETURN_IF_ERROR(limits.validate());
  const std::string name = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    if (!std::filesystem::exists(path, ec)) return Status::NotFound(name + ": map file does not exist");
    return Status::IoError(name + ": not a regular file");
  }
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) return Status::IoError(name + ": cannot get the file size: " + ec.message());
  if (size > limits.max_file_bytes) {
    return Status::DataLoss(name + ": " + std::to_string(size) + " bytes exceeds the map file limit " +
                            std::to_string(limits.max_file_bytes));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::IoError(name + ": cannot open for reading");
  std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size))) {
    return Status::IoError(name + ": read failed after " + std::to_string(in.gcount()) + " of " + std::to_string(size) +
                           " bytes");
  }
  return parseMapFile(bytes.data(), bytes.size(), name, limits);
}

Status writeMapFile(const std::filesystem::path& path, const MapFileContents& contents) {
  return writeMapFile(path, contents, MapWriteOptions{});
}

Status writeMapFile(const std::filesystem::path& path, const MapFileContents& contents, const MapWriteOptions& options) {
  auto bytes = serializeMapFile(contents);
  if (!bytes.ok()) return bytes.status();
  if (path.filename().empty()) return Status::InvalidArgument("writeMapFile: '" + path.string() + "' names no file");
  const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  // A unique temporary name in the target's folder (rename is atomic only within one file system).
  int fd = -1;
  std::filesystem::path tmp;
  const auto nonce0 = static_cast<unsigned long long>(std::chrono::steady_clock::now().time_since_epoch().count());
  for (int attempt = 0; attempt < 16 && fd < 0; ++attempt) {
    tmp = dir / (path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                 std::to_string((nonce0 + static_cast<unsigned long long>(attempt) * 7919ull) % 1000000007ull));
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0 && errno != EEXIST) {
      return Status::IoError(path.string() + ": cannot create the temporary file " + tmp.string() + ": " + errnoText(errno));
    }
  }
  if (fd < 0) return Status::IoError(path.string() + ": cannot create a unique temporary file in " + dir.string());
  auto fail = [&](Status s) {
    if (fd >= 0) ::close(fd);
    ::unlink(tmp.c_str());
    return s;
  };
  Status st = writeAll(fd, *bytes, options.fail_after_bytes, tmp.string());
  if (!st.ok()) return fail(st);
  if (options.fsync && ::fsync(fd) != 0) return fail(Status::IoError(tmp.string() + ": fsync failed: " + errnoText(errno)));
  const int rc = ::close(fd);
  fd = -1;
  if (rc != 0) return fail(Status::IoError(tmp.string() + ": close failed: " + errnoText(errno)));
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    return fail(Status::IoError(path.string() + ": cannot rename the temporary file over it: " + errnoText(errno)));
  }
  if (options.fsync) {
    // Make the rename durable; a failure here does not undo the (already visible) new file.
    const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      ::fsync(dfd);
      ::close(dfd);
    }
  }
  return Status::Ok();
}

}  // namespace lvi::io
