// The command line refuses input files it cannot read whole: exit 2, one line naming the
// file and why, at once (no hang on a FIFO, no gigabytes from /dev/zero).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "cli_runner.hpp"

namespace {

TEST(CliInputFiles, DevicesDirectoriesAndFifosExitTwoWithOneLineNamingTheFile) {
  char tmpl[] = "/tmp/hybridsim-cli-input-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string fifo = dir + "/pipe.lcmlog";
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  struct Case {
    std::string args, line;
  };
  const Case cases[] = {
      {"analyze /dev/zero", "hybridsim: error: /dev/zero: is a device, not a recording; give a regular file"},
      {"analyze " + dir, "hybridsim: error: " + dir + ": is a directory, not a recording"},
      {"analyze " + fifo,
       "hybridsim: error: " + fifo + ": is a FIFO (named pipe), not a recording; give a regular file"},
      {"--clock virtual --table /dev/zero",
       "hybridsim: error: /dev/zero: is a device, not a table file; give a regular file"},
      {"--clock virtual --table " + fifo,
       "hybridsim: error: " + fifo + ": is a FIFO (named pipe), not a table file; give a regular file"},
      {"--clock virtual --loop /dev/zero",
       "hybridsim: error: /dev/zero: is a device, not a loop file; give a regular file"},
  };
  for (const auto& c : cases) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = run_cli(c.args);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5)) << c.args;
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_EQ(r.err, c.line + "\n") << c.args;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
