// The map file: keyframes (pose + points in the IMU frame), the loop detector's database and free
// metadata, in one versioned little-endian binary file with a CRC-32 over every section.
// Saving is atomic: the bytes go to a temporary file in the same folder, which is fsync'ed and
// then renamed over the target, so a crash or a failed write leaves the previous file as it was.
// Format: docs/data_formats.md, "Map file (.lvimap)".
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lvi/core/expected.hpp"
#include "lvi/core/se3.hpp"
#include "lvi/core/status.hpp"

namespace lvi::io {

struct MapKeyframe {
  std::uint64_t id = 0;
  double stamp = 0;                           // [s]
  SE3d T_world_imu;                           // keyframe pose
  std::vector<Eigen::Vector3f> points_imu;    // [m] points in the keyframe's IMU frame
};

struct MapFileContents {
  std::vector<MapKeyframe> keyframes;
  std::string loop_detector_name;             // which LoopDetector wrote loop_database
  std::vector<std::uint8_t> loop_database;    // opaque bytes of the loop detector
  std::string metadata;                       // free text (e.g. YAML of the configuration)
};

// Version written by writeMapFile; readMapFile reads exactly this version (an older or newer
// file is an Unsupported error naming both versions).
constexpr std::uint32_t kMapFileVersion = 1;

// Limits against hostile or corrupted lengths; a file beyond them is rejected before anything is
// allocated. Every length is also checked against the bytes actually left in the file.
struct MapFileLimits {
  std::uint64_t max_file_bytes = 16ull << 30;       // 16 GiB
  std::uint64_t max_keyframes = 10'000'000;
  std::uint64_t max_points_per_keyframe = 50'000'000;
  std::uint64_t max_string_bytes = 256ull << 20;    // name and metadata, 256 MiB each
  Status validate() const;
};

struct MapWriteOptions {
  bool fsync = true;  // fsync the temporary file and the folder (off only in tests, for speed)
  // Testing aid for crash safety: when > 0, the write fails (IoError) after this many bytes of
  // the temporary file have been written, as a full disk would; the temporary file is removed
  // and the target is untouched. 0: off.
  std::size_t fail_after_bytes = 0;
};

// Writes atomically (temporary "<name>.tmp-<pid>-<nonce>" in the target's folder, fsync, rename,
// fsync of the folder). Errors: InvalidArgument for non-finite poses, stamps or points (nothing is
// written), IoError naming the path and errno text when the folder cannot be written. On any
// error the previous file at `path` (if any) is untouched and no temporary file is left.
Status writeMapFile(const std::filesystem::path& path, const MapFileContents& contents);
Status writeMapFile(const std::filesystem::path& path, const MapFileContents& contents,
                    const MapWriteOptions& options);

// Reads and verifies a map file: magic, version, declared size against the real size
// (truncation: DataLoss), the CRC-32 of the header, of every section and of the whole file
// (corruption: DataLoss naming the section), every length against the limits and the bytes left,
// finite values and unit quaternions (ParseError). Never aborts on any input.
Expected<MapFileContents> readMapFile(const std::filesystem::path& path);
Expected<MapFileContents> readMapFile(const std::filesystem::path& path,
                                      const MapFileLimits& limits);
// The same checks on bytes in memory (`name` goes into error messages); used by the fuzzer.
Expected<MapFileContents> parseMapFile(const std::uint8_t* data, std::size_t size,
                                       const std::string& name = "<memory>",
                                       const MapFileLimits& limits = {});
// The bytes writeMapFile would write (InvalidArgument for non-finite values).
Expected<std::vector<std::uint8_t>> serializeMapFile(const MapFileContents& contents);

// CRC-32 (IEEE 802.3, reflected polynomial 0xEDB88320, init and final xor 0xFFFFFFFF), as zlib's
// crc32(); `crc` chains calls: crc32(b, n2, crc32(a, n1)) == crc32(a ++ b).
std::uint32_t crc32(const std::uint8_t* data, std::size_t size, std::uint32_t crc = 0);

}  // namespace lvi::io
