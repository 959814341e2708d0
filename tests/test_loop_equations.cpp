// Loop files with "equations": strict keys, expression errors, a nonlinear loop against a
// brute-force simulation written here, and the failure of an equation in a run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"

using namespace hybridsim;
using nlohmann::json;

namespace {

// A pendulum whose spring is digital and tabulated in degrees: th' = w,
// w' = -c w - g sin(th) + K, K = table(th in degrees) = -k th_deg, with the channel
// reading the angle in degrees through an expression.
json pendulum() {
  json table = {{"name", "K"},
                {"inputs", json::array({"thdeg"})},
                {"breakpoints", json::array({json::array({-90, -45, 0, 30, 90})})},
                // Not linear: the slopes differ per cell, so the brute force must interpolate.
                {"values", json::array({40, 18, 0, -9, -40})},
                {"extrapolation", "linear"}};
  return {{"name", "pendulum"},
          {"states", {{{"name", "th"}, {"initial", 0.6}}, {{"name", "w"}, {"initial", 0.0}}}},
          {"parameters", {{"c", 0.3}, {"g", 9.81}}},
          {"equations", {{"th", "w"}, {"w", "-c*w - g*sin(th) + K"}}},
          {"channels", {{{"name", "thdeg"}, {"reads", "180/_pi*th"}}}},
          {"functions", {{{"name", "K"}, {"table", table}}}}};
}

LoopSpec load_valid(const json& j) {
  LoopSpec s = make_builtin_loop({});
  s.timing.frame_s = 0.01;
  s.timing.duration_s = 2;
  loop_from_json(j, "loop.json", ".", s);
  validate(s);
  return s;
}

std::string load_error(const json& j) {
  try {
    load_valid(j);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

double interp(const std::vector<double>& bp, const std::vector<double>& v, double x) {
  std::size_t i = 0;
  while (i + 2 < bp.size() && x > bp[i + 1]) ++i;
  return v[i] + (v[i + 1] - v[i]) * (x - bp[i]) / (bp[i + 1] - bp[i]);
}

// The hybrid loop by hand: the sample at nT, the table, the DAC from nT + T (one frame's
// delay) to nT + 2T, the analog side by RK4 with 400 steps a frame.
std::vector<double> brute_force_pendulum(double T, int frames) {
  const std::vector<double> bp{-90, -45, 0, 30, 90}, vals{40, 18, 0, -9, -40};
  const double c = 0.3, g = 9.81, pi = std::acos(-1.0);
  double th = 0.6, w = 0, u = 0, next_u = 0;
  std::vector<double> out;
  const int sub = 400;
  const double h = T / sub;
  auto f = [&](double a, double b, double& da, double& db) {
    da = b;
    db = -c * b - g * std::sin(a) + u;
  };
  for (int n = 0; n < frames; ++n) {
    out.push_back(th);
    u = next_u;  // the previous frame's result reaches the DAC at this frame's clock
    next_u = interp(bp, vals, 180 / pi * th);
    for (int k = 0; k < sub; ++k) {
      double a1, b1, a2, b2, a3, b3, a4, b4;
      f(th, w, a1, b1);
      f(th + h / 2 * a1, w + h / 2 * b1, a2, b2);
      f(th + h / 2 * a2, w + h / 2 * b2, a3, b3);
      f(th + h * a3, w + h * b3, a4, b4);
      th += h / 6 * (a1 + 2 * a2 + 2 * a3 + a4);
      w += h / 6 * (b1 + 2 * b2 + 2 * b3 + b4);
    }
  }
  return out;
}

struct Th final : FrameSink {
  std::vector<double> x;
  void on_frame(const FrameRecord& r) override { x.push_back(r.state[0]); }
};

}  // namespace

TEST(LoopEquations, APendulumWithADigitalSpringMatchesABruteForceSimulation) {
  const LoopSpec s = load_valid(pendulum());
  ASSERT_TRUE(s.patch.equations);
  Th th;
  Emulator em(s);
  const auto r = em.run(&th);
  ASSERT_TRUE(r.completed) << r.error;
  const auto ref = brute_force_pendulum(s.frame(), static_cast<int>(th.x.size()));
  ASSERT_EQ(th.x.size(), 200u);
  double worst = 0;
  for (std::size_t i = 0; i < ref.size(); ++i) worst = std::max(worst, std::abs(th.x[i] - ref[i]));
  EXPECT_LT(worst, 1e-7);
  // Large swings: the nonlinearity (sin, the table's cells) is exercised, not a small-angle line.
  EXPECT_GT(*std::max_element(ref.begin(), ref.end()), 0.5);
  EXPECT_LT(*std::min_element(ref.begin(), ref.end()), -0.2);
}

TEST(LoopEquations, EveryDocumentedFunctionEvaluates) {
  // One state per function, x' = expression at x = 0.5: CVODE integrates constants exactly.
  const std::vector<std::pair<std::string, double>> cases = {
      {"sin(p)", std::sin(0.5)},   {"cos(p)", std::cos(0.5)},
      {"tan(p)", std::tan(0.5)},   {"atan2(p, 2)", std::atan2(0.5, 2)},
      {"exp(p)", std::exp(0.5)},   {"log(p)", std::log(0.5)},
      {"sqrt(p)", std::sqrt(0.5)}, {"abs(-p)", 0.5},
      {"min(p, 0.25)", 0.25},      {"max(p, 0.25)", 0.5},
      {"pow(p, 3)", 0.125},        {"p^2 - p/4 + 2*p", 1.125}};
  for (const auto& [expr, value] : cases) {
    json j = pendulum();
    j["parameters"]["p"] = 0.5;
    j["equations"]["th"] = expr;
    j["equations"]["w"] = "0*K";
    LoopSpec s = load_valid(j);
    s.timing.duration_s = 0.1;
    Th th;
    Emulator em(s);
    ASSERT_TRUE(em.run(&th).completed) << expr;
    // th(nT) = 0.6 + value n T.
    const double t = static_cast<double>(th.x.size() - 1) * s.frame();
    EXPECT_NEAR(th.x.back(), 0.6 + value * t, 1e-9) << expr;
  }
}

TEST(LoopEquations, UnknownKeysAreErrorsNamingThePathAndTheNearestKey) {
  struct Case {
    std::function<void(json&)> edit;
    std::string expect;
  };
  const std::vector<Case> cases = {
      {[](json& j) { j["chanels"] = j["channels"]; },
       "loop.json: chanels: unknown key (did you mean 'channels'?)"},
      {[](json& j) { j["states"][1]["inital"] = 1; },
       "loop.json: states[1].inital: unknown key (did you mean 'initial'?)"},
      {[](json& j) { j["channels"][0]["raeds"] = "th"; },
       "loop.json: channels[0].raeds: unknown key (did you mean 'reads'?)"},
      {[](json& j) { j["functions"][0]["tabel"] = 1; },
       "loop.json: functions[0].tabel: unknown key (did you mean 'table'?)"},
      {[](json& j) { j["functions"][0]["table"]["inptus"] = 1; },
       "unknown key 'inptus' (did you mean 'inputs'?)"},
      {[](json& j) {
         j["trim"] = {{"zreo", json::array({"w"})}};
       },
       "loop.json: trim.zreo: unknown key (did you mean 'zero'?)"},
      {[](json& j) { j["equations"]["ww"] = "0"; },
       "loop.json: equations.ww: no such state (did you mean 'w'?)"},
      {[](json& j) { j["Equations"] = j["equations"]; },
       "loop.json: Equations: unknown key (did you mean 'equations'?)"},
  };
  for (const auto& c : cases) {
    json j = pendulum();
    c.edit(j);
    EXPECT_NE(load_error(j).find(c.expect), std::string::npos) << load_error(j);
  }
  // Nothing near: no suggestion, the list of keys instead.
  json j = pendulum();
  j["zzzzzzzz"] = 1;
  const std::string e = load_error(j);
  EXPECT_NE(e.find("zzzzzzzz: unknown key; expected one of: name"), std::string::npos) << e;
  // The linear form is just as strict, down to a gain's state.
  json lin = {{"states", {{{"name", "x"}, {"initial", 1}}, {{"name", "v"}}}},
              {"A", {{0, 1}, {0, 0}}},
              {"channels", {{{"name", "x"}, {"state", "x"}}}},
              {"functions",
               {{{"dac", {{"vv", -1}}},
                 {"table",
                  {{"inputs", json::array({"x"})},
                   {"breakpoints", json::array({json::array({-1, 1})})},
                   {"values", json::array({-1, 1})}}}}}}};
  EXPECT_NE(load_error(lin).find("functions[0].dac.vv: no such state (did you mean 'v'?)"), std::string::npos)
      << load_error(lin);
  lin["functions"][0]["dac"] = {{"v", -1}};
  EXPECT_EQ(load_error(lin), "(no error)");
  lin["inptu"] = {{"v", 1}};
  EXPECT_NE(load_error(lin).find("inptu: unknown key (did you mean 'input'?)"), std::string::npos)
      << load_error(lin);
}

TEST(LoopEquations, ExpressionErrorsNameTheKeyAndTheCharacter) {
  struct Case {
    std::string key, expr, expect;
  };
  const std::vector<Case> cases = {
      {"w", "-c*w - gg*sin(th) + K",
       "loop.json: equations.w: unknown name 'gg' (did you mean 'g'?) at character 8"},
      {"w", "-c*w +* th",
       "loop.json: equations.w: Unexpected operator \"*\" found at character 7 of \"-c*w +* th\""},
      {"th", "sin(w", "loop.json: equations.th: Missing parenthesis"},
      {"th", "w, w", "loop.json: equations.th: \"w, w\" gives 2 values"},
  };
  for (const auto& c : cases) {
    json j = pendulum();
    j["equations"][c.key] = c.expr;
    EXPECT_NE(load_error(j).find(c.expect), std::string::npos) << load_error(j);
  }
  json j = pendulum();
  j["channels"][0]["reads"] = "K + th";  // an ADC reads analog variables, not a DAC
  EXPECT_NE(load_error(j).find("channels[0].reads: unknown name 'K'"), std::string::npos) << load_error(j);
  j = pendulum();
  j["equations"].erase("w");
  EXPECT_NE(load_error(j).find("equations: missing the equation of state 'w'"), std::string::npos);
  j = pendulum();
  j["parameters"]["sin"] = 1;
  EXPECT_NE(load_error(j).find("parameters.sin: 'sin' is a built-in function"), std::string::npos)
      << load_error(j);
  j = pendulum();
  j["parameters"]["th"] = 1;
  EXPECT_NE(load_error(j).find("parameters.th: 'th' is already the name"), std::string::npos)
      << load_error(j);
  j = pendulum();
  j["parameters"]["c"] = "0.3";
  EXPECT_NE(load_error(j).find("parameters.c: expected a number"), std::string::npos) << load_error(j);
  j = pendulum();
  j["A"] = {{0, 1}, {0, 0}};
  EXPECT_NE(load_error(j).find("give \"equations\" or \"A\", not both"), std::string::npos) << load_error(j);
  j = pendulum();
  j["functions"][0].erase("name");
  EXPECT_NE(load_error(j).find("functions[0]: missing \"name\""), std::string::npos) << load_error(j);
}

TEST(LoopEquations, TheExactIntegratorIsRefusedForEquations) {
  LoopSpec s = load_valid(pendulum());
  s.solver.integrator = SolverSpec::Integrator::Exact;
  try {
    validate(s);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--integrator: exact needs a linear patch"), std::string::npos);
  }
}

TEST(LoopEquations, ANaNInARunIsARunErrorNamingTheFrameTheEquationAndTheValues) {
  json j = pendulum();
  // th crosses 0 going down near t = 0.4 s: log of a negative number is NaN.
  j["equations"]["th"] = "w + 0*log(th)";
  LoopSpec s = load_valid(j);
  Th th;
  Emulator em(s);
  const auto r = em.run(&th);
  EXPECT_FALSE(r.completed);
  EXPECT_NE(r.error.find("loop.json: equations.th = "), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("nan at t = "), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("(frame "), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("th = -"), std::string::npos) << r.error;
  EXPECT_NE(r.error.find("K = "), std::string::npos) << r.error;
  EXPECT_GT(th.x.size(), 10u);
  EXPECT_LT(th.x.size(), 200u);
  // Division by zero: inf.
  j = pendulum();
  j["equations"]["th"] = "w + 1/(th - th)";
  s = load_valid(j);
  Emulator em2(s);
  const auto r2 = em2.run(nullptr);
  EXPECT_FALSE(r2.completed);
  EXPECT_NE(r2.error.find("equations.th = inf"), std::string::npos) << r2.error;
  EXPECT_NE(r2.error.find("(frame 0)"), std::string::npos) << r2.error;
}

namespace {

// The paper's loop with its analog side written as equations: x' = xdot, xdot' = -F + f.
LoopSpec paper_loop_as_equations(LoopSpec s) {
  auto eq = std::make_shared<EquationModel>();
  eq->origin = "paper loop as equations";
  eq->states = {"x", "xdot"};
  eq->dacs = {"F"};
  eq->rhs = {"xdot", "-F + f"};
  eq->rhs_where = {"equations.x", "equations.xdot"};
  eq->channels = {"", ""};
  s.patch.equations = eq;
  return s;
}

struct States final : FrameSink {
  std::vector<double> x;
  void on_frame(const FrameRecord& r) override { x.insert(x.end(), r.state, r.state + 2); }
};

}  // namespace

TEST(LoopEquations, ThePaperLoopAsEquationsAgreesWithTheLinearPatchFrameByFrame) {
  for (const bool update : {false, true}) {
    for (const Derivative d : {Derivative::Analog, Derivative::Filtered, Derivative::Digital}) {
      if (!update && d != Derivative::Analog) continue;
      for (const double aT : {0.01, 0.1, 0.3}) {
        LoopSpec lin = make_builtin_loop({});
        lin.timing.frame_s = aT / lin.a;
        lin.timing.duration_s = 2000 * lin.timing.frame_s;
        lin.update.enabled = update;
        lin.update.derivative = d;
        if (d == Derivative::Filtered) lin.update.tf_s = lin.timing.frame_s / 4;
        lin.input.kind = InputSpec::Kind::Step;
        lin.input.amplitude = 0.3;
        const LoopSpec eq = paper_loop_as_equations(lin);
        States a, b;
        ASSERT_TRUE(Emulator(lin).run(&a).completed);
        ASSERT_TRUE(Emulator(eq).run(&b).completed);
        ASSERT_EQ(a.x.size(), 4000u);
        double worst = 0;
        for (std::size_t i = 0; i < a.x.size(); ++i) worst = std::max(worst, std::abs(a.x[i] - b.x[i]));
        EXPECT_LE(worst, 1e-9) << "update " << update << " " << to_string(d) << " aT " << aT;
      }
    }
  }
}

namespace {

// Found by fuzz_loop_file: a 120-character parameter name passed the name check and made
// muparser throw (uncaught) when the equations were bound.
TEST(LoopEquations, ANameTooLongForTheParserIsAnInputError) {
  json j = pendulum();
  const std::string longname(120, 'Z');
  j["parameters"][longname] = 1.0;
  const std::string e = load_error(j);
  EXPECT_NE(e.find("loop.json: parameters." + longname + ": '" + std::string(20, 'Z') + "...'"),
            std::string::npos)
      << e;
  EXPECT_NE(e.find("120 characters long; names in equations have at most 64"), std::string::npos) << e;
  // 64 is accepted.
  json k = pendulum();
  k["parameters"][std::string(64, 'Z')] = 1.0;
  EXPECT_EQ(load_error(k), "(no error)");
}

}  // namespace
