// The clock's text at the edges (summary JSON, run_t, --clock) maps to the enum and back.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "hybridsim/emulator/clock.hpp"
#include "hybridsim/realtime/clock_ns.hpp"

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

// A timeout past the end of int64 nanoseconds (~292 years) saturates to "never": cast, 1e10 s
// overflowed to a negative count and the timeout fired at once (issue 26, item 5).
TEST(ClockNs, TimeoutsSaturateToNever) {
  using rt::kNeverNs;
  EXPECT_EQ(rt::timeout_ns(0.5), 500000000);
  EXPECT_EQ(rt::timeout_ns(9.1e9), static_cast<std::int64_t>(9.1e18));
  for (double s : {9.2e9, 9.3e9, 1e10, 1e300, std::numeric_limits<double>::infinity(), std::nan("")})
    EXPECT_EQ(rt::timeout_ns(s), kNeverNs) << s;
  EXPECT_EQ(rt::timeout_ns(-1), 0);
  EXPECT_EQ(rt::timeout_ns(0), 0);
  const std::int64_t now = rt::mono_ns();
  EXPECT_EQ(rt::deadline_after(now, kNeverNs), kNeverNs);
  EXPECT_EQ(rt::deadline_after(now, rt::timeout_ns(1e10)), kNeverNs);
  EXPECT_EQ(rt::deadline_after(kNeverNs - 5, 10), kNeverNs);
  EXPECT_EQ(rt::deadline_after(now, 1000), now + 1000);
  EXPECT_GT(rt::deadline_after(now, rt::timeout_ns(9.1e9)), now);
}
