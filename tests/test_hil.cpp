// Hardware in the loop (docs/hil.md): `hybridsim plant` and `hybridsim digital` as two
// processes over LCM udpm://, only ever inside a private network namespace (test_lcm_helpers.hpp);
// skipped where one cannot be made. The reference of every identity check is the
// in-process virtual run of the same loop (`run --clock virtual`), its CSV byte for byte.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <fstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "test_lcm_helpers.hpp"

namespace {

// Never the host's default group: a test-only group and port, and only in the namespace.
const std::string kUrl = "udpm://239.255.76.71:7671?ttl=0";
const std::string kBin = HYBRIDSIM_CLI;

/// Runs the shell script `script` inside a fresh namespace; ${B} is hybridsim, ${U} the
/// URL, ${D} a fresh directory (returned) for the script's files.
struct Scripted {
  lcmtest::NetnsResult ns;
  std::string dir;
  std::string file(const std::string& name) const { return slurp(dir + "/" + name); }
};
Scripted in_netns(const std::string& script) {
  Scripted s;
  s.dir = lcmtest::temp_dir();
  const std::string sh = s.dir + "/script.sh";
  std::ofstream(sh) << "B='" << kBin << "'\nU='" << kUrl << "'\nD='" << s.dir << "'\n" << script;
  s.ns = lcmtest::run_in_netns([&] {
    const int st = std::system(("sh " + sh).c_str());
    return WIFEXITED(st) ? WEXITSTATUS(st) : 99;
  });
  return s;
}

#define SKIP_WITHOUT_NETNS(s) \
  if (!(s).ns.permitted) GTEST_SKIP() << (s).ns.why

long long data_rows(const std::string& csv) { return static_cast<long long>(lines_of(csv).size()) - 1; }

/// Two processes, the plant lock-step (--clock virtual), against the in-process virtual run.
void expect_lockstep_identity(const std::string& loop, long long frames) {
  SCOPED_TRACE(loop);
  const auto s = in_netns(
      "$B digital " + loop + " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
      "$B plant " + loop + " --lcm $U --clock virtual --csv $D/plant.csv --json $D/plant.json -q 2>$D/plant.err\n"
      "echo $? > $D/plant.rc\n"
      "wait $DIG; echo $? > $D/dig.rc\n"
      "$B run " + loop + " --clock virtual --no-lcm --csv $D/virtual.csv -q\n");
  SKIP_WITHOUT_NETNS(s);
  ASSERT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  ASSERT_EQ(s.file("dig.rc"), "0\n") << s.file("dig.err");
  const std::string plant = s.file("plant.csv"), virt = s.file("virtual.csv");
  EXPECT_EQ(data_rows(virt), frames);
  EXPECT_EQ(data_rows(plant), frames);
  // Every state, sample, word, table input, function value and DAC value of every frame.
  EXPECT_TRUE(plant == virt) << "the two-process CSV differs from the virtual run's";
  const auto j = nlohmann::json::parse(s.file("plant.json"));
  EXPECT_EQ(j["link"]["dac_received"], frames);
  EXPECT_EQ(j["link"]["dac_missing"], 0);
  EXPECT_EQ(j["link"]["adc_lost"], 0);
}

TEST(HilIdentity, LockStepTwoProcessRunEqualsTheVirtualRunBitForBit) {
  expect_lockstep_identity("--frame 10ms --duration 2s", 200);
  // Rate updating of each kind, quantization and ADC noise (the plant's converter, the
  // digital side's previous word), a DAC delay shorter than the frame.
  expect_lockstep_identity("--frame 5ms --duration 1s --update --derivative digital --adc-bits 12 --noise 1e-3",
                           200);
  expect_lockstep_identity("--freq 2Hz --zeta 0.5 --frame 4ms --duration 1s --update --dac-delay 2ms", 250);
  expect_lockstep_identity("--frame 16ms --duration 3s --update --derivative filtered --tf 2ms --dac-bits 10", 187);
  expect_lockstep_identity("--loop " + std::string(HYBRIDSIM_TEST_DATA) +
                               "/../../docs/examples/soft-spring.json --frame 20ms --duration 2s",
                           100);
}

TEST(HilIdentity, RealTimeRunWithoutOverrunsEqualsTheVirtualRun) {
  // A long frame, so that the link's delay (tens of microseconds) stays far from the
  // deadline even on a loaded machine; the identity holds only for a run without overruns.
  const std::string loop = "--frame 20ms --duration 1s --update";
  const auto s = in_netns(
      "$B digital " + loop + " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
      "$B plant " + loop + " --lcm $U --csv $D/plant.csv --json $D/plant.json -q 2>$D/plant.err\n"
      "echo $? > $D/plant.rc\n"
      "wait $DIG\n"
      "$B run " + loop + " --clock virtual --no-lcm --csv $D/virtual.csv -q\n");
  SKIP_WITHOUT_NETNS(s);
  ASSERT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  const auto j = nlohmann::json::parse(s.file("plant.json"));
  EXPECT_EQ(data_rows(s.file("plant.csv")), 50);
  if (j["timing"]["overruns"] != 0 || j["timing"]["dac_holds"] != 0)
    GTEST_SKIP() << "the machine was too loaded for a run without overruns: " << j["timing"]["overruns"];
  EXPECT_TRUE(s.file("plant.csv") == s.file("virtual.csv"));
  EXPECT_EQ(j["link"]["dac_received"], 50);
  EXPECT_GT(j["link"]["sample_to_dac_us"]["p50"].get<double>(), 0.0);
}

TEST(HilHandshake, DifferentLoopsAreRefusedByBothSides) {
  const auto s = in_netns(
      "$B digital --frame 5ms --duration 1s --lcm $U --connect-timeout 5s -q 2>$D/dig.err & DIG=$!\n"
      "$B plant --frame 4ms --duration 1s --lcm $U --connect-timeout 5s -q 2>$D/plant.err\n"
      "echo $? > $D/plant.rc\n"
      "wait $DIG; echo $? > $D/dig.rc\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("plant.rc"), "2\n");
  EXPECT_EQ(s.file("dig.rc"), "2\n");
  EXPECT_NE(s.file("plant.err").find("loop digest mismatch: this plant runs loop 'builtin'"), std::string::npos)
      << s.file("plant.err");
  EXPECT_NE(s.file("dig.err").find("loop digest mismatch: this digital computer runs loop 'builtin'"),
            std::string::npos)
      << s.file("dig.err");
}

TEST(HilHandshake, NoPeerIsAClearErrorAndTheWaitDoesNotSpin) {
  const auto s = in_netns(
      "$B digital --frame 5ms --duration 1s --lcm $U --connect-timeout 1s -q 2>$D/dig.err; echo $? > $D/dig.rc\n"
      "$B plant --frame 5ms --duration 1s --lcm $U --connect-timeout 1s -q 2>$D/plant.err; echo $? > "
      "$D/plant.rc\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("dig.rc"), "1\n");
  EXPECT_NE(s.file("dig.err").find("no plant said hello on HYBRIDSIM_HIL within 1 s (--connect-timeout)"),
            std::string::npos)
      << s.file("dig.err");
  EXPECT_EQ(s.file("plant.rc"), "1\n");
  EXPECT_NE(s.file("plant.err").find("no digital computer answered on HYBRIDSIM_HIL within 1 s"), std::string::npos)
      << s.file("plant.err");
  // The two waits (about 2 s of wall time) blocked in poll: well under 10% of a CPU.
  rusage ru{};
  getrusage(RUSAGE_CHILDREN, &ru);
  const double cpu = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
  EXPECT_LT(cpu, 0.2) << "CPU seconds of the test's children so far";
}

TEST(HilFaults, DigitalComputerKilledMidRunIsReportedWithEveryFrameWritten) {
  for (const char* clock : {"realtime", "virtual"}) {
    SCOPED_TRACE(clock);
    // The lock-step plant runs as fast as the digital side answers: a long run, so that
    // the kill at 1 s falls inside it.
    const bool rt = std::string(clock) == "realtime";
    const std::string loop = rt ? "--frame 10ms --duration 4s" : "--frame 10ms --duration 2000s";
    const auto s = in_netns(
        "$B digital " + loop + " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
        "$B plant " + loop + " --lcm $U --clock " + clock +
        " --link-timeout 0.5s --csv $D/plant.csv --json $D/plant.json -q 2>$D/plant.err & PLANT=$!\n"
        "sleep 1; kill -9 $DIG\n"
        "wait $PLANT; echo $? > $D/plant.rc\n");
    SKIP_WITHOUT_NETNS(s);
    EXPECT_EQ(s.file("plant.rc"), "1\n") << s.file("plant.err");
    const std::string err = s.file("plant.err");
    const auto at = err.find("digital computer lost at frame ");
    ASSERT_NE(at, std::string::npos) << err;
    const long long n = std::stoll(err.substr(at + 31));
    const auto j = nlohmann::json::parse(s.file("plant.json"));
    EXPECT_TRUE(j["link"]["digital_lost"].get<bool>());
    EXPECT_EQ(j["link"]["lost_at_frame"], n);
    const long long written = data_rows(s.file("plant.csv"));
    EXPECT_EQ(written, j["run"]["frames"].get<long long>());
    EXPECT_GE(written, n);
    EXPECT_LT(n, rt ? 400 : 200000);  // before the end of the run
    EXPECT_GT(n, 0);
    if (rt) {
      EXPECT_GT(n, 50);  // about 100 frames ran before the kill at 1 s
      // The frames between the loss and the timeout ran on with the DAC held.
      EXPECT_LE(written, n + 80);
    }
  }
}

TEST(HilFaults, PlantKilledMidRunEndsTheDigitalSide) {
  const auto s = in_netns(
      "$B digital --frame 10ms --duration 10s --lcm $U --link-timeout 1s 2>$D/dig.err >$D/dig.out & DIG=$!\n"
      "$B plant --frame 10ms --duration 10s --lcm $U -q 2>/dev/null & PLANT=$!\n"
      "sleep 1.5; kill -9 $PLANT; T0=$(date +%s%N)\n"
      "wait $DIG; echo $? > $D/dig.rc; echo $(( ($(date +%s%N) - T0) / 1000000 )) > $D/ms\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("dig.rc"), "1\n");
  EXPECT_NE(s.file("dig.err").find("plant lost after frame "), std::string::npos) << s.file("dig.err");
  EXPECT_NE(s.file("dig.err").find("no message for 1 s (--link-timeout)"), std::string::npos);
  const long long ms = std::stoll(s.file("ms"));
  EXPECT_GE(ms, 900);
  EXPECT_LT(ms, 3000);
}

TEST(HilFaults, SigtermEndsTheDigitalSideCleanly) {
  const auto s = in_netns(
      "$B digital --frame 10ms --duration 1s --lcm $U >$D/dig.out 2>$D/dig.err & DIG=$!\n"
      "sleep 0.5; kill -TERM $DIG; wait $DIG; echo $? > $D/dig.rc\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("dig.rc"), "0\n") << s.file("dig.err");
  EXPECT_NE(s.file("dig.out").find("ended: stopped by a signal"), std::string::npos) << s.file("dig.out");
}

TEST(HilFaults, LostMessagesAreCountedAsSlipsAndOverruns) {
  // netem on the namespace's loopback: 10% of the datagrams of both directions lost.
  const auto s = in_netns(
      "tc qdisc add dev lo root netem loss 10% 2>$D/tc.err || { echo skip > $D/skip; exit 0; }\n"
      "$B digital --frame 10ms --duration 3s --lcm $U > $D/dig.out 2>$D/dig.err & DIG=$!\n"
      "$B plant --frame 10ms --duration 3s --lcm $U --connect-timeout 10s --csv $D/plant.csv --json $D/plant.json "
      "-q 2>$D/plant.err\n"
      "echo $? > $D/plant.rc; wait $DIG; echo $? > $D/dig.rc\n");
  SKIP_WITHOUT_NETNS(s);
  if (!s.file("skip").empty()) GTEST_SKIP() << "tc netem not permitted here: " << s.file("tc.err");
  ASSERT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  const auto j = nlohmann::json::parse(s.file("plant.json"));
  const auto& l = j["link"];
  const long long frames = 300, received = l["dac_received"], missing = l["dac_missing"];
  EXPECT_EQ(data_rows(s.file("plant.csv")), frames);
  EXPECT_EQ(l["adc_sent"], frames);
  EXPECT_EQ(received + missing, frames);  // a frame has its DAC message or is counted without one
  // About 19% of the round trips lose one of their two datagrams.
  EXPECT_GT(missing, 15);
  EXPECT_LT(missing, 120);
  EXPECT_GT(l["adc_lost"].get<long long>(), 5);
  EXPECT_LE(l["adc_lost"].get<long long>(), missing);
  // Every frame without its result is an overrun, the DAC held.
  EXPECT_GE(j["timing"]["overruns"].get<long long>(), missing);
  // The digital side's own count of lost ADC messages: what it never computed.
  const std::string out = s.file("dig.out");
  const auto at = out.find(" frames computed");
  ASSERT_NE(at, std::string::npos) << out;
  const auto start = out.rfind(": ", at) + 2;
  const long long computed = std::stoll(out.substr(start, at - start));
  EXPECT_LE(l["adc_lost"].get<long long>(), frames - computed);
  EXPECT_LE(received, computed);  // no DAC message without its computation
}

}  // namespace

namespace {

TEST(HilLinkTheory, ArrivalModeMeasuresTheTheoryAtTheMeasuredDelayNotTheNominal) {
  // --dac-apply arrival: each DAC value is applied when it arrives, microseconds to a few
  // milliseconds after the sample, instead of one 20 ms frame later: the loop's delay is
  // the link's, and so is its damping.
  const std::string loop = "--frame 20ms --duration 4s --update";
  const auto s = in_netns("$B digital " + loop + " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
                          "$B plant " + loop + " --lcm $U --dac-apply arrival --json $D/plant.json -q 2>$D/plant.err\n"
                          "echo $? > $D/plant.rc; wait $DIG\n");
  SKIP_WITHOUT_NETNS(s);
  ASSERT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  const auto j = nlohmann::json::parse(s.file("plant.json"));
  const auto& t = j["link"]["theory_at_measured_delay"];
  const double d = t["dac_delay_measured_s"];
  EXPECT_DOUBLE_EQ(d, j["link"]["sample_to_dac_us"]["mean"].get<double>() * 1e-6);
  EXPECT_DOUBLE_EQ(t["dac_delay_nominal_s"].get<double>(), 0.02);
  EXPECT_LT(d, 0.02);
  // The horizon that compensates the measured delay: T/2 + d (analog derivative).
  EXPECT_NEAR(t["compensating_horizon_s"].get<double>(), 0.01 + d, 1e-12);
  const double measured = j["measured"]["zeta_hat"], at_delay = t["zeta_hat"];
  const double nominal = j["theory"]["exact"]["zeta_hat"];
  EXPECT_LT(std::abs(measured - at_delay), 0.5 * std::abs(measured - nominal))
      << "measured " << measured << ", theory at the measured delay " << at_delay << ", nominal " << nominal;
}

TEST(HilLinkTheory, FrameModeReportsTheSampleToDacDelay) {
  const std::string loop = "--frame 10ms --duration 1s";
  const auto s = in_netns("$B digital " + loop + " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
                          "$B plant " + loop + " --lcm $U > $D/plant.out 2>$D/plant.err\n"
                          "echo $? > $D/plant.rc; wait $DIG\n");
  SKIP_WITHOUT_NETNS(s);
  ASSERT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  const std::string out = s.file("plant.out");
  EXPECT_NE(out.find("link: dac-apply frame: 100 ADC messages sent"), std::string::npos) << out;
  EXPECT_NE(out.find("sample to DAC in    p50"), std::string::npos) << out;
  EXPECT_EQ(out.find("link theory"), std::string::npos) << "frame mode keeps the nominal delay";
}

}  // namespace
