// The clock's text at the edges (summary JSON, run_t, --clock) maps to the enum and back.
#include <gtest/gtest.h>

#include "hybridsim/emulator/clock.hpp"

using namespace hybridsim;

TEST(Clock, NamesRoundTrip) {
  for (Clock c : {Clock::Virtual, Clock::Realtime}) EXPECT_EQ(parse_clock(clock_name(c)), c) << clock_name(c);
  EXPECT_STREQ(clock_name(Clock::Realtime), "realtime");
  EXPECT_STREQ(clock_name(Clock::Virtual), "virtual");
}

TEST(Clock, UnknownTextIsNoClock) {
  for (const char* s : {"", "Realtime", "real time", "1", "virtual "})
    EXPECT_FALSE(parse_clock(s).has_value()) << s;
}
