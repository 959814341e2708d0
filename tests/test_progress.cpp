// A long virtual run shows its progress on a terminal, and only there.
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "cli_runner.hpp"

namespace {

// About 4e6 frames (~0.5-2 s in a release build); the progress test sets the first line's
// delay to 0 (HYBRIDSIM_PROGRESS_FIRST_MS) so that it does not depend on the machine's speed.
const std::string kLongRun = "run --clock virtual --no-lcm --integrator exact --frame 1ms --duration 4000s";

TEST(Progress, ALongVirtualRunOnATerminalShowsFramesPercentAndTimeLeft) {
  // script(1) gives the run a pseudo-terminal; its output (with the \r lines) goes to a file.
  char tmpl[] = "/tmp/hybridsim-progress-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string typescript = dir + "/typescript";
  const std::string cmd = "LCM_DEFAULT_URL=memq:// HYBRIDSIM_PROGRESS_FIRST_MS=0 script -q -e -c '" +
                          std::string(HYBRIDSIM_CLI) + " " + kLongRun + " >/dev/null' " + typescript +
                          " >/dev/null 2>&1";
  const int st = std::system(cmd.c_str());
  const std::string out = slurp(typescript);
  std::remove(typescript.c_str());
  rmdir(dir.c_str());
  if (WIFEXITED(st) && WEXITSTATUS(st) == 127) GTEST_SKIP() << "script(1) is not available";
  ASSERT_TRUE(WIFEXITED(st) && WEXITSTATUS(st) == 0) << out;
  EXPECT_NE(out.find("\r  virtual run: frame "), std::string::npos) << out;
  EXPECT_NE(out.find(" of 4000000 ("), std::string::npos) << out;
  EXPECT_NE(out.find("%), "), std::string::npos) << out;
  EXPECT_NE(out.find(" s left"), std::string::npos) << out;
}

TEST(Progress, APipeGetsNoProgressLine) {
  const CliResult r = run_cli(kLongRun);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find('\r'), std::string::npos);
  EXPECT_EQ(r.out.find("virtual run: frame"), std::string::npos);
}

}  // namespace
