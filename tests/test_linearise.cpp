// Trim and linearisation of loops with equations: the Jacobian against the analytic one,
// the trim against equilibria solved here by hand, the refusals, and the linear loop's
// run against the nonlinear loop's at small amplitude.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/linearise.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "hybridsim/theory/theory.hpp"
#include "error_of.hpp"

using namespace hybridsim;
using nlohmann::json;

namespace {

const std::vector<double> kBp{-90, -45, 0, 30, 90}, kVals{40, 18, 3, -9, -40};

double table(double deg) {
  std::size_t i = 0;
  while (i + 2 < kBp.size() && deg > kBp[i + 1]) ++i;
  return kVals[i] + (kVals[i + 1] - kVals[i]) * (deg - kBp[i]) / (kBp[i + 1] - kBp[i]);
}
double slope(double deg) {
  std::size_t i = 0;
  while (i + 2 < kBp.size() && deg >= kBp[i + 1]) ++i;
  return (kVals[i + 1] - kVals[i]) / (kBp[i + 1] - kBp[i]);
}

// th' = w, w' = -c w - g sin(th) + K cos(th) + d + f th, K = table(th in degrees).
json loop() {
  json t = {{"name", "K"},
            {"inputs", json::array({"thdeg"})},
            {"breakpoints", json::array({kBp})},
            {"values", kVals},
            {"extrapolation", "linear"}};
  return {{"states", {{{"name", "th"}, {"initial", 0.1}}, {{"name", "w"}, {"initial", 0.0}}}},
          {"parameters", {{"c", 0.7}, {"g", 9.81}, {"d", 0.0}}},
          {"equations", {{"th", "w"}, {"w", "-c*w - g*sin(th) + K*cos(th) + d + f*th"}}},
          {"channels", {{{"name", "thdeg"}, {"reads", "180/_pi*th"}}, {{"name", "w"}, {"state", "w"}}}},
          {"functions", {{{"name", "K"}, {"table", t}}}}};
}

LoopSpec load_loop(const json& j) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = 0.01;
  s.timing.duration_s = 3;
  loop_from_json(j, "loop.json", ".", s);
  return s;
}

// g sin(th) = K(th) cos(th) by bisection on [lo, hi] (a sign change there).
double equilibrium(double lo, double hi) {
  auto r = [](double th) { return -9.81 * std::sin(th) + table(180 / std::numbers::pi * th) * std::cos(th); };
  for (int i = 0; i < 200; ++i) {
    const double mid = (lo + hi) / 2;
    (r(lo) * r(mid) <= 0 ? hi : lo) = mid;
  }
  return (lo + hi) / 2;
}

}  // namespace

TEST(Linearise, TheJacobianMatchesTheAnalyticOneAcrossOperatingPoints) {
  const LoopSpec s = load_loop(loop());
  for (double th0 : {-1.2, -0.4, 0.05, 0.3, 1.1}) {
    for (double w0 : {-2.0, 0.0, 1.5}) {
      const OperatingPoint op = operating_point_at(s, {{"th", th0}, {"w", w0}, {"d", 0.25}}, "--op");
      const double deg = 180 / std::numbers::pi * th0, K0 = table(deg);
      ASSERT_NEAR(op.u[0], K0, 1e-10 * std::max(1.0, std::abs(K0)));
      EXPECT_NEAR(op.channels[0], deg, 1e-12);
      EXPECT_NEAR(op.xdot[1], -0.7 * w0 - 9.81 * std::sin(th0) + K0 * std::cos(th0) + 0.25, 1e-12);
      LinearisationReport rep;
      const LoopSpec lin = linearise(s, op, &rep);
      EXPECT_FALSE(lin.patch.equations);
      const double a10 = -9.81 * std::cos(th0) - K0 * std::sin(th0);
      EXPECT_NEAR(lin.patch.A(0, 0), 0, 1e-9);
      EXPECT_NEAR(lin.patch.A(0, 1), 1, 1e-9);
      EXPECT_NEAR(lin.patch.A(1, 0), a10, 1e-8 * std::max(1.0, std::abs(a10)));
      EXPECT_NEAR(lin.patch.A(1, 1), -0.7, 1e-9);
      EXPECT_NEAR(lin.patch.B(0, 0), 0, 1e-9);
      EXPECT_NEAR(lin.patch.B(1, 0), std::cos(th0), 1e-9);
      EXPECT_NEAR(lin.patch.E(0), 0, 1e-9);
      EXPECT_NEAR(lin.patch.E(1), th0, 1e-9);
      // The expression channel's row is its gradient; the state channel keeps its row.
      EXPECT_NEAR(lin.channels[0].row(0), 180 / std::numbers::pi, 1e-7);
      EXPECT_NEAR(lin.channels[0].row(1), 0, 1e-9);
      EXPECT_EQ(lin.channels[1].row(1), 1.0);
      // The table becomes its cell's slope, exact along the whole axis.
      for (double v : {-500.0, -1.0, 0.0, 2.0, 700.0}) {
        const double in[] = {v};
        EXPECT_NEAR(lin.functions[0].table.evaluate(in), slope(deg) * v, 1e-9 * std::max(1.0, std::abs(v)));
      }
      EXPECT_LT(rep.max_relative_error, 1e-6);
      EXPECT_TRUE(rep.warnings.empty());
    }
  }
}

TEST(Linearise, AKinkIsWarnedAbout) {
  json j = loop();
  // A kink 1e-5 from the point: inside 2h but not h, so the two estimates disagree
  // (a kink exactly at the point is symmetric and fools both alike).
  j["equations"]["th"] = "max(w - 1e-5, 0)";
  const LoopSpec s = load_loop(j);
  LinearisationReport rep;
  linearise(s, operating_point_at(s, {{"w", 0.0}}, "--op"), &rep);
  ASSERT_FALSE(rep.warnings.empty());
  EXPECT_NE(rep.warnings[0].find("d th'/d w"), std::string::npos) << rep.warnings[0];
}

TEST(Linearise, TheTrimFindsTheHandSolvedEquilibrium) {
  // Every state held still, solved for by every state: w = 0, g sin th = K(th) cos th.
  LoopSpec s = load_loop(loop());
  const OperatingPoint op = trim(s);
  EXPECT_EQ(op.how, "trim");
  const double th = equilibrium(0.0, 0.5);
  EXPECT_NEAR(op.x[0], th, 1e-10);
  EXPECT_NEAR(op.x[1], 0, 1e-12);
  EXPECT_LT(std::abs(op.xdot[1]), 1e-9);
  // The other equilibrium further out, from a start near it (the table's slope differs there).
  s.patch.states[0].initial = -1.8;
  EXPECT_NEAR(trim(s).x[0], equilibrium(-2.0, -1.58), 1e-10);
}

TEST(Linearise, TheTrimSolvesForAParameterAtAGivenState) {
  // th held at its initial 0.3 rad: w' = 0 needs d = g sin th - K cos th, w = 0.
  json j = loop();
  j["states"][0]["initial"] = 0.3;
  j["states"][1]["initial"] = 0.2;
  j["trim"] = {
      {"zero", json::array({"th", "w"})}, {"free", json::array({"w", "d"})}, {"perturb", {{"th", 1e-4}}}};
  const LoopSpec s = load_loop(j);
  const OperatingPoint op = default_operating_point(s);
  const double d = 9.81 * std::sin(0.3) - table(180 / std::numbers::pi * 0.3) * std::cos(0.3);
  EXPECT_NEAR(op.params[1], d, 1e-10);  // parameters by name: c, d, g
  EXPECT_EQ(op.x[0], 0.3);
  EXPECT_NEAR(op.x[1], 0, 1e-12);
  // The run starts at the trim plus the perturbation, with the trimmed parameter.
  const LoopSpec at = at_operating_point(s, op);
  EXPECT_NEAR(at.patch.states[0].initial, 0.3 + 1e-4, 1e-15);
  EXPECT_EQ(at.patch.equations->parameters[1].first, "d");
  EXPECT_NEAR(at.patch.equations->parameters[1].second, d, 1e-10);
}

TEST(Linearise, TheLinearLoopRunsLikeTheNonlinearOneAtSmallAmplitude) {
  json j = loop();
  j["trim"] = {{"perturb", {{"th", 1e-5}}}};
  LoopSpec s = load_loop(j);
  s.update.enabled = true;  // the updating path (v + h v') of an expression channel too
  const OperatingPoint op = trim(s);
  const LoopSpec lin = linearise(s, op);
  const LoopSpec non = at_operating_point(s, op);
  struct Rec final : FrameSink {
    std::vector<double> th;
    void on_frame(const FrameRecord& r) override { th.push_back(r.state[0]); }
  } a, b;
  Emulator ea(non), eb(lin);
  ASSERT_TRUE(ea.run(&a).completed);
  ASSERT_TRUE(eb.run(&b).completed);
  ASSERT_EQ(a.th.size(), b.th.size());
  double worst = 0, amp = 0;
  for (std::size_t i = 0; i < a.th.size(); ++i) {
    worst = std::max(worst, std::abs((a.th[i] - op.x[0]) - b.th[i]));
    amp = std::max(amp, std::abs(b.th[i]));
  }
  // Second order in the amplitude: the error is ~amplitude^2, far below 1e-4 of it.
  EXPECT_LT(worst / amp, 1e-4) << worst << " of " << amp;
  // And the theory of the linear loop predicts a stable, oscillatory mode.
  const TheoryResult t = analyze(lin);
  EXPECT_TRUE(t.stable);
  EXPECT_EQ(t.ideal_roots.size(), 2u);
}

TEST(Linearise, TrimFailuresAreClearErrors) {
  json j = loop();
  j["trim"] = {{"zero", json::array({"th", "w"})},
               {"free", json::array({"c", "w"})}};  // c moves nothing at w = 0
  const LoopSpec singular = load_loop(j);
  EXPECT_NE(error_of([&] { trim(singular); }).find("trim: the Jacobian of x' = 0 is singular"),
            std::string::npos)
      << error_of([&] { trim(singular); });
  j = loop();
  j["equations"]["w"] = "exp(th) + 1 + 0*K";  // w' > 0 everywhere: no equilibrium
  const LoopSpec none = load_loop(j);
  const std::string e = error_of([&] { trim(none); });
  // Newton runs off to th -> -inf, where exp(th) vanishes and the Jacobian with it.
  EXPECT_EQ(e.rfind("trim: ", 0), 0u) << e;
  EXPECT_NE(e.find("th = "), std::string::npos) << e;
  EXPECT_NE(error_of([&] {
              operating_point_at(load_loop(loop()), {{"omega", 1}}, "--op");
            }).find("--op: 'omega' is not a state or parameter of the loop (names: th w c d g)"),
            std::string::npos);
  LoopSpec linear = make_builtin_loop({});
  EXPECT_NE(error_of([&] { trim(linear); }).find("only a loop with \"equations\" has a trim"),
            std::string::npos);
}

TEST(Linearise, TheF16PitchExampleTrimsAndRunsLikeItsLinearisation) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = 0.01;
  s.timing.duration_s = 10;
  load_loop_file(std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples/f16-pitch.json", s);
  const OperatingPoint op = default_operating_point(s);
  // Level flight's neighbourhood at 500 ft/s: a few degrees of alpha, a small elevator.
  EXPECT_GT(op.x[0], 1 * std::numbers::pi / 180);
  EXPECT_LT(op.x[0], 4 * std::numbers::pi / 180);
  EXPECT_NEAR(op.x[1], 0, 1e-12);
  for (double v : op.xdot) EXPECT_LT(std::abs(v), 1e-9);
  // The trimmed elevator holds the pitching moment at zero: Cm(alpha, el) + ... = 0.
  std::size_t el = 0;
  while (s.patch.equations->parameters[el].first != "el") ++el;
  EXPECT_NEAR(op.x[3], op.params[el], 1e-9);  // de = el: the actuator at rest
  EXPECT_LT(std::abs(op.params[el]), 5.0);    // degrees
  LinearisationReport rep;
  const LoopSpec lin = linearise(s, op, &rep);
  EXPECT_TRUE(rep.warnings.empty());
  const TheoryResult t = analyze(lin);
  EXPECT_TRUE(t.stable);
  EXPECT_TRUE(t.oscillatory);  // the short-period pair
  // A small alpha disturbance: the nonlinear loop against its linearisation, both run.
  for (const double d : {1e-4, 1e-3, 1e-2, 3e-2, 1e-1}) {
    LoopSpec pert = s;
    pert.trim.perturb = {{"alpha", d}};
    const LoopSpec non = at_operating_point(pert, op), l = linearise(pert, op);
    struct Rec final : FrameSink {
      std::vector<double> a;
      void on_frame(const FrameRecord& r) override { a.push_back(r.state[0]); }
    } a, b;
    ASSERT_TRUE(Emulator(non).run(&a).completed);
    ASSERT_TRUE(Emulator(l).run(&b).completed);
    double worst = 0;
    for (std::size_t i = 0; i < a.a.size(); ++i)
      worst = std::max(worst, std::abs((a.a[i] - op.x[0]) - b.a[i]));
    std::printf("f16: alpha disturbance %g rad: max |nonlinear - linear| / disturbance = %.3g\n", d,
                worst / d);
    if (d <= 1e-3) EXPECT_LT(worst / d, 1e-4);
    // 0.1 rad takes alpha past the tables' 5 deg breakpoint: the other cell's slopes show.
    if (d == 1e-1) EXPECT_GT(worst / d, 1e-2);
  }
}
