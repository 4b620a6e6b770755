// The examples' YAML run configuration (parseRunConfigYaml never throws: an escaping exception
// is a crash here).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "lvi_example/run_config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  auto r = lvi::example::parseRunConfigYaml(std::string_view(reinterpret_cast<const char*>(data), size));
  if (r.ok() && !r->validate().ok()) __builtin_trap();  // an accepted config is valid
  return 0;
}
