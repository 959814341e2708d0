// Hardware in the loop (docs/hil.md): `hybridsim plant` and `hybridsim digital` as two
// processes over LCM udpm://, only ever inside a private network namespace (test_lcm_helpers.hpp);
// skipped where one cannot be made. The reference of every identity check is the
// in-process virtual run of the same loop (`run --clock virtual`), its CSV byte for byte.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <algorithm>
#include <fstream>
#include <memory>
#include <set>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hil_relay.hpp"
#include "test_lcm_helpers.hpp"

namespace {

// Never the host's default group: a test-only group and port, and only in the namespace.
const std::string kHilUrl = "udpm://239.255.76.71:7671?ttl=0";
const std::string kBin = HYBRIDSIM_CLI;

/// Runs the shell script `script` inside a fresh namespace; ${B} is hybridsim, ${U} the
/// URL, ${D} a fresh directory (returned) for the script's files.
struct Scripted {
  lcmtest::NetnsResult ns;
  std::string dir;
  std::string file(const std::string& name) const { return slurp(dir + "/" + name); }
};
/// With a relay (hil_relay.hpp) the plant uses ${UA}, the digital side ${UB}; the script
/// calls `relay_up` when the relay may open its URLs (after any network set-up) and goes on
/// once it has. The relay's counts go to the files relay.forwarded and relay.dropped, the
/// frames of the ADC and DAC messages it dropped to relay.adc_dropped and relay.dac_dropped.
Scripted in_netns(const std::string& script, const hiltest::Relay::Settings* relay = nullptr) {
  Scripted s;
  s.dir = lcmtest::temp_dir();
  const std::string sh = s.dir + "/script.sh";
  std::ofstream(sh)
      << "B='" << kBin << "'\nU='" << kHilUrl << "'\nD='" << s.dir << "'\nUA='" << (relay ? relay->url_a : "")
      << "'\nUB='" << (relay ? relay->url_b : "") << "'\n"
      << "relay_up() { touch $D/relay.wanted; while [ ! -f $D/relay.up ]; do sleep 0.02; done; }\n"
      // Until PID catches SIGTERM (bit 15 of SigCgt): its handlers are in place, start-up
      // is over, whatever the machine's load (at most 30 s).
      << "handles_term() { i=0; while [ $i -lt 1500 ]; do m=$(sed -n 's/^SigCgt:\\t*//p' /proc/$1/status "
         "2>/dev/null); [ -n \"$m\" ] && [ $(( 0x$m & 0x4000 )) -ne 0 ] && return 0; sleep 0.02; i=$((i+1)); "
         "done; }\n"
      << script;
  s.ns = lcmtest::run_in_netns([&] {
    const pid_t pid = lcmtest::spawn({"/bin/sh", sh});
    if (pid < 0) return 96;
    std::unique_ptr<hiltest::Relay> r;
    int st = 0;
    for (;;) {
      const pid_t w = waitpid(pid, &st, relay && !r ? WNOHANG : 0);
      if (w == pid) break;
      if (relay && !r && std::ifstream(s.dir + "/relay.wanted").good()) {
        r = std::make_unique<hiltest::Relay>(*relay);
        if (!r->good()) return 98;
        std::ofstream(s.dir + "/relay.up") << "up";
      } else if (relay && !r) {
        usleep(20000);
      }
    }
    if (r) {
      r->stop();
      std::ofstream(s.dir + "/relay.forwarded") << r->forwarded();
      std::ofstream(s.dir + "/relay.dropped") << r->dropped();
      std::ofstream adc(s.dir + "/relay.adc_dropped"), dac(s.dir + "/relay.dac_dropped");
      for (const auto f : r->adc_dropped_frames()) adc << f << '\n';
      for (const auto f : r->dac_dropped_frames()) dac << f << '\n';
    }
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
  const auto s =
      in_netns("$B digital " + loop +
               " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
               "$B plant " +
               loop +
               " --lcm $U --clock virtual --csv $D/plant.csv --json $D/plant.json -q 2>$D/plant.err\n"
               "echo $? > $D/plant.rc\n"
               "wait $DIG; echo $? > $D/dig.rc\n"
               "$B run " +
               loop + " --clock virtual --no-lcm --csv $D/virtual.csv --json $D/virtual.json -q\n");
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
  // One pipeline (study/): the same operating point, the same theory, the same verdict.
  const auto v = nlohmann::json::parse(s.file("virtual.json"));
  EXPECT_EQ(j["theory"], v["theory"]);
  EXPECT_EQ(j["measured"], v["measured"]);
}

TEST(HilIdentity, LockStepTwoProcessRunEqualsTheVirtualRunBitForBit) {
  expect_lockstep_identity("--frame 10ms --duration 2s", 200);
  // Rate updating of each kind, quantization and ADC noise (the plant's converter, the
  // digital side's previous word), a DAC delay shorter than the frame.
  expect_lockstep_identity(
      "--frame 5ms --duration 1s --update --derivative digital --adc-bits 12 --noise 1e-3", 200);
  expect_lockstep_identity("--freq 2Hz --zeta 0.5 --frame 4ms --duration 1s --update --dac-delay 2ms", 250);
  expect_lockstep_identity("--frame 16ms --duration 3s --update --derivative filtered --tf 2ms --dac-bits 10",
                           187);
  // Skewed sampling (channels converted one after another) and a step input with ADC
  // and DAC quantization.
  expect_lockstep_identity("--frame 8ms --duration 1s --no-sample-hold --conversion-time 1ms --update", 125);
  expect_lockstep_identity(
      "--frame 5ms --duration 1s --input step --adc-bits 10 --dac-bits 8 --update --derivative digital", 200);
  expect_lockstep_identity("--loop " + std::string(HYBRIDSIM_TEST_DATA) +
                               "/../../docs/examples/soft-spring.json --frame 20ms --duration 2s",
                           100);
  // A loop with equations starts at its trim (here the trim solves for a parameter, the
  // elevator bias) and is judged against its linearisation there, as `run --loop` does.
  expect_lockstep_identity("--loop " + std::string(HYBRIDSIM_TEST_DATA) +
                               "/../../docs/examples/f16-pitch.json --frame 10ms --duration 2s",
                           200);
}

TEST(HilIdentity, RealTimeRunWithoutOverrunsEqualsTheVirtualRun) {
  // A long frame, so that the link's delay (tens of microseconds) stays far from the
  // deadline even on a loaded machine; the identity holds only for a run without overruns.
  const std::string loop = "--frame 20ms --duration 1s --update";
  const auto s =
      in_netns("$B digital " + loop +
               " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
               "$B plant " +
               loop +
               " --lcm $U --csv $D/plant.csv --json $D/plant.json -q 2>$D/plant.err\n"
               "echo $? > $D/plant.rc\n"
               "wait $DIG\n"
               "$B run " +
               loop + " --clock virtual --no-lcm --csv $D/virtual.csv --json $D/virtual.json -q\n");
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
  EXPECT_NE(s.file("plant.err").find("loop digest mismatch: this plant runs loop 'builtin'"),
            std::string::npos)
      << s.file("plant.err");
  EXPECT_NE(s.file("dig.err").find("loop digest mismatch: this digital computer runs loop 'builtin'"),
            std::string::npos)
      << s.file("dig.err");
}

// Issue 26, item 11: `plant --input step --x0 1` against a default `digital` was refused as
// a bare digest mismatch although docs/hil.md calls the forcing the plant's own: for the
// built-in loop the table range follows them, and the message now says which flags.
TEST(HilHandshake, TheBuiltInLoopsMismatchNamesTheFlagsItsTableFollows) {
  const auto s = in_netns(
      "$B digital --frame 5ms --lcm $U --connect-timeout 5s -q 2>$D/dig.err & DIG=$!\n"
      "$B plant --frame 5ms --duration 1s --input step --x0 1 --lcm $U --connect-timeout 5s -q "
      "2>$D/plant.err\n"
      "echo $? > $D/plant.rc\n"
      "wait $DIG; echo $? > $D/dig.rc\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("plant.rc"), "2\n");
  EXPECT_EQ(s.file("dig.rc"), "2\n");
  for (const char* f : {"plant.err", "dig.err"})
    EXPECT_NE(
        s.file(f).find("the built-in loop's table range follows --x0, --xdot0, --input and --amplitude, "
                       "so give both sides the same ones"),
        std::string::npos)
        << s.file(f);
}

TEST(HilHandshake, TheDurationIsThePlantsOwn) {
  // The digital side runs until the plant ends the run: it is not given the plant's
  // --duration, and the hand-shake agrees.
  const auto s = in_netns(
      "$B digital --frame 5ms --update --lcm $U --connect-timeout 5s 2>$D/dig.err >$D/dig.out & DIG=$!\n"
      "$B plant --frame 5ms --update --duration 0.3s --lcm $U --connect-timeout 5s "
      "--json $D/plant.json -q 2>$D/plant.err\n"
      "echo $? > $D/plant.rc\n"
      "wait $DIG; echo $? > $D/dig.rc\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  EXPECT_EQ(s.file("dig.rc"), "0\n") << s.file("dig.err");
  EXPECT_NE(s.file("dig.out").find(": 60 frames computed"), std::string::npos) << s.file("dig.out");
}

double children_cpu_s() {
  rusage ru{};
  getrusage(RUSAGE_CHILDREN, &ru);
  return ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
}

/// CPU seconds of `side` (digital or plant) waiting --connect-timeout for a peer that never comes.
double no_peer_cpu_s(const std::string& side, const std::string& timeout) {
  const double cpu0 = children_cpu_s();
  const auto s = in_netns("$B " + side + " --frame 5ms --duration 1s --lcm $U --connect-timeout " + timeout +
                          " -q 2>$D/err; echo $? > $D/rc\n");
  if (!s.ns.permitted) return -1;  // the caller has skipped already
  EXPECT_EQ(s.file("rc"), "1\n") << s.file("err");
  return children_cpu_s() - cpu0;
}

TEST(HilHandshake, NoPeerIsAClearErrorAndTheWaitDoesNotSpin) {
  const auto s = in_netns(
      "$B digital --frame 5ms --duration 1s --lcm $U --connect-timeout 1s -q 2>$D/dig.err; echo $? > "
      "$D/dig.rc\n"
      "$B plant --frame 5ms --duration 1s --lcm $U --connect-timeout 1s -q 2>$D/plant.err; echo $? > "
      "$D/plant.rc\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("dig.rc"), "1\n");
  EXPECT_NE(s.file("dig.err").find("no plant said hello on HYBRIDSIM_HIL within 1 s (--connect-timeout)"),
            std::string::npos)
      << s.file("dig.err");
  EXPECT_EQ(s.file("plant.rc"), "1\n");
  EXPECT_NE(s.file("plant.err").find("no digital computer answered on HYBRIDSIM_HIL within 1 s"),
            std::string::npos)
      << s.file("plant.err");
  // The wait blocks in poll: 3 s more of it costs well under a tenth of a CPU second, where a
  // spin would cost 3. Measured as the difference between a 0.5 s and a 3.5 s wait, so that
  // the start-up (loading, building the loop; several times longer under a sanitizer) cancels.
  for (const std::string side : {"digital", "plant"}) {
    const double brief = no_peer_cpu_s(side, "0.5s"), longer = no_peer_cpu_s(side, "3.5s");
    EXPECT_LT(longer - brief, 0.3) << side << ": CPU seconds of a 3.5 s wait " << longer
                                   << ", of a 0.5 s wait " << brief;
  }
}

// Issue 26, item 5: a timeout of 9.3e9 s or more overflowed int64 nanoseconds and fired at
// once (digital --connect-timeout 1e10s: exit 1 in 0.09 s; plant --link-timeout 1e10s:
// "digital computer lost at frame 1"; digital --link-timeout 1e10s: "plant lost after frame
// -1"). Saturated, such a timeout is "never" (docs/robustness.md).
TEST(HilTimeouts, ATimeoutOf292YearsOrMoreNeverFires) {
  const std::string never = " --connect-timeout 1e10s --link-timeout 9.3e9s ";
  const auto s = in_netns(
      "timeout -s KILL 60 $B digital --frame 5ms --update --lcm $U" + never +
      "2>$D/dig.err >$D/dig.out & DIG=$!\n"
      "timeout -s KILL 60 $B plant --frame 5ms --update --duration 0.3s --lcm $U" +
      never +
      "--json $D/plant.json -q 2>$D/plant.err\n"
      "echo $? > $D/plant.rc\n"
      "wait $DIG; echo $? > $D/dig.rc\n"
      // Only the loss timeouts given (the plant said "digital computer lost at frame 0", the digital side
      // "plant lost after frame -1").
      "timeout -s KILL 60 $B digital --frame 5ms --lcm $U --link-timeout 1e10s 2>$D/dig2.err >/dev/null & "
      "DIG=$!\n"
      "timeout -s KILL 60 $B plant --frame 5ms --duration 0.3s --lcm $U --link-timeout 1e10s -q "
      "2>$D/plant2.err\n"
      "echo $? > $D/plant2.rc\n"
      "wait $DIG; echo $? > $D/dig2.rc\n"
      // Alone, each side waits for its peer (killed after 1.5 s: still waiting, not failed).
      "timeout -s KILL 1.5 $B digital --frame 5ms --lcm $U --connect-timeout 1e10s -q 2>$D/dig-alone.err\n"
      "echo $? > $D/dig-alone.rc\n"
      "timeout -s KILL 1.5 $B plant --frame 5ms --lcm $U --connect-timeout 1e300s -q 2>$D/plant-alone.err\n"
      "echo $? > $D/plant-alone.rc\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  EXPECT_EQ(s.file("dig.rc"), "0\n") << s.file("dig.err");
  EXPECT_NE(s.file("dig.out").find(": 60 frames computed"), std::string::npos) << s.file("dig.out");
  EXPECT_EQ(s.file("plant2.rc"), "0\n") << s.file("plant2.err");
  EXPECT_EQ(s.file("dig2.rc"), "0\n") << s.file("dig2.err");
  EXPECT_EQ(s.file("dig-alone.rc"), "137\n") << s.file("dig-alone.err");
  EXPECT_EQ(s.file("dig-alone.err").find("error"), std::string::npos) << s.file("dig-alone.err");
  EXPECT_EQ(s.file("plant-alone.rc"), "137\n") << s.file("plant-alone.err");
  EXPECT_EQ(s.file("plant-alone.err").find("error"), std::string::npos) << s.file("plant-alone.err");
}

TEST(HilFaults, DigitalComputerKilledMidRunIsReportedWithEveryFrameWritten) {
  for (const char* clock : {"realtime", "virtual"}) {
    SCOPED_TRACE(clock);
    // The lock-step plant runs as fast as the digital side answers: a long run, so that
    // the kill falls inside it.
    const bool rt = std::string(clock) == "realtime";
    const std::string loop = rt ? "--frame 10ms --duration 4s" : "--frame 10ms --duration 2000s";
    const auto s =
        in_netns("$B digital " + loop +
                 " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
                 "$B plant " +
                 loop + " --lcm $U --clock " + clock +
                 " --link-timeout 0.5s --csv $D/plant.csv --json $D/plant.json -q 2>$D/plant.err & PLANT=$!\n"
                 // Killed once the plant has written about 60 frames (8 kB of CSV: the
                 // file's buffer is flushed in pieces), however slow its start-up was.
                 "i=0; while [ $(stat -c %s $D/plant.csv.partial 2>/dev/null || echo 0) -lt 8000 ] && "
                 "[ $i -lt 1500 ]; do sleep 0.02; i=$((i+1)); done; kill -9 $DIG\n"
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
      EXPECT_GT(n, 50);  // about 60 frames were written before the kill
      // The frames between the loss and the timeout ran on with the DAC held.
      EXPECT_LE(written, n + 80);
    }
  }
}

TEST(HilFaults, PlantKilledMidRunEndsTheDigitalSide) {
  const auto s = in_netns(
      "$B digital --frame 10ms --duration 10s --lcm $U --link-timeout 1s 2>$D/dig.err >$D/dig.out & DIG=$!\n"
      "$B plant --frame 10ms --duration 10s --lcm $U -q 2>/dev/null & PLANT=$!\n"
      "handles_term $DIG; handles_term $PLANT; sleep 1.5; kill -9 $PLANT; T0=$(date +%s%N)\n"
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
      "handles_term $DIG; sleep 0.2; kill -TERM $DIG; wait $DIG; echo $? > $D/dig.rc\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("dig.rc"), "0\n") << s.file("dig.err");
  EXPECT_NE(s.file("dig.out").find("ended: stopped by a signal"), std::string::npos) << s.file("dig.out");
}

// Issue 26, item 3: a lock-step plant waiting for a DAC message that does not come (its
// digital side SIGSTOPped), with a loss timeout that never fires, stops at SIGINT at once
// and writes every frame it ran.
TEST(HilFaults, ALockStepPlantWaitingForAStoppedDigitalSideStopsAtSigint) {
  const auto s = in_netns(
      "$B digital --frame 10ms --duration 2000s --lcm $U -q 2>$D/dig.err & DIG=$!\n"
      "$B plant --frame 10ms --duration 2000s --lcm $U --clock virtual --link-timeout 9.2e9s "
      "--csv $D/plant.csv --json $D/plant.json -q 2>$D/plant.err & PLANT=$!\n"
      "i=0; while [ $(stat -c %s $D/plant.csv.partial 2>/dev/null || echo 0) -lt 8000 ] && "
      "[ $i -lt 1500 ]; do sleep 0.02; i=$((i+1)); done\n"
      "kill -STOP $DIG; sleep 0.5; T0=$(date +%s%N); kill -INT $PLANT; wait $PLANT; echo $? > $D/plant.rc\n"
      "echo $(( ($(date +%s%N) - T0) / 1000000 )) > $D/ms\n"
      "kill -CONT $DIG; kill -TERM $DIG; wait $DIG\n");
  SKIP_WITHOUT_NETNS(s);
  EXPECT_EQ(s.file("plant.rc"), "130\n") << s.file("plant.err");
  const long long ms = std::stoll(s.file("ms"));
  EXPECT_LT(ms, 2000);
  std::printf("  lock-step plant, its digital side stopped: %lld ms from SIGINT to the exit\n", ms);
  const auto j = nlohmann::json::parse(s.file("plant.json"));
  EXPECT_TRUE(j["run"]["stopped_by_signal"].get<bool>());
  EXPECT_FALSE(j["link"]["digital_lost"].get<bool>());
  EXPECT_EQ(data_rows(s.file("plant.csv")), j["run"]["frames"].get<long long>());
}

// Issue 26, item 11: a plant SIGSTOPped for 1 s said "digital computer lost at frame 140".
// The time the plant itself did not run is its own stall, not the digital side's silence.
TEST(HilFaults, APlantStoppedBySigstopDoesNotBlameTheDigitalSide) {
  const auto s = in_netns(
      "$B digital --frame 10ms --duration 4s --lcm $U -q 2>$D/dig.err & DIG=$!\n"
      "$B plant --frame 10ms --duration 4s --lcm $U --json $D/plant.json -q 2>$D/plant.err & PLANT=$!\n"
      "handles_term $PLANT; sleep 1.5; kill -STOP $PLANT; sleep 1; kill -CONT $PLANT\n"
      "wait $PLANT; echo $? > $D/plant.rc; wait $DIG; echo $? > $D/dig.rc\n");
  SKIP_WITHOUT_NETNS(s);
  // The loop itself may diverge from a second of held DAC values (exit 1, "diverging"): that
  // is the run's truth; the blame is what is checked.
  EXPECT_EQ(s.file("plant.err").find("digital computer lost"), std::string::npos) << s.file("plant.err");
  EXPECT_EQ(s.file("dig.rc"), "0\n") << s.file("dig.err");
  const auto j = nlohmann::json::parse(s.file("plant.json"));
  EXPECT_FALSE(j["link"]["digital_lost"].get<bool>());
  EXPECT_GE(j["link"]["plant_stalls"].get<long long>(), 1);
  EXPECT_GE(j["link"]["plant_stall_max_ms"].get<double>(), 800.0);
  EXPECT_TRUE(j["run"]["completed"].get<bool>());
}

TEST(HilFaults, LostMessagesAreCountedAsSlipsAndOverruns) {
  // 10% of the ADC and of the DAC messages lost on the way (the relay: this kernel has no
  // netem), each direction 300 +- 50 us late.
  hiltest::Relay::Settings link{"udpm://239.255.76.74:7674?ttl=0", "udpm://239.255.76.75:7675?ttl=0"};
  link.loss = 0.1, link.delay_s = 300e-6, link.jitter_s = 50e-6;
  const auto s = in_netns(
      "relay_up\n"
      "$B digital --frame 10ms --duration 3s --lcm $UB > $D/dig.out 2>$D/dig.err & DIG=$!\n"
      "$B plant --frame 10ms --duration 3s --lcm $UA --connect-timeout 10s --csv $D/plant.csv --json "
      "$D/plant.json -q 2>$D/plant.err\n"
      "echo $? > $D/plant.rc; wait $DIG; echo $? > $D/dig.rc\n",
      &link);
  SKIP_WITHOUT_NETNS(s);
  ASSERT_EQ(s.ns.code, 0) << "relay or script failed";
  ASSERT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  EXPECT_EQ(s.file("dig.rc"), "0\n") << s.file("dig.err");
  const auto j = nlohmann::json::parse(s.file("plant.json"));
  const auto& l = j["link"];
  const long long frames = 300, received = l["dac_received"], missing = l["dac_missing"];
  const long long ignored = l["dac_ignored"];
  EXPECT_EQ(data_rows(s.file("plant.csv")), frames);
  EXPECT_EQ(l["adc_sent"], frames);
  EXPECT_EQ(received + missing, frames);  // a frame has its DAC message or is counted without one
  // The relay says which frames lost which message: the accounting is checked frame by
  // frame against it, not against rates (the drops are seeded, the timing is the machine's).
  const auto frames_in = [&](const std::string& f) {
    std::set<long long> v;
    for (const auto& line : lines_of(s.file(f))) v.insert(std::stoll(line));
    return v;
  };
  const std::set<long long> adc_dropped = frames_in("relay.adc_dropped"),
                            dac_dropped = frames_in("relay.dac_dropped");
  EXPECT_GT(adc_dropped.size(), 5u);
  EXPECT_GT(dac_dropped.size(), 5u);
  EXPECT_EQ(static_cast<long long>(adc_dropped.size() + dac_dropped.size()),
            std::stoll(s.file("relay.dropped")));
  const auto listed_v = l["frames_missing"].get<std::vector<long long>>();
  const auto late = l["frames_late"].get<std::vector<long long>>();
  ASSERT_EQ(static_cast<long long>(listed_v.size()), missing);
  const std::set<long long> listed(listed_v.begin(), listed_v.end());
  ASSERT_EQ(listed.size(), listed_v.size()) << "a frame listed twice";
  // Every dropped message, either way, is a frame without its result.
  for (const long long k : adc_dropped)
    EXPECT_TRUE(listed.count(k)) << "ADC of frame " << k << " dropped, not listed";
  for (const long long k : dac_dropped)
    EXPECT_TRUE(listed.count(k)) << "DAC of frame " << k << " dropped, not listed";
  // The other frames without a result: a result that came after its frame was recorded
  // (ignored; on a loaded machine), or one that never came: still on its way when the
  // plant ended, or lost by the kernel rather than the relay (a socket buffer overflowing
  // on a machine loaded enough; a few at most).
  constexpr long long kUnseen = 10;
  long long extra = 0;
  for (const long long k : listed) {
    ASSERT_GE(k, 0);
    ASSERT_LT(k, frames);
    if (!adc_dropped.count(k) && !dac_dropped.count(k)) ++extra;
  }
  const long long unseen = extra - ignored;
  EXPECT_GE(unseen, 0) << "an ignored DAC message whose frame has its result";
  EXPECT_LE(unseen, kUnseen);
  // The digital side computed every frame whose ADC message reached it (those still on
  // their way when the plant's end of run overtook them are the last ones).
  const std::string out = s.file("dig.out");
  const auto at = out.find(" frames computed");
  ASSERT_NE(at, std::string::npos) << out;
  const auto start = out.rfind(": ", at) + 2;
  const long long computed = std::stoll(out.substr(start, at - start));
  EXPECT_LE(computed, frames - static_cast<long long>(adc_dropped.size()));
  EXPECT_GE(computed, frames - static_cast<long long>(adc_dropped.size()) - unseen);
  // The plant's slip count is the digital side's, as its newest DAC message reported it:
  // the ADC messages lost before the newest frame whose result arrived (plus any the
  // kernel lost, each of which is also an unseen result).
  long long newest = -1;
  for (long long k = frames - 1; k >= 0 && newest < 0; --k)
    if (!listed.count(k)) newest = k;
  ASSERT_GE(newest, 0);
  const long long slips_then =
      std::count_if(adc_dropped.begin(), adc_dropped.end(), [&](long long k) { return k < newest; });
  EXPECT_GE(l["adc_lost"].get<long long>(), slips_then);
  EXPECT_LE(l["adc_lost"].get<long long>(), slips_then + unseen);
  // Every frame without its result is an overrun, the DAC held.
  EXPECT_GE(j["timing"]["overruns"].get<long long>(), missing);
  EXPECT_GE(j["timing"]["dac_holds"].get<long long>(), missing - 1);  // the last frame's has no DAC event
  // Held in the frame records: result k is due at frame k+1's DAC event, so without it
  // frame k+1's DAC value is frame k's, unless a late result came in since the last result
  // that was in time: a DAC that misses takes the newest late result it has not applied
  // (frames 0 late, 1 and 2 missing: frame 3 applies result 0, when the machine is loaded
  // enough for result 0 to come after frame 2's DAC event).
  const auto is_late = [&](long long k) { return std::find(late.begin(), late.end(), k) != late.end(); };
  const auto late_since_in_time = [&](long long k) {
    for (long long i = k - 1; i >= 0 && (listed.count(i) || is_late(i)); --i)
      if (is_late(i)) return true;
    return false;
  };
  const auto rows = lines_of(s.file("plant.csv"));
  int checked = 0;
  std::vector<long long> not_held;
  for (long long k : listed) {
    if (k + 1 >= frames || late_since_in_time(k)) continue;
    const std::string& next = rows[static_cast<std::size_t>(k + 2)];
    const std::string& here = rows[static_cast<std::size_t>(k + 1)];
    if (next.substr(next.rfind(',')) != here.substr(here.rfind(','))) not_held.push_back(k + 1);
    ++checked;
  }
  std::string context;  // each frame that did not hold, with the three before it
  for (const long long f : not_held)
    for (long long k = std::max(0LL, f - 3); k <= f; ++k) {
      const std::string& row = rows[static_cast<std::size_t>(k + 1)];
      context += "\n  frame " + std::to_string(k) + " dac " + row.substr(row.rfind(',') + 1) +
                 (listed.count(k) ? " missing" : "") + (is_late(k) ? " late" : "") +
                 (adc_dropped.count(k) ? " adc-dropped" : "") + (dac_dropped.count(k) ? " dac-dropped" : "");
    }
  EXPECT_TRUE(not_held.empty()) << "frames that did not hold: " << ::testing::PrintToString(not_held)
                                << context << "\n  files in " << s.dir;
  EXPECT_GT(checked, 5);
}

}  // namespace

namespace {

TEST(HilLinkTheory, ArrivalModeMeasuresTheTheoryAtTheMeasuredDelayNotTheNominal) {
  // --dac-apply arrival: each DAC value is applied when it arrives, microseconds to a few
  // milliseconds after the sample, instead of one 20 ms frame later: the loop's delay is
  // the link's, and so is its damping.
  const std::string loop = "--frame 20ms --duration 4s --update";
  const auto s = in_netns("$B digital " + loop +
                          " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
                          "$B plant " +
                          loop +
                          " --lcm $U --dac-apply arrival --json $D/plant.json -q 2>$D/plant.err\n"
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
  const auto s = in_netns("$B digital " + loop +
                          " --lcm $U -q 2>$D/dig.err & DIG=$!\n"
                          "$B plant " +
                          loop +
                          " --lcm $U > $D/plant.out 2>$D/plant.err\n"
                          "echo $? > $D/plant.rc; wait $DIG\n");
  SKIP_WITHOUT_NETNS(s);
  ASSERT_EQ(s.file("plant.rc"), "0\n") << s.file("plant.err");
  const std::string out = s.file("plant.out");
  EXPECT_NE(out.find("link: dac-apply frame: 100 ADC messages sent"), std::string::npos) << out;
  EXPECT_NE(out.find("sample to DAC in    p50"), std::string::npos) << out;
  EXPECT_EQ(out.find("link theory"), std::string::npos) << "frame mode keeps the nominal delay";
}

}  // namespace

namespace {

// Two "machines": this namespace (the plant) and a second one (the digital computer),
// joined by a veth pair, 10.77.0.1/24 and 10.77.0.2/24, the multicast route on the veth
// on both sides, LCM udpm with ttl=1 across it. The relay (in the plant's namespace)
// stands for the link's delay, jitter and loss: tc netem is tried first and, where the
// kernel lacks it, the test says so and the relay alone shapes the link.
const char* kTwoMachines = R"(
unshare --net sh -c "while [ ! -f $D/veth.up ]; do sleep 0.02; done
  ip link set lo up && ip addr add 10.77.0.2/24 dev vb && ip link set vb up && ip link set vb multicast on &&
  ip route add 224.0.0.0/4 dev vb || exit 3
  tc qdisc add dev vb root netem delay 300us 50us 2>/dev/null && echo netem > $D/netem.b
  exec $B digital $LOOP --lcm '$UB' --link-timeout 5s" > $D/dig.out 2>$D/dig.err &
DIG=$!
ip route del 224.0.0.0/4 dev lo &&
ip link add va type veth peer name vb && ip link set vb netns $DIG && ip addr add 10.77.0.1/24 dev va &&
ip link set va up && ip link set va multicast on && ip route add 224.0.0.0/4 dev va || exit 4
tc qdisc add dev va root netem delay 300us 50us 2>$D/netem.err && echo netem > $D/netem.a
touch $D/veth.up
relay_up
)";

struct TwoMachineRun {
  Scripted s;
  nlohmann::json plant;
  std::string dig_out;
};

TwoMachineRun two_machines(const std::string& loop, const std::string& plant_flags, double loss) {
  hiltest::Relay::Settings link{"udpm://239.255.76.76:7676?ttl=0", "udpm://239.255.76.77:7677?ttl=1"};
  link.loss = loss, link.delay_s = 300e-6, link.jitter_s = 50e-6, link.seed = 7;
  TwoMachineRun r;
  r.s = in_netns("LOOP='" + loop + "'\n" + kTwoMachines + "$B plant " + loop + " --lcm $UA " + plant_flags +
                     " --connect-timeout 10s --json $D/plant.json -q 2>$D/plant.err\n"
                     "echo $? > $D/plant.rc; wait $DIG; echo done > $D/waited\n",
                 &link);
  if (r.s.ns.permitted && r.s.ns.code == 0 && !r.s.file("plant.json").empty())
    r.plant = nlohmann::json::parse(r.s.file("plant.json"));
  r.dig_out = r.s.file("dig.out");
  return r;
}

void say_how_the_link_was_shaped(const Scripted& s) {
  if (s.file("netem.a").empty())
    std::printf(
        "note: tc netem is not available here (%s): the link's delay, jitter and loss are the "
        "relay's (hil_relay.hpp) alone\n",
        lines_of(s.file("netem.err")).empty() ? "?" : lines_of(s.file("netem.err"))[0].c_str());
}

TEST(HilTwoMachines, DelayedLinkMatchesTheTheoryAtTheEffectiveDelay) {
  // --dac-apply arrival: the effective DAC delay is the link's (veth + relay + both
  // processes), measured; the damping follows it, not the nominal one frame.
  const auto r = two_machines("--frame 20ms --duration 4s", "--dac-apply arrival", 0.0);
  SKIP_WITHOUT_NETNS(r.s);
  ASSERT_EQ(r.s.ns.code, 0) << "namespace set-up failed: " << r.s.file("dig.err");
  say_how_the_link_was_shaped(r.s);
  ASSERT_EQ(r.s.file("plant.rc"), "0\n") << r.s.file("plant.err");
  EXPECT_EQ(r.s.file("waited"), "done\n");
  EXPECT_NE(r.dig_out.find(": 200 frames computed"), std::string::npos) << r.dig_out;
  const auto& l = r.plant["link"];
  // A result that comes after its frame's record (a stall of the loaded machine) is not
  // one the loop used: a few may be missing, but not the run.
  EXPECT_GE(l["dac_received"].get<long long>(), 190) << l.dump();
  const double d = l["theory_at_measured_delay"]["dac_delay_measured_s"];
  EXPECT_GT(d, 2 * 250e-6) << "at least the relay's delay, both ways";
  const double measured = r.plant["measured"]["zeta_hat"],
               at_delay = l["theory_at_measured_delay"]["zeta_hat"];
  const double nominal = r.plant["theory"]["exact"]["zeta_hat"];
  EXPECT_LT(std::abs(measured - at_delay), 0.5 * std::abs(measured - nominal))
      << "measured " << measured << ", theory at the measured delay " << at_delay << ", nominal " << nominal;
  const double fm = r.plant["measured"]["freq_ratio"], fa = l["theory_at_measured_delay"]["freq_ratio"];
  const double fn = r.plant["theory"]["exact"]["freq_ratio"];
  EXPECT_LT(std::abs(fm - fa), 0.5 * std::abs(fm - fn));
}

TEST(HilTwoMachines, LossyLinkRunsCountsItsLossesAndNothingHangs) {
  const auto r = two_machines("--frame 10ms --duration 3s", "", 0.01);
  SKIP_WITHOUT_NETNS(r.s);
  ASSERT_EQ(r.s.ns.code, 0) << "namespace set-up failed: " << r.s.file("dig.err");
  say_how_the_link_was_shaped(r.s);
  ASSERT_EQ(r.s.file("plant.rc"), "0\n") << r.s.file("plant.err");
  EXPECT_EQ(r.s.file("waited"), "done\n");  // the digital side ended with the plant
  EXPECT_NE(r.dig_out.find("ended: the plant's run ended"), std::string::npos) << r.dig_out;
  const auto& l = r.plant["link"];
  const long long dropped = std::stoll(r.s.file("relay.dropped"));
  const long long missing = l["dac_missing"], ignored = l["dac_ignored"];
  EXPECT_EQ(l["dac_received"].get<long long>() + missing, 300);
  // Results that never came though the relay passed them: the last frames' (on their way
  // when the plant ended) or the kernel's losses on a loaded machine; a few at most.
  EXPECT_GE(missing - dropped - ignored, 0);
  EXPECT_LE(missing - dropped - ignored, 10);
  EXPECT_GE(r.plant["timing"]["overruns"].get<long long>(), missing);
}

}  // namespace
