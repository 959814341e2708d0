// Durations and frequencies as users type them: the units the docs list, and a refusal
// naming the flag for anything else, a huge value included (it must not become inf).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/units.hpp"

namespace {

using namespace hybridsim;

std::string error_of(const std::string& text, int kind) {
  try {
    if (kind == 0) parse_duration(text, "--frame");
    if (kind == 1) parse_frequency(text, "--freq");
    if (kind == 2) parse_number(text, "--zeta");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Units, DurationsAndFrequenciesInEveryDocumentedUnit) {
  EXPECT_DOUBLE_EQ(parse_duration("1.6ms", "--frame"), 1.6e-3);
  EXPECT_DOUBLE_EQ(parse_duration(" 250 us ", "--frame"), 250e-6);
  EXPECT_DOUBLE_EQ(parse_duration("2\xC2\xB5s", "--frame"), 2e-6);
  EXPECT_DOUBLE_EQ(parse_duration("0.5", "--frame"), 0.5);
  EXPECT_DOUBLE_EQ(parse_duration("2min", "--duration"), 120.0);
  EXPECT_TRUE(std::isinf(parse_duration("inf", "--duration", true)));
  EXPECT_DOUBLE_EQ(parse_frequency("1kHz", "--freq"), 2 * M_PI * 1e3);
  EXPECT_DOUBLE_EQ(parse_frequency("6 rad/s", "--freq"), 6.0);
}

TEST(Units, AValueThatOverflowsInItsUnitIsRefusedNotInfinite) {
  // Found by fuzz_units: "1e308min" and "1e308kHz" came back as +inf from a finite text.
  EXPECT_EQ(error_of("1e308min", 0), "--frame: '1e308min' is too large (overflows a double in its unit)");
  EXPECT_EQ(error_of("1e308kHz", 1), "--freq: '1e308kHz' is too large (overflows a double in its unit)");
  EXPECT_EQ(error_of("inf", 0), "--frame: 'inf' is not finite");  // inf only where allowed
}

TEST(Units, AnOutOfRangeNumberSaysSoRatherThanNotANumber) {
  EXPECT_EQ(error_of("1e999s", 0),
            "--frame: '1e999s' is out of range (a number's magnitude must be within about 1e-308 to 1e308)");
  EXPECT_EQ(error_of("1e-999", 2),
            "--zeta: '1e-999' is out of range (a number's magnitude must be within about 1e-308 to 1e308)");
}

TEST(Units, EveryRefusalNamesTheFlag) {
  for (const std::string& bad : {"", "ms", "1.6 parsecs", "nan", "1Hz Hz", "--1"})
    for (int kind = 0; kind < 3; ++kind) {
      const std::string msg = error_of(bad, kind);
      ASSERT_FALSE(msg.empty()) << bad;
      EXPECT_EQ(msg.rfind(kind == 0 ? "--frame: " : kind == 1 ? "--freq: " : "--zeta: ", 0), 0u) << msg;
    }
}

}  // namespace
