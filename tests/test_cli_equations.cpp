// `hybridsim theory --loop` on a loop with equations: the trim, --op with angles, the JSON,
// and the refusals, end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"

namespace {

const std::string kF16 = std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples/f16-pitch.json";

}  // namespace

TEST(CliEquations, TheoryTrimsTheF16LoopAndShowsItsModes) {
  const CliResult r = run_cli("theory --loop " + kF16 + " --frame 10ms --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["operating_point"]["how"], "trim");
  const double alpha = j["operating_point"]["states"]["alpha"];
  EXPECT_GT(alpha, 0.01);
  EXPECT_LT(alpha, 0.08);
  for (const auto& [name, v] : j["operating_point"]["xdot"].items())
    EXPECT_LT(std::abs(v.get<double>()), 1e-9) << name;
  // The actuator's row: de' = (el + f - de) / tact, exactly linear.
  EXPECT_NEAR(j["linearisation"]["A"][3][3].get<double>(), -1 / 0.0495, 1e-6);
  EXPECT_NEAR(j["linearisation"]["E"][3][0].get<double>(), 1 / 0.0495, 1e-6);
  EXPECT_NEAR(j["linearisation"]["channels"]["alpha"][0].get<double>(), 180 / std::acos(-1.0), 1e-6);
  // One mode per conjugate pair or real root of the 4 states: the short period and 2 real.
  ASSERT_EQ(j["modes"].size(), 3u);
  EXPECT_GT(j["modes"][0]["continuous"]["omega"].get<double>(), 1.0);
  // The human-readable output goes to stderr with --json -.
  EXPECT_NE(r.err.find("operating point (trim, "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("modes: continuous (T -> 0) beside the hybrid loop's"), std::string::npos) << r.err;
}

TEST(CliEquations, OpTakesDegreesAndRefusesUnknownNames) {
  CliResult r = run_cli("theory --loop " + kF16 + " --op alpha=2deg,el=-2,de=-2 --json -");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["operating_point"]["how"], "given");
  EXPECT_NEAR(j["operating_point"]["states"]["alpha"].get<double>(), 2 * std::acos(-1.0) / 180, 1e-15);
  r = run_cli("theory --loop " + kF16 + " --op beta=1");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--op: 'beta' is not a state or parameter of the loop"), std::string::npos) << r.err;
  r = run_cli("theory --loop " + kF16 + " --op alpha=2dg");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--op alpha: '2dg'"), std::string::npos) << r.err;
  r = run_cli("theory --loop " + kF16 + " --op alpha");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--op: 'alpha' is not NAME=VALUE"), std::string::npos) << r.err;
  r = run_cli("run --loop " + kF16 + " --integrator exact --clock virtual --no-lcm");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--integrator: exact needs a linear patch"), std::string::npos) << r.err;
}
