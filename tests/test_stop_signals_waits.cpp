// Issue 26, item 3: every wait of every command stops at SIGINT/SIGTERM/SIGHUP. `plant`
// waiting for its digital side ignored them until --connect-timeout (60 s by default; with
// 9.2e9s it outlived timeout's SIGTERM by 10 min). Each command here waits for a peer that
// never comes (memq://: no network, no other process), with timeouts that never fire; the
// bound checked is 2 s (the product's own is 100 ms: rt::kStopPollNs = 50 ms between looks
// at the flag), so that a loaded machine does not fail the test, and the figure is printed.
#include <signal.h>
#include <sys/stat.h>

#include <string>
#include <utility>
#include <vector>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "signal_probe.hpp"

namespace {

bool exists(const std::string& p) {
  struct stat st {};
  return ::lstat(p.c_str(), &st) == 0;
}

const std::vector<std::pair<int, std::string>> kSignals{
    {SIGINT, "SIGINT"}, {SIGTERM, "SIGTERM"}, {SIGHUP, "SIGHUP"}};

TEST(StopSignals, PlantWaitingForItsDigitalSideStopsAtEachSignal) {
  for (const auto& [sig, name] : kSignals) {
    SCOPED_TRACE(name);
    const auto o = sigprobe::signal_run({"plant", "--frame", "5ms", "--duration", "1s", "--connect-timeout",
                                         "9.2e9s", "--csv", "DIR/f.csv", "--json", "DIR/f.json", "-q"},
                                        sig, 0.3, "plant-" + name);
    EXPECT_TRUE(o.handlers_seen);
    EXPECT_EQ(o.code, 128 + sig) << o.err();
    EXPECT_LT(o.signal_to_exit_ms, 2000);
    EXPECT_NE(o.err().find("hybridsim: stopped by " + name + " while waiting for the digital computer"),
              std::string::npos)
        << o.err();
    // Nothing ran: no output, and no partial file left behind.
    for (const char* f : {"/f.csv", "/f.csv.partial", "/f.json", "/f.json.partial"})
      EXPECT_FALSE(exists(o.dir + f)) << f;
    std::printf("  plant waiting for its digital side, %s: exit %d, %.1f ms from the signal to the exit\n",
                name.c_str(), o.code, o.signal_to_exit_ms);
  }
}

TEST(StopSignals, DigitalWaitingForItsPlantStopsAtEachSignal) {
  for (const auto& [sig, name] : kSignals) {
    SCOPED_TRACE(name);
    const auto o = sigprobe::signal_run({"digital", "--frame", "5ms", "--connect-timeout", "9.2e9s"}, sig,
                                        0.3, "digital-" + name);
    EXPECT_TRUE(o.handlers_seen);
    // The digital side's documented code for a signal: 0 (hybridsim digital --help).
    EXPECT_EQ(o.code, 0) << o.err();
    EXPECT_LT(o.signal_to_exit_ms, 2000);
    std::printf("  digital waiting for its plant, %s: exit %d, %.1f ms from the signal to the exit\n",
                name.c_str(), o.code, o.signal_to_exit_ms);
  }
}

// Issue 26, item 9: a sweep had no handler (SIGINT after 1 s lost every computed point and
// left 0-byte .partial files). Stopped, it writes the points it computed, in order, and
// says how many of how many.
TEST(StopSignals, ASweepStoppedBySigintKeepsThePointsItComputed) {
  // 901 x 4 = 3604 measured points, one thread: about a minute, stopped after a second.
  const auto o = sigprobe::signal_run({"sweep", "--zeta", "0.05:0.95:0.001", "--aT", "0.1", "--threads", "1",
                                       "--csv", "DIR/s.csv", "--json", "DIR/s.json", "-q"},
                                      SIGINT, 1.0, "sweep");
  EXPECT_TRUE(o.handlers_seen);
  EXPECT_EQ(o.code, 128 + SIGINT) << o.err();
  EXPECT_LT(o.signal_to_exit_ms, 2000);
  EXPECT_FALSE(exists(o.dir + "/s.csv.partial"));
  EXPECT_FALSE(exists(o.dir + "/s.json.partial"));
  const auto rows = lines_of(slurp(o.dir + "/s.csv"));
  ASSERT_GE(rows.size(), 2u) << o.err();
  const std::size_t points = rows.size() - 1;
  EXPECT_LT(points, 3604u);
  const auto j = nlohmann::json::parse(slurp(o.dir + "/s.json"));
  EXPECT_EQ(j["stopped"]["signal"], "SIGINT");
  EXPECT_EQ(j["stopped"]["points_done"], points);
  EXPECT_EQ(j["stopped"]["points_total"], 3604);
  EXPECT_EQ(j["points"].size(), points);
  // One thread computes the points in order: row r is zeta 0.05 + 0.001 (r / 4), the
  // mechanisms none, analog, filtered, digital in turn.
  const char* mech[] = {"none", "analog", "filtered", "digital"};
  for (std::size_t r = 0; r < points; ++r) {
    std::stringstream ss(rows[r + 1]);
    std::string zeta, aT, fpr, m;
    std::getline(ss, zeta, ',');
    std::getline(ss, aT, ',');
    std::getline(ss, fpr, ',');
    std::getline(ss, m, ',');
    ASSERT_NEAR(std::stod(zeta), 0.05 + 0.001 * static_cast<double>(r / 4), 1e-9) << "row " << r;
    ASSERT_EQ(m, mech[r % 4]) << "row " << r;
  }
  EXPECT_NE(o.err().find("hybridsim: stopped by SIGINT after " + std::to_string(points) + " of 3604 points"),
            std::string::npos)
      << o.err();
  std::printf("  sweep, SIGINT: exit %d, %.1f ms from the signal to the exit, %zu of 3604 points kept\n",
              o.code, o.signal_to_exit_ms, points);
}

// Issue 26, item 9: `run ... --csv - --json f.json | head -1` died of SIGPIPE (rc 141) with
// a 0-byte f.json.partial. The reader that went away is a failed output (exit 1); the JSON
// is written whole and says so.
TEST(StopSignals, AClosedPipeOnStdoutIsAFailedOutputNotADeath) {
  const std::string dir = "/tmp/hybridsim-pipe-" + std::to_string(::getpid());
  std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
  const std::string cmd = "LCM_DEFAULT_URL=memq:// bash -c \"" + std::string(HYBRIDSIM_CLI) +
                          " run --clock virtual --no-lcm -q --duration 20s --csv - --json " + dir +
                          "/f.json 2>" + dir + "/err | head -1 >" + dir + "/head; echo \\${PIPESTATUS[0]} >" +
                          dir + "/rc\"";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  EXPECT_EQ(slurp(dir + "/rc"), "1\n") << slurp(dir + "/err");
  EXPECT_EQ(slurp(dir + "/head").rfind("frame,t,", 0), 0u) << slurp(dir + "/head");
  EXPECT_FALSE(exists(dir + "/f.json.partial"));
  const auto j = nlohmann::json::parse(slurp(dir + "/f.json"), nullptr, false);
  ASSERT_TRUE(j.is_object()) << slurp(dir + "/err");
  EXPECT_EQ(j["run"]["frames"], 12500);  // the run itself went on to its end
  EXPECT_NE(slurp(dir + "/err").find("--csv"), std::string::npos) << slurp(dir + "/err");
}

// Issue 26, item 11: `--overrun stop` reported stopped_by_overrun with overruns 0 and
// max_overrun_us 0 (2 of 3 runs at 100 us): the digital thread saw the stop before it had
// judged the frame the analog thread had closed. Whatever the machine does, a run stopped by
// an overrun has at least that one overrun, late by more than 0.
TEST(StopSignals, ARunStoppedByAnOverrunCountsThatOverrun) {
  int stopped = 0;
  for (int attempt = 0; attempt < 3; ++attempt) {
    const std::string dir = "/tmp/hybridsim-overrun-" + std::to_string(::getpid());
    std::system(("rm -rf " + dir + " && mkdir -p " + dir).c_str());
    const auto r =
        run_cli("run --no-lcm -q --frame 25us --duration 2s --overrun stop --json " + dir + "/o.json");
    const auto j = nlohmann::json::parse(slurp(dir + "/o.json"), nullptr, false);
    ASSERT_TRUE(j.is_object()) << r.err;
    if (!j["timing"].value("stopped_by_overrun", false)) continue;
    ++stopped;
    EXPECT_GE(j["timing"]["overruns"].get<long long>(), 1) << j["timing"].dump();
    EXPECT_GT(j["timing"]["max_overrun_us"].get<double>(), 0.0) << j["timing"].dump();
  }
  if (stopped == 0) GTEST_SKIP() << "no run at 25 us overran on this machine";
}

}  // namespace
