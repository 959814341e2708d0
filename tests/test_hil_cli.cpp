// `hybridsim plant` and `hybridsim digital`: bad input is refused before any waiting for
// the other side, with one line naming the flag (exit 2). No network: the default URL is
// memq:// here (cli_runner.hpp), and none of these runs gets as far as the hand-shake.
#include <gtest/gtest.h>

#include <chrono>

#include "cli_runner.hpp"

namespace {

void expect_refused(const std::string& args, const std::string& message) {
  SCOPED_TRACE(args);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_cli(args);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("hybridsim: error: " + message), std::string::npos) << r.err;
  EXPECT_LT(s, 5.0) << "refused only after waiting for a peer";
  EXPECT_EQ(r.err.find("--no-lcm"), std::string::npos) << "a split loop has no --no-lcm: " << r.err;
}

TEST(HilCli, BadFlagsAreRefusedBeforeTheHandshake) {
  expect_refused("plant --link-timeout 0s", "--link-timeout: must be > 0");
  expect_refused("plant --link-timeout 1parsec", "--link-timeout: unknown unit 'parsec'");
  expect_refused("plant --connect-timeout -1s", "--connect-timeout");
  expect_refused("plant --clock virtual --rt-priority 10", "--clock: --sample-at, --overrun");
  expect_refused("plant --clock virtual --dac-apply arrival",
                 "--dac-apply: arrival needs the real-time clock");
  expect_refused("plant --dac-apply sometimes", "");
  expect_refused("plant --sample-at wake", "--sample-at: the plant samples at the frame clock");
  expect_refused("plant --duration inf", "--duration: a plant runs a finite duration");
  expect_refused("plant --lcm 'udpm://300.1.2.3:7667'",
                 "--lcm: 'udpm://300.1.2.3:7667': '300.1.2.3' is not an IPv4 multicast address");
  expect_refused("plant --frame 1parsec", "--frame: unknown unit 'parsec'");
  expect_refused("digital --link-timeout 0s", "--link-timeout: must be > 0");
  expect_refused("digital --connect-timeout 0s", "--connect-timeout: must be > 0");
  expect_refused("digital --lcm 'bogus://x'", "--lcm: 'bogus://x': unknown LCM provider 'bogus'");
  expect_refused("digital --frame -1ms", "--frame");
  // Issue 26, item 12: a long prefix printed LCM's own text and waited for the connect timeout.
  const std::string long_prefix(300, 'P');
  for (const char* side : {"plant", "digital"}) {
    expect_refused(std::string(side) + " --channel " + long_prefix,
                   "--channel: the channel prefix is 300 characters, longer than 50");
    expect_refused(std::string(side) + " --channel 'A B'", "--channel: the channel prefix contains a space");
  }
}

TEST(HilCli, HelpListsBothSubcommands) {
  const auto r = run_cli("--help");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("\n  plant "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\n  digital "), std::string::npos) << r.out;
  const auto p = run_cli("help plant");
  EXPECT_NE(p.out.find("--dac-apply frame|arrival"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("--link-timeout DURATION"), std::string::npos) << p.out;
}

}  // namespace
