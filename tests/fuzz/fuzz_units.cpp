// libFuzzer target: the units parser. The first byte picks the parser (duration, duration
// with "inf", frequency, plain number), the rest is the text. A parsed value must be what
// the docs promise (finite unless "inf" was allowed, durations not NaN); a refusal must be
// an InputError naming the flag.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const std::string flag = "--fuzz";
  try {
    double v = 0;
    switch (data[0] % 4) {
      case 0:
        v = hybridsim::parse_duration(text, flag);
        break;
      case 1:
        v = hybridsim::parse_duration(text, flag, true);
        break;
      case 2:
        v = hybridsim::parse_frequency(text, flag);
        break;
      default:
        v = hybridsim::parse_number(text, flag);
        break;
    }
    if (std::isnan(v) || (std::isinf(v) && data[0] % 4 != 1)) std::abort();
  } catch (const hybridsim::InputError& e) {
    if (std::string(e.what()).rfind(flag, 0) != 0) std::abort();  // the message names the flag
  }
  return 0;
}
