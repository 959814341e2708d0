// A loop with equations runs from its operating point and is measured against the theory
// of its linearisation there; require and sweep --loop answer for that linearisation.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"

namespace {

const std::string kF16 = std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples/f16-pitch.json";

TEST(RunEquations, F16RunsFromItsTrimAndMatchesTheLinearisedTheory) {
  // trim.perturb puts alpha 0.01 rad off the trim: the run's response is that deviation,
  // and the nonlinear loop differs from its linearisation by ~2e-4 of it (docs/loop-file.md).
  const auto r =
      run_cli("run --loop " + kF16 + " --frame 10ms --duration 20s --clock virtual --no-lcm --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  const auto& m = j["measured"];
  ASSERT_TRUE(m["ok"].get<bool>()) << m.dump();
  EXPECT_FALSE(m["divergent"].get<bool>());
  const auto& t = j["theory"]["exact"];
  EXPECT_TRUE(t["stable"].get<bool>());
  // The measured mode is the short period (sigma, omega of the linearised loop's hybrid root).
  ASSERT_TRUE(m["oscillatory"].get<bool>()) << m.dump();
  EXPECT_NEAR(m["zeta_hat"].get<double>() / t["zeta_hat"].get<double>(), 1.0, 2e-3) << j.dump();
  EXPECT_NEAR(m["freq_ratio"].get<double>() / t["freq_ratio"].get<double>(), 1.0, 2e-3) << j.dump();
}

TEST(RunEquations, RequireAndSweepAnswerForTheLinearisation) {
  // The short period (mode 2) without updating: its largest frame for a 1% bound, at
  // which theory --loop (the linearisation at the trim) shows the frequency 1% off.
  const auto req = run_cli("require --loop " + kF16 + " --mode 2 --mechanisms none --json - -q");
  ASSERT_EQ(req.code, 0) << req.err;
  const auto rj = nlohmann::json::parse(req.out);
  const auto& none = rj["modes"].at(0)["mechanisms"].at(0);
  ASSERT_TRUE(none["found"].get<bool>()) << rj.dump();
  const double T = none["max_frame_s"].get<double>();
  EXPECT_GT(T, 1e-3);
  EXPECT_LT(T, 50e-3);
  char frame[64];
  std::snprintf(frame, sizeof frame, "%.17gs", T);
  const auto th = run_cli("theory --loop " + kF16 + " --frame " + frame + " --json - -q");
  ASSERT_EQ(th.code, 0) << th.err;
  const auto tj = nlohmann::json::parse(th.out);
  const auto& sp = tj["modes"].at(0);
  const double w = sp["continuous"]["omega"].get<double>(), w_hat = sp["hybrid"]["omega"].get<double>();
  EXPECT_NEAR(std::abs(w_hat / w - 1), 0.01, 1e-6) << tj["modes"].dump();
  const auto sw = run_cli("sweep --loop " + kF16 + " --frame 5ms,10ms,20ms --json - -q");
  ASSERT_EQ(sw.code, 0) << sw.err;
}

}  // namespace
