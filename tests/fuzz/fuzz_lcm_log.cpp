// libFuzzer target: the LCM log reader and the analysis `hybridsim analyze` runs on what
// it read. Damage is reported in problems; nothing may throw but InputError, and memory
// stays bounded by the input (-rss_limit_mb catches a length field believed blindly).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto log =
        hybridsim::parse_lcm_log(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.lcmlog");
    (void)hybridsim::analyze_lcm_log(log);
  } catch (const hybridsim::InputError&) {
  }
  return 0;
}
