// Map file: round trip, truncation, bit flips, crash safety of the atomic save, versions, hostile
// lengths.
#include <cstdio>
#include <cstring>
#include <limits>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "lvi/io/map_file.hpp"

namespace lvi::io {
namespace {

namespace fs = std::filesystem;

class Scratch {
 public:
  Scratch() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() /
            ("lvi_map_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  fs::path operator/(const std::string& s) const { return path_ / s; }
  const fs::path& path() const { return path_; }
  std::vector<fs::path> entries() const {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(path_)) out.push_back(e.path());
    return out;
  }

 private:
  fs::path path_;
};

MapFileContents makeMap(int keyframes, int points, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-50.f, 50.f);
  MapFileContents m;
  for (int k = 0; k < keyframes; ++k) {
    MapKeyframe kf;
    kf.id = 1000 + static_cast<std::uint64_t>(k) * 3;
    kf.stamp = 1.5e9 + 0.1 * k;
    kf.T_world_imu = SE3d::sampleUniform(rng, 20.0);
    for (int i = 0; i < points; ++i) kf.points_imu.emplace_back(u(rng), u(rng), u(rng));
    m.keyframes.push_back(std::move(kf));
  }
  m.loop_detector_name = "scan_context";
  for (int i = 0; i < 37; ++i) m.loop_database.push_back(static_cast<std::uint8_t>(rng()));
  m.metadata = "lidar: velodyne\nvoxel: 0.5\n";
  return m;
}

void expectSameMap(const MapFileContents& a, const MapFileContents& b) {
  ASSERT_EQ(a.keyframes.size(), b.keyframes.size());
  for (std::size_t k = 0; k < a.keyframes.size(); ++k) {
    const auto& x = a.keyframes[k];
    const auto& y = b.keyframes[k];
    EXPECT_EQ(x.id, y.id);
    EXPECT_EQ(x.stamp, y.stamp);
    // The quaternion is stored as written (normalised double): the pose comes back to ~1 ulp.
    EXPECT_TRUE(x.T_world_imu.isApprox(y.T_world_imu, 1e-15)) << k;
    EXPECT_EQ(x.T_world_imu.translation(), y.T_world_imu.translation());
    ASSERT_EQ(x.points_imu.size(), y.points_imu.size());
    for (std::size_t i = 0; i < x.points_imu.size(); ++i) EXPECT_EQ(x.points_imu[i], y.points_imu[i]);
  }
  EXPECT_EQ(a.loop_detector_name, b.loop_detector_name);
  EXPECT_EQ(a.loop_database, b.loop_database);
  EXPECT_EQ(a.metadata, b.metadata);
}

std::vector<std::uint8_t> readBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), {});
}
void writeBytes(const fs::path& p, const std::vector<std::uint8_t>& b) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}
void putU32(std::vector<std::uint8_t>* b, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) (*b)[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void putU64(std::vector<std::uint8_t>* b, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) (*b)[at + i] = static_cast<std::uint8_t>(v >> (8 * i));
}
// Recomputes the header CRC and the whole-file CRC after a deliberate edit, so that the edit
// itself (not the checksum) is what the reader has to catch.
void refreshCrcs(std::vector<std::uint8_t>* b) {
  putU32(b, 28, crc32(b->data(), 28));
  putU32(b, b->size() - 4, crc32(b->data(), b->size() - 4));
}

TEST(Crc32, MatchesTheStandardCheckValue) {
  const std::string s = "123456789";
  EXPECT_EQ(crc32(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()), 0xCBF43926u);
  const auto* p = reinterpret_cast<const std::uint8_t*>(s.data());
  EXPECT_EQ(crc32(p + 4, 5, crc32(p, 4)), 0xCBF43926u);
}

TEST(MapFile, RoundTripIsExact) {
  Scratch dir;
  const MapFileContents m = makeMap(5, 100, 1);
  ASSERT_TRUE(writeMapFile(dir / "a.lvimap", m).ok());
  auto r = readMapFile(dir / "a.lvimap");
  ASSERT_TRUE(r.ok()) << r.status().message();
  expectSameMap(m, *r);
  EXPECT_EQ(dir.entries().size(), 1u) << "no temporary file may be left behind";
}

TEST(MapFile, EmptyMapRoundTrips) {
  Scratch dir;
  ASSERT_TRUE(writeMapFile(dir / "e.lvimap", MapFileContents{}).ok());
  auto r = readMapFile(dir / "e.lvimap");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_TRUE(r->keyframes.empty());
  EXPECT_TRUE(r->metadata.empty());
}

TEST(MapFile, OverwriteReplacesTheOldMap) {
  Scratch dir;
  ASSERT_TRUE(writeMapFile(dir / "a.lvimap", makeMap(2, 10, 1)).ok());
  const MapFileContents m2 = makeMap(3, 7, 2);
  ASSERT_TRUE(writeMapFile(dir / "a.lvimap", m2).ok());
  auto r = readMapFile(dir / "a.lvimap");
  ASSERT_TRUE(r.ok());
  expectSameMap(m2, *r);
}

TEST(MapFile, NonFiniteInputIsRejectedAndNothingWritten) {
  Scratch dir;
  MapFileContents m = makeMap(2, 4, 3);
  m.keyframes[1].points_imu[2].y() = std::numeric_limits<float>::quiet_NaN();
  Status s = writeMapFile(dir / "n.lvimap", m);
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  m = makeMap(2, 4, 3);
  m.keyframes[0].stamp = std::numeric_limits<double>::infinity();
  EXPECT_EQ(writeMapFile(dir / "n.lvimap", m).code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(dir.entries().empty());
}

TEST(MapFile, EveryTruncationIsRejected) {
  Scratch dir;
  const auto bytes = serializeMapFile(makeMap(2, 3, 4));
  ASSERT_TRUE(bytes.ok());
  for (std::size_t n = 0; n < bytes->size(); ++n) {
    auto r = parseMapFile(bytes->data(), n, "cut");
    ASSERT_FALSE(r.ok()) << "prefix of " << n << " bytes accepted";
    // Short prefixes cannot have the magic, otherwise it is DataLoss ("truncated ...").
    if (n >= 32) {
      EXPECT_EQ(r.status().code(), StatusCode::kDataLoss) << n << ": " << r.status().message();
      EXPECT_NE(r.status().message().find("truncated"), std::string::npos) << r.status().message();
    }
  }
  // Through the file API as well, for a few lengths.
  for (std::size_t n : {std::size_t{0}, std::size_t{10}, bytes->size() / 2, bytes->size() - 1}) {
    writeBytes(dir / "t.lvimap", std::vector<std::uint8_t>(bytes->begin(), bytes->begin() + n));
    auto r = readMapFile(dir / "t.lvimap");
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("t.lvimap"), std::string::npos) << r.status().message();
  }
}

TEST(MapFile, EverySingleBitFlipIsRejected) {
  const auto bytes = serializeMapFile(makeMap(2, 3, 5));
  ASSERT_TRUE(bytes.ok());
  std::vector<std::uint8_t> b = *bytes;
  for (std::size_t i = 0; i < b.size(); ++i) {
    for (int bit = 0; bit < 8; ++bit) {
      b[i] ^= static_cast<std::uint8_t>(1u << bit);
      auto r = parseMapFile(b.data(), b.size(), "flip");
      EXPECT_FALSE(r.ok()) << "flip of byte " << i << " bit " << bit << " accepted";
      b[i] ^= static_cast<std::uint8_t>(1u << bit);
    }
  }
  EXPECT_TRUE(parseMapFile(b.data(), b.size(), "flip").ok());
}

TEST(MapFile, TrailingBytesAreRejected) {
  auto b = *serializeMapFile(makeMap(1, 2, 6));
  b.push_back(0);
  auto r = parseMapFile(b.data(), b.size(), "tail");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
}

TEST(MapFile, WrongVersionIsUnsupported) {
  auto b = *serializeMapFile(makeMap(1, 2, 7));
  putU32(&b, 8, kMapFileVersion + 1);
  refreshCrcs(&b);
  auto r = parseMapFile(b.data(), b.size(), "v");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kUnsupported);
  EXPECT_NE(r.status().message().find("version " + std::to_string(kMapFileVersion + 1)), std::string::npos)
      << r.status().message();
}

TEST(MapFile, NotAMapFile) {
  Scratch dir;
  std::ofstream(dir / "x.txt") << "hello, this is a text file that is long enough to have a header";
  auto r = readMapFile(dir / "x.txt");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kParseError);
  EXPECT_EQ(readMapFile(dir / "missing.lvimap").status().code(), StatusCode::kNotFound);
  EXPECT_FALSE(readMapFile(dir.path()).ok());  // a directory
}

// Layout used below (docs/data_formats.md): header 32 bytes, then section 0 (metadata) header at
// 32: type u32, flags u32, length u64 at 40, payload crc u32 at 48, header crc u32 at 52.
TEST(MapFile, HostileLengthsAreRejectedWithoutAllocating) {
  const MapFileContents m = makeMap(1, 2, 8);
  const auto good = *serializeMapFile(m);
  {  // a section length far beyond the file
    auto b = good;
    putU64(&b, 40, 0xFFFFFFFFFFFFull);
    putU32(&b, 52, crc32(b.data() + 32, 20));
    refreshCrcs(&b);
    auto r = parseMapFile(b.data(), b.size(), "len");
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss);
    EXPECT_NE(r.status().message().find("exceeds the bytes left"), std::string::npos) << r.status().message();
  }
  // Find the keyframes section (the last one) and forge its counts, with valid CRCs.
  std::size_t at = 32;
  std::size_t kf_payload = 0;
  for (int s = 0; s < 4; ++s) {
    const std::uint32_t type = good[at];
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= std::uint64_t(good[at + 8 + i]) << (8 * i);
    if (type == 4) kf_payload = at + 24;
    at += 24 + len;
  }
  ASSERT_GT(kf_payload, 0u);
  auto forge = [&](std::size_t offset, std::uint64_t value) {
    auto b = good;
    putU64(&b, kf_payload + offset, value);
    const std::size_t h = kf_payload - 24;
    std::uint64_t len = 0;
    for (int i = 0; i < 8; ++i) len |= std::uint64_t(b[h + 8 + i]) << (8 * i);
    putU32(&b, h + 16, crc32(b.data() + kf_payload, len));
    putU32(&b, h + 20, crc32(b.data() + h, 20));
    refreshCrcs(&b);
    return b;
  };
  for (std::uint64_t hostile : {std::uint64_t{2}, std::uint64_t{1} << 40, ~std::uint64_t{0}}) {
    auto b = forge(0, hostile);  // keyframe count
    auto r = parseMapFile(b.data(), b.size(), "count");
    ASSERT_FALSE(r.ok()) << hostile;
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss) << r.status().message();
  }
  for (std::uint64_t hostile : {std::uint64_t{3}, std::uint64_t{1} << 33, ~std::uint64_t{0}}) {
    auto b = forge(8 + 72, hostile);  // point count of keyframe 0
    auto r = parseMapFile(b.data(), b.size(), "points");
    ASSERT_FALSE(r.ok()) << hostile;
    EXPECT_EQ(r.status().code(), StatusCode::kDataLoss) << r.status().message();
  }
  {  // limits below the content
    MapFileLimits lim;
    lim.max_points_per_keyframe = 1;
    auto r = parseMapFile(good.data(), good.size(), "lim", lim);
    ASSERT_FALSE(r.ok());
    EXPECT_NE(r.status().message().find("limit"), std::string::npos);
  }
  {  // a declared file size beyond the limit
    auto b = good;
    putU64(&b, 16, ~std::uint64_t{0});
    refreshCrcs(&b);
    EXPECT_EQ(parseMapFile(b.data(), b.size(), "size").status().code(), StatusCode::kDataLoss);
  }
}

TEST(MapFile, CorruptQuaternionIsAParseError) {
  const auto good = *serializeMapFile(makeMap(1, 0, 9));
  // Keyframe 0's qx is at payload + 8 (count) + 16 (id, stamp).
  auto b = good;
  const std::size_t kf_payload = good.size() - 12 - (8 + 80);
  ASSERT_EQ(b[kf_payload - 24], 4u);
  const double two = 2.0;
  std::uint64_t bits;
  std::memcpy(&bits, &two, 8);
  putU64(&b, kf_payload + 8 + 16, bits);
  putU32(&b, kf_payload - 8, crc32(b.data() + kf_payload, 88));
  putU32(&b, kf_payload - 4, crc32(b.data() + kf_payload - 24, 20));
  refreshCrcs(&b);
  auto r = parseMapFile(b.data(), b.size(), "q");
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kParseError) << r.status().message();
}

// --- crash safety -------------------------------------------------------------------------------

TEST(MapFileCrash, TempFileLeftByACrashDoesNotHurt) {
  Scratch dir;
  const MapFileContents old_map = makeMap(3, 20, 10);
  ASSERT_TRUE(writeMapFile(dir / "m.lvimap", old_map).ok());
  // A save that crashed after writing half of the new file's bytes to its temporary file.
  const auto new_bytes = *serializeMapFile(makeMap(4, 30, 11));
  const fs::path stale = dir / "m.lvimap.tmp-99999-12345";
  writeBytes(stale, std::vector<std::uint8_t>(new_bytes.begin(), new_bytes.begin() + new_bytes.size() / 2));
  auto r = readMapFile(dir / "m.lvimap");
  ASSERT_TRUE(r.ok()) << r.status().message();
  expectSameMap(old_map, *r);
  EXPECT_FALSE(readMapFile(stale).ok()) << "a half-written temporary file must not load";
  // The next save still works.
  const MapFileContents next = makeMap(2, 5, 12);
  ASSERT_TRUE(writeMapFile(dir / "m.lvimap", next).ok());
  expectSameMap(next, *readMapFile(dir / "m.lvimap"));
}

TEST(MapFileCrash, WriteFailingMidwayLeavesThePreviousFile) {
  Scratch dir;
  const MapFileContents old_map = makeMap(3, 20, 13);
  ASSERT_TRUE(writeMapFile(dir / "m.lvimap", old_map).ok());
  const auto before = readBytes(dir / "m.lvimap");
  const MapFileContents new_map = makeMap(6, 40, 14);
  const std::size_t new_size = serializeMapFile(new_map)->size();
  for (std::size_t cut : {std::size_t{1}, std::size_t{31}, new_size / 3, new_size - 1}) {
    MapWriteOptions opt;
    opt.fail_after_bytes = cut;
    Status s = writeMapFile(dir / "m.lvimap", new_map, opt);
    EXPECT_EQ(s.code(), StatusCode::kIoError) << cut;
    EXPECT_EQ(readBytes(dir / "m.lvimap"), before) << "old file changed by a failed save at " << cut;
    EXPECT_EQ(dir.entries().size(), 1u) << "temporary file left after a failed save";
  }
  auto r = readMapFile(dir / "m.lvimap");
  ASSERT_TRUE(r.ok());
  expectSameMap(old_map, *r);
}

TEST(MapFileCrash, UnwritableTargetsFailCleanly) {
  Scratch dir;
  std::ofstream(dir / "plain_file") << "x";
  // The parent "folder" is a regular file: the temporary file cannot be created.
  Status s = writeMapFile(dir / "plain_file" / "m.lvimap", makeMap(1, 1, 15));
  EXPECT_EQ(s.code(), StatusCode::kIoError);
  EXPECT_NE(s.message().find("plain_file"), std::string::npos) << s.message();
  // A missing folder.
  EXPECT_EQ(writeMapFile(dir / "no" / "such" / "m.lvimap", makeMap(1, 1, 15)).code(), StatusCode::kIoError);
  // The target is a non-empty folder: the rename fails after the temporary file is complete; the
  // folder and its content are untouched and the temporary file is removed.
  fs::create_directories(dir / "m.lvimap");
  std::ofstream(dir / "m.lvimap" / "keep") << "keep";
  s = writeMapFile(dir / "m.lvimap", makeMap(1, 1, 15));
  EXPECT_EQ(s.code(), StatusCode::kIoError) << s.message();
  EXPECT_TRUE(fs::is_regular_file(dir / "m.lvimap" / "keep"));
  EXPECT_EQ(dir.entries().size(), 2u) << "temporary file left after a failed rename";
}

}  // namespace
}  // namespace lvi::io

namespace lvi::io {
namespace {
// The seed files under tests/fuzz/corpus/map_file were written by a separate Python
// implementation of docs/data_formats.md (zlib's crc32): the C++ reader must accept them.
TEST(MapFile, ReadsFilesWrittenFromTheSpecification) {
  const std::filesystem::path dir = std::filesystem::path(LVI_FUZZ_CORPUS_DIR) / "map_file";
  auto r = readMapFile(dir / "two_keyframes.lvimap");
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->keyframes.size(), 2u);
  EXPECT_EQ(r->keyframes[0].id, 7u);
  EXPECT_EQ(r->keyframes[0].stamp, 1.5);
  EXPECT_EQ(r->keyframes[0].T_world_imu.translation(), Eigen::Vector3d(1, 2, 3));
  ASSERT_EQ(r->keyframes[0].points_imu.size(), 2u);
  EXPECT_EQ(r->keyframes[0].points_imu[1], Eigen::Vector3f(4, 5, 6));
  EXPECT_NEAR(r->keyframes[1].T_world_imu.so3().quaternion().z(), 0.6, 1e-15);
  EXPECT_EQ(r->loop_detector_name, "scan_context");
  EXPECT_EQ(r->loop_database, (std::vector<std::uint8_t>{1, 2, 3}));
  EXPECT_EQ(r->metadata, "voxel: 0.5\n");
  // And the C++ writer produces the same bytes.
  const auto again = serializeMapFile(*r);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, readBytes(dir / "two_keyframes.lvimap"));
  auto e = readMapFile(dir / "empty.lvimap");
  ASSERT_TRUE(e.ok()) << e.status().message();
  EXPECT_TRUE(e->keyframes.empty());
}
}  // namespace
}  // namespace lvi::io
