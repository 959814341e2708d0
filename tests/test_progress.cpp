// The status line: `\r` lines only on a terminal, plain lines to a pipe, nothing with
// --quiet; percent and time left when the run has an end, for both clocks.
#include <gtest/gtest.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <regex>
#include <string>

#include "cli_runner.hpp"

namespace {

// About 4e6 frames (~0.5-2 s in a release build). The first line's delay is set to 0
// (HYBRIDSIM_PROGRESS_FIRST_MS) so that a test does not depend on the machine's speed.
const std::string kLongRun = "run --clock virtual --no-lcm --integrator exact --frame 1ms --duration 4000s";
const char* kFirstNow = "HYBRIDSIM_PROGRESS_FIRST_MS=0 ";

// run_cli with environment settings (shell text "NAME=value ") before the command.
CliResult run_cli_env(const std::string& env, const std::string& args) {
  char tmpl[] = "/tmp/hybridsim-progress-XXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string cmd = "LCM_DEFAULT_URL=memq:// " + env + std::string(HYBRIDSIM_CLI) + " " + args + " >" +
                          dir + "/out 2>" + dir + "/err";
  CliResult r;
  const int st = std::system(cmd.c_str());
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  r.out = slurp(dir + "/out");
  r.err = slurp(dir + "/err");
  std::remove((dir + "/out").c_str());
  std::remove((dir + "/err").c_str());
  rmdir(dir.c_str());
  return r;
}

struct PtyResult {
  int code = -1;
  std::string out;  // what the terminal showed: stdout and stderr together
};

// Runs `hybridsim ARGS` on a pseudo-terminal (its stdin, stdout and stderr) and reads what it shows.
PtyResult run_on_pty(const std::string& env, const std::string& args) {
  PtyResult r;
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  if (pid < 0) return r;
  if (pid == 0) {
    const std::string cmd = "LCM_DEFAULT_URL=memq:// " + env + std::string(HYBRIDSIM_CLI) + " " + args;
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  char buf[4096];
  for (;;) {
    pollfd p{master, POLLIN, 0};
    if (poll(&p, 1, 60000) <= 0) break;  // a minute without output: give up, the test fails
    const ssize_t n = read(master, buf, sizeof buf);
    if (n <= 0) break;  // EIO once the child's side is closed
    r.out.append(buf, static_cast<std::size_t>(n));
  }
  close(master);
  int st = 0;
  waitpid(pid, &st, 0);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  return r;
}

// Every status line's figures against the run's own: frame k of N is 100 k / N percent; a
// real-time run has (N - k) T left.
void expect_consistent(const std::string& text, long long total, double frame_s, bool realtime) {
  const std::regex line(
      std::string("  ") + (realtime ? "real time" : "virtual run") +
      R"(: frame (\d+) of (\d+) \(([0-9.]+)%\), (?:([0-9.]+) (s|min|h) left|estimating the time left))");
  int seen = 0;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), line); it != std::sregex_iterator(); ++it) {
    const long long k = std::stoll((*it)[1]);
    EXPECT_EQ(std::stoll((*it)[2]), total);
    EXPECT_GE(k, 1);
    EXPECT_LE(k, total);
    EXPECT_NEAR(std::stod((*it)[3]), 100.0 * static_cast<double>(k) / static_cast<double>(total), 0.051);
    // A virtual run estimates its time left only after 0.2 s; how many lines come before
    // that depends on the machine's speed.
    if (realtime) {
      ASSERT_EQ((*it)[5], "s");
      EXPECT_NEAR(std::stod((*it)[4]), static_cast<double>(total - k) * frame_s, 0.51);
    }
    ++seen;
  }
  EXPECT_GE(seen, 1) << text;
}

TEST(Progress, ALongVirtualRunOnATerminalRewritesOneLine) {
  const PtyResult r = run_on_pty(kFirstNow, kLongRun);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\r  virtual run: frame "), std::string::npos) << r.out;
  expect_consistent(r.out, 4000000, 1e-3, false);
  // The line is cleared before the summary, which starts at the left margin.
  EXPECT_NE(r.out.find("\rhybridsim: loop builtin"), std::string::npos) << r.out;
  // No status line ends in a newline on a terminal.
  EXPECT_EQ(std::regex_search(r.out, std::regex(R"(left\r?\n)")), false) << r.out;
}

TEST(Progress, APipeGetsPlainLinesAndNoCarriageReturn) {
  const CliResult r = run_cli_env(std::string(kFirstNow) + "HYBRIDSIM_PROGRESS_EVERY_MS=200 ", kLongRun);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find('\r'), std::string::npos) << r.err;
  EXPECT_EQ(r.out.find('\r'), std::string::npos);
  EXPECT_EQ(r.out.find("virtual run: frame"), std::string::npos) << "the status line goes to stderr";
  for (const std::string& l : lines_of(r.err))
    EXPECT_TRUE(std::regex_match(l, std::regex(R"(  virtual run: frame \d+ of 4000000 \(.*\), .* left)")))
        << l;
  expect_consistent(r.err, 4000000, 1e-3, false);
}

TEST(Progress, APipeGetsNothingBeforeTheFirstFewSeconds) {
  // The default delay to a pipe is 5 s: a 2 s run leaves no status line (a terminal has its
  // first after 1 s). Real time, so that it lasts 2 s in every build: the virtual kLongRun
  // took 7 s under TSan and printed one. A sanitizer build may add its mlock warning.
  const CliResult r = run_cli("run --clock realtime --no-lcm --frame 10ms --duration 2s");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find(": frame "), std::string::npos) << r.err;
  for (const std::string& l : lines_of(r.err)) EXPECT_EQ(l.rfind("hybridsim: warning: ", 0), 0u) << l;
}

TEST(Progress, QuietPrintsNoStatusLine) {
  const PtyResult t = run_on_pty(kFirstNow, kLongRun + " --quiet");
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_EQ(t.out, "");
  const CliResult p = run_cli_env(kFirstNow, kLongRun + " --quiet");
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_EQ(p.err, "");
  EXPECT_EQ(p.out, "");
}

// RealtimeCli: ctest runs the real-time suites alone (tests/CMakeLists.txt).
TEST(RealtimeCli, StatusLineReportsFramesTimeLeftOverrunsAndSlips) {
  const std::string run = "run --clock realtime --no-lcm --frame 2ms --duration 1.5s";
  const CliResult p = run_cli_env(std::string(kFirstNow) + "HYBRIDSIM_PROGRESS_EVERY_MS=300 ", run);
  ASSERT_EQ(p.code, 0) << p.err;
  EXPECT_EQ(p.err.find('\r'), std::string::npos) << p.err;
  expect_consistent(p.err, 750, 2e-3, true);
  EXPECT_TRUE(std::regex_search(p.err, std::regex(R"(left, \d+ overruns, \d+ slips\n)"))) << p.err;
  const PtyResult t = run_on_pty(kFirstNow, run);
  ASSERT_EQ(t.code, 0) << t.out;
  EXPECT_NE(t.out.find("\r  real time: frame "), std::string::npos) << t.out;
  expect_consistent(t.out, 750, 2e-3, true);
}

}  // namespace
