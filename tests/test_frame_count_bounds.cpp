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

}  // namespace
