// LCM over udpm:// — only ever inside a private network namespace (loopback only, see
// test_lcm_helpers.hpp and /work/shared/tools/netns-run); skipped where one cannot be made.
// A stock lcm-logger records real-time runs at 1 kHz and 10 kHz, no frame lost, and
// `hybridsim analyze` on its log reproduces each run's own measurement.
#include <cstdio>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <thread>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim_lcm_paths.hpp"
#include "hybridsim/telemetry/lcm_log.hpp"
#include "test_lcm_helpers.hpp"

namespace {

// Never the host's default group: a test-only group and port, and only in the namespace.
const std::string kUdpmUrl = "udpm://239.255.76.70:7670?ttl=0";

struct LoggedRun {
  lcmtest::NetnsResult ns;
  std::string log, json, err;
  int code = -1;
};

/// In a fresh namespace: lcm-logger on kUdpmUrl, then `hybridsim ARGS --lcm-url kUdpmUrl`, then
/// the logger stopped.
LoggedRun logged_run(const std::string& args) {
  LoggedRun r;
  const std::string dir = lcmtest::temp_dir();
  r.log = dir + "/run.lcmlog";
  r.json = dir + "/summary.json";
  const std::string err = dir + "/err";
  r.ns = lcmtest::run_in_netns([&] {
    const pid_t logger = lcmtest::spawn({HYBRIDSIM_LCM_LOGGER, "-q", "-f", "--lcm-url=" + kUdpmUrl, r.log});
    if (logger < 0) return 3;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // subscribed before the run starts
    const auto c = run_cli(args + " --lcm-url '" + kUdpmUrl + "' --json " + r.json + " -q");
    std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the last messages reach the logger
    lcmtest::stop(logger);
    std::ofstream(err) << c.err;
    return c.code;
  });
  r.code = r.ns.code;
  r.err = slurp(err);
  return r;
}

void expect_complete_and_reproduced(const LoggedRun& r, std::int64_t frames) {
  ASSERT_EQ(r.code, 0) << r.err;
  const auto live = nlohmann::json::parse(slurp(r.json));
  EXPECT_EQ(live["lcm"]["frames_dropped"], 0) << live["lcm"].dump();
  EXPECT_EQ(live["lcm"]["publish_errors"], 0) << live["lcm"].dump();
  const auto log = hybridsim::read_lcm_log(r.log);
  EXPECT_TRUE(log.problems.empty()) << log.problems.front().what;
  EXPECT_EQ(log.missing, 0) << "sequence gaps: " << log.gaps.size();
  EXPECT_EQ(static_cast<std::int64_t>(log.frames.size()), frames);
  ASSERT_TRUE(log.last_run.has_value());
  EXPECT_EQ(log.last_run->status, "end");
  const auto a = hybridsim::analyze_lcm_log(log);
  EXPECT_TRUE(a.measured_whole);
  // The recording reproduces the live analysis, whatever it was: on a loaded machine a
  // real-time run's slips can leave no clean mode to fit (measured.ok false), and then the
  // log must say the same.
  const bool ok = live["measured"]["ok"].get<bool>();
  ASSERT_EQ(a.json["measured"]["ok"].get<bool>(), ok) << live["measured"].dump();
  // A fit whose dominant mode came out real (slips on a loaded machine) has no freq_ratio:
  // null live, null in the log.
  if (ok)
    for (const char* k : {"zeta_hat", "freq_ratio"}) {
      if (live["measured"][k].is_null()) {
        EXPECT_TRUE(a.json["measured"][k].is_null()) << k;
        continue;
      }
      EXPECT_LE(std::abs(a.json["measured"][k].get<double>() - live["measured"][k].get<double>()), 1e-9) << k;
    }
  EXPECT_TRUE(a.json["timing_matches_live"].get<bool>());
}

bool sanitized() {
#if defined(__SANITIZE_ADDRESS__)
  return true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return true;
#endif
#endif
  return false;
}

/// A real-time run recorded by lcm-logger, run again once if the logger missed datagrams:
/// UDP multicast to a second process on a 2-core VM can drop one when the machine is busy
/// (seen right after a build), which says nothing of hybridsim. A second miss fails.
LoggedRun logged_run_retrying_a_lossy_recording(const std::string& args, std::int64_t frames) {
  LoggedRun r = logged_run(args);
  if (!r.ns.permitted || r.code != 0) return r;
  const auto log = hybridsim::read_lcm_log(r.log);
  if (log.missing == 0 && static_cast<std::int64_t>(log.frames.size()) == frames) return r;
  std::fprintf(stderr, "lcm-logger missed %lld frames of %lld; running once more\n",
               static_cast<long long>(frames - static_cast<std::int64_t>(log.frames.size())),
               static_cast<long long>(frames));
  return logged_run(args);
}

TEST(LcmUdpm, LcmLoggerRecordsA1kHzRealTimeRunCompletely) {
  if (!*HYBRIDSIM_LCM_LOGGER) GTEST_SKIP() << "lcm-logger not installed (liblcm-bin)";
  const auto r = logged_run_retrying_a_lossy_recording(
      "--clock realtime --frame 1ms --duration 2s --integrator exact --update", 2000);
  if (!r.ns.permitted) GTEST_SKIP() << r.ns.why;
  expect_complete_and_reproduced(r, 2000);
}

TEST(LcmUdpm, LcmLoggerRecordsA10kHzRealTimeRunCompletely) {
  if (!*HYBRIDSIM_LCM_LOGGER) GTEST_SKIP() << "lcm-logger not installed (liblcm-bin)";
  if (sanitized()) GTEST_SKIP() << "10 kHz real time is not meaningful under AddressSanitizer";
  // Auto batching: 10 frames per hybridsim.frame_batch_t, 1000 messages/s.
  const auto r = logged_run("--clock realtime --frame 100us --duration 1s --integrator exact --update");
  if (!r.ns.permitted) GTEST_SKIP() << r.ns.why;
  expect_complete_and_reproduced(r, 10000);
  const auto live = nlohmann::json::parse(slurp(r.json));
  EXPECT_EQ(live["lcm"]["batch"], 10);
}

TEST(LcmUdpm, AnUnreachableMulticastRouteIsAClearError) {
  // A namespace with loopback up but no multicast route: LCM prints its own advice, then
  // hybridsim says which URL failed and that --no-lcm runs without it.
  const std::string dir = lcmtest::temp_dir();
  const auto ns = lcmtest::run_in_netns([&] {
    if (std::system("ip route del 224.0.0.0/4 dev lo") != 0) return 3;
    const auto c = run_cli("--clock virtual --duration 0.1s --lcm-url '" + kUdpmUrl + "'");
    std::ofstream(dir + "/err") << c.err;
    const auto n = run_cli("--clock virtual --duration 0.1s --no-lcm");
    return c.code * 10 + n.code;
  });
  if (!ns.permitted) GTEST_SKIP() << ns.why;
  const std::string err = slurp(dir + "/err");
  EXPECT_EQ(ns.code, 20) << err;  // 2: bad --lcm-url; 0: --no-lcm runs on
  EXPECT_NE(err.find("hybridsim: error: --lcm-url"), std::string::npos) << err;
  EXPECT_NE(err.find("--no-lcm"), std::string::npos) << err;
}

TEST(LcmUdpm, DefaultTelemetryWithoutAMulticastRouteWarnsAndTheLoopRunsOn) {
  // The README's main command publishes on LCM's default URL; a machine that cannot open
  // it must still run the loop (only an explicit --lcm-url is fatal).
  const std::string dir = lcmtest::temp_dir();
  const auto ns = lcmtest::run_in_netns([&] {
    if (std::system("ip route del 224.0.0.0/4 dev lo") != 0) return 3;
    const std::string cmd = "env -u LCM_DEFAULT_URL " + std::string(HYBRIDSIM_CLI) +
                            " --clock realtime --frame 10ms --duration 0.2s -q 2>" + dir + "/err-default";
    const int st = std::system(cmd.c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : 100;
  });
  if (!ns.permitted) GTEST_SKIP() << ns.why;
  const std::string err = slurp(dir + "/err-default");
  EXPECT_EQ(ns.code, 0) << err;
  EXPECT_NE(err.find("running without LCM"), std::string::npos) << err;
}

}  // namespace
