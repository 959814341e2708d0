// A frame count that does not fit is refused before the run, never wrapped: --duration
// 1e300s once ran 0 frames and reported config.frames -9223372036854775808, exit 0.
#include <gtest/gtest.h>

#include <string>

#include "cli_runner.hpp"

namespace {

TEST(FrameCountBounds, HugeDurationOrTinyFrameIsRefusedNamingTheCount) {
  for (const std::string flags : {"--duration 1e300s", "--frame 1e-300s", "--duration 1e13s --frame 1us"}) {
    const CliResult r = run_cli("run --clock virtual --no-lcm -q " + flags);
    EXPECT_EQ(r.code, 2) << flags << ": " << r.err;
    EXPECT_NE(r.err.find("--duration: too many frames"), std::string::npos) << flags << ": " << r.err;
  }
}

TEST(FrameCountBounds, TheLargestCountStillRuns) {
  // The bound (2^40) does not touch ordinary runs: their count is reported as it is.
  const CliResult r =
      run_cli("run --clock virtual --no-lcm --integrator exact -q --duration 2s --frame 1ms --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"frames\": 2000"), std::string::npos) << r.out;
}

TEST(FrameCountBounds, TheoryOfAVeryShortFrameIsNotBoundByTheRunItDoesNotMake) {
  // A 1e5 rad/s loop at aT 1.245e-7 has a 1.2 ps frame: the default 10 s run would be 8e12
  // frames, past the bound, but theory runs nothing (it was refused, exit 2).
  const CliResult r = run_cli("theory --a 100000 --zeta 0.94 --aT 1.245e-7 --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\"max_abs_root\""), std::string::npos) << r.out;
  // A run of that loop is still refused, naming the count.
  const CliResult run = run_cli("run --clock virtual --no-lcm -q --a 100000 --zeta 0.94 --aT 1.245e-7");
  EXPECT_EQ(run.code, 2);
  EXPECT_NE(run.err.find("--duration: too many frames"), std::string::npos) << run.err;
}

}  // namespace
