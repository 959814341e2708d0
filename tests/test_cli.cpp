// End-to-end: the hybridsim command line, its outputs and its handling of bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"

namespace {

const std::string data = HYBRIDSIM_TEST_DATA;

struct BadInput {
  std::string args;
  std::string must_mention;
};

class CliBadInput : public ::testing::TestWithParam<BadInput> {};

TEST_P(CliBadInput, ExitsTwoWithOneLineNamingTheProblem) {
  const auto& c = GetParam();
  const auto r = run_cli(c.args);
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(c.must_mention), std::string::npos) << r.err;
  EXPECT_EQ(r.err.rfind("hybridsim: error: ", 0), 0u) << r.err;
}

INSTANTIATE_TEST_SUITE_P(
    Cases, CliBadInput,
    ::testing::Values(
        BadInput{"--frme 1ms", "--frme"}, BadInput{"--frame 1.6parsec", "unknown unit 'parsec'"},
        BadInput{"--frame 0", "--frame"}, BadInput{"--frame=-1ms", "--frame"},
        BadInput{"--duration 0s", "--duration"},
        BadInput{"--frame 20s --duration 10s", "longer than the run"}, BadInput{"--freq 1", "needs a unit"},
        BadInput{"--freq 1furlong/s", "unknown unit"}, BadInput{"--update --horizon=-1ms", "--horizon"},
        BadInput{"--update --derivative filtered --tf=-1ms", "--tf"},
        BadInput{"--update --derivative filtered", "--tf"},
        BadInput{"--update --derivative magic", "--derivative"}, BadInput{"--adc-bits 40", "--adc-bits"},
        BadInput{"--dac-bits -3", "--dac-bits"}, BadInput{"--dac-delay 5ms --frame 1ms", "--dac-delay"},
        BadInput{"--no-sample-hold --conversion-time 1ms --frame 1ms", "--conversion-time"},
        BadInput{"--integrator rk4", "--integrator"}, BadInput{"--solver euler", "--solver"},
        BadInput{"--rtol 0", "--rtol"}, BadInput{"--clock sundial", "--clock"},
        BadInput{"--input sine", "--input-freq"},
        BadInput{"--table /nonexistent/F.csv", "/nonexistent/F.csv"},
        BadInput{"--table " + data + "/cli/empty.csv", "empty.csv"},
        BadInput{"--table " + data + "/cli/nonmonotonic.csv", "nonmonotonic.csv:4"},
        BadInput{"--loop " + data + "/cli/malformed.json", "malformed.json:4"},
        BadInput{"--loop /nonexistent/loop.json", "/nonexistent/loop.json"},
        BadInput{"--zeta abc", "--zeta"}));

TEST(Cli, DefaultRunPrintsASummaryAndSucceeds) {
  const auto r = run_cli("--frame 1.6ms --update --duration 1s");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("625 frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("rate updating: analog derivative, h = 0.0024 s"), std::string::npos) << r.out;
}

TEST(Cli, CsvHasTheDocumentedColumnsAndOneRowPerFrame) {
  const std::string path = ::testing::TempDir() + "/frames.csv";
  const auto r = run_cli("--clock virtual --frame 10ms --duration 1s --update --csv " + path + " -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  const std::string csv = slurp(path);
  const std::string header = csv.substr(0, csv.find('\n'));
  EXPECT_EQ(header, "frame,t,x,xdot,x_raw,x_adc,x_upd,xdot_raw,xdot_adc,xdot_upd,F,dac");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 100);
  EXPECT_NE(csv.find("\n0,0,1,0,1,1,"), std::string::npos);  // x(0) = 1, sampled as is
}

TEST(Cli, JsonSummaryHasStableKeys) {
  const auto r = run_cli("--frame 1ms --duration 0.5s --integrator exact --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* k : {"frame_s", "a", "zeta", "update", "horizon_s", "derivative", "tf_s", "sample_hold",
                        "conversion_time_s", "dac_delay_s", "integrator", "solver", "rtol", "atol"})
    EXPECT_TRUE(j["config"].contains(k)) << k;
  for (const char* k : {"frames", "wall_s", "frames_per_s", "cvode_steps", "rhs_evals"})
    EXPECT_TRUE(j["run"].contains(k)) << k;
  for (const char* k : {"measured", "theory", "timing", "lcm"}) EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_EQ(j["run"]["frames"], 500);
  EXPECT_DOUBLE_EQ(j["config"]["frame_s"].get<double>(), 1e-3);
  EXPECT_EQ(j["config"]["integrator"], "exact");
}

TEST(Cli, HelpShowsExamplesAndExitsZero) {
  const auto r = run_cli("--help");
  EXPECT_EQ(r.code, 0);
  EXPECT_NE(r.out.find("Examples:"), std::string::npos);
  EXPECT_NE(r.out.find("--frame"), std::string::npos);
}

TEST(Cli, DivergentLoopStopsWithExitOneAndKeepsTheFramesSoFar) {
  const std::string path = ::testing::TempDir() + "/diverge.csv";
  // aT = 2.5 without updating is far past the stability limit: the loop blows up.
  const auto r =
      run_cli("--clock virtual --frame 0.4s --duration 2000s --integrator exact --csv " + path + " -q");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("diverged"), std::string::npos) << r.err;
  const std::string csv = slurp(path);
  EXPECT_GT(std::count(csv.begin(), csv.end(), '\n'), 10);
}

TEST(Cli, UserTableDrivesTheBuiltinLoop) {
  const auto r = run_cli("--clock virtual --table " + data + "/cli/F-linear.csv --duration 1s --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["config"]["functions"][0]["name"], "F");
}

}  // namespace

namespace {

// theory runs nothing: a slow loop (a = 0.01 rad/s) at aT 0.2 has a 20 s frame, longer
// than the default 10 s run, and is still analysed; run keeps refusing it.
TEST(Cli, TheoryAcceptsAFrameLongerThanTheDefaultRun) {
  const auto t = run_cli("theory --a 0.01 --zeta 0.2 --aT 0.2 --json - -q");
  ASSERT_EQ(t.code, 0) << t.err;
  const auto j = nlohmann::json::parse(t.out);
  EXPECT_DOUBLE_EQ(j["config"]["frame_s"].get<double>(), 20.0);
  // Same figures as the same aT at a = 1 rad/s (the theory depends on aT only).
  const auto u = run_cli("theory --a 1 --zeta 0.2 --aT 0.2 --json - -q");
  ASSERT_EQ(u.code, 0) << u.err;
  EXPECT_NEAR(j["theory"]["exact"]["zeta_hat"].get<double>(),
              nlohmann::json::parse(u.out)["theory"]["exact"]["zeta_hat"].get<double>(), 1e-9);
  const auto r = run_cli("run --clock virtual --no-lcm --a 0.01 --zeta 0.2 --aT 0.2 -q");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("longer than the run"), std::string::npos) << r.err;
}

}  // namespace
