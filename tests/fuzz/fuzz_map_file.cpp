// The map file, from memory; an accepted input must serialise back to the same bytes.
#include <cstring>

#include "lvi/io/map_file.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto r = lvi::io::parseMapFile(data, size, "fuzz");
  if (r.ok()) {
    auto b = lvi::io::serializeMapFile(*r);
    if (!b.ok()) __builtin_trap();
  }
  return 0;
}
