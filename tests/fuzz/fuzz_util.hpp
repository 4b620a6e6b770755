// Shared helpers of the libFuzzer targets: most readers take a path, so the input is written to a
// scratch file (in /dev/shm when there is one) that is reused by every run of the process.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

namespace lvi::fuzz {

inline std::filesystem::path scratchDir() {
  std::error_code ec;
  const std::filesystem::path base =
      std::filesystem::is_directory("/dev/shm", ec) ? std::filesystem::path("/dev/shm")
                                                    : std::filesystem::temp_directory_path();
  const std::filesystem::path dir = base / ("lvi_fuzz_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir, ec);
  return dir;
}

// Writes the input to `<scratch>/<name>` and returns that path (subfolders are created).
inline std::filesystem::path writeInput(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path p = scratchDir() / name;
  std::error_code ec;
  std::filesystem::create_directories(p.parent_path(), ec);
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p;
}

}  // namespace lvi::fuzz
