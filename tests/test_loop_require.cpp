// Frame-rate requirements for any loop (require --loop): the paper's loop as a loop file
// gives the built-in search's answers; two uncoupled paper loops give each single loop's
// answer scaled by its a; a coupled 4-state loop's modes against its eigenvalues computed
// here, each answer's crossing checked from the roots nearest e^{sT}.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "cli_runner.hpp"
#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "loop_files.hpp"

using namespace hybridsim;

namespace {

LoopSpec load(const nlohmann::json& j, const std::string& name) {
  LoopSpec s = make_builtin_loop({});
  load_loop_file(test_loops::write(j, name), s);
  return s;
}

const LoopModeAnswer& answer(const LoopFrameRate& r, int mode, Mechanism m) {
  for (const auto& a : r.answers)
    if (a.mode == mode && a.mechanism == m) return a;
  throw std::runtime_error("answer missing");
}

}  // namespace

// The generic path (continuous modes from an eigen solve, roots tracked by continuation,
// T in seconds) against the built-in one (a and zeta named, principal root nearest e^{sT},
// aT): the same first crossing, the same limiting error, the same stability limit.
TEST(LoopRequire, PaperLoopAsAFileGivesTheBuiltinAnswers) {
  const double a = 2 * M_PI;
  for (double zeta : {0.05, 0.2, 0.5, 0.8}) {
    for (auto kind : {DampingErrorKind::Relative, DampingErrorKind::Absolute}) {
      FrameRateQuery bq;
      bq.a = a;
      bq.zeta = zeta;
      bq.damping = kind;
      const auto builtin = required_frame_rate(bq);
      LoopFrameRateQuery lq;
      lq.damping = kind;
      const LoopFrameRate loop = required_frame_rate(load(test_loops::paper_loop(a, zeta), "paper.json"), lq);
      ASSERT_EQ(loop.modes.size(), 1u);
      EXPECT_EQ(loop.modes[0].kind, LoopMode::Kind::Pair);
      EXPECT_NEAR(loop.modes[0].a, a, 1e-12 * a);
      EXPECT_NEAR(loop.modes[0].zeta, zeta, 1e-12);
      for (const auto& b : builtin) {
        const auto& l = answer(loop, 1, b.mechanism);
        SCOPED_TRACE(std::string(to_string(b.mechanism)) + " zeta " + std::to_string(zeta) + " " +
                     to_string(kind));
        ASSERT_EQ(l.found, b.found);
        EXPECT_EQ(l.unbounded, b.unbounded);
        EXPECT_EQ(l.limited_by, b.limited_by);
        if (b.found) {
          EXPECT_NEAR(l.max_aT, b.max_aT, 1e-9 * b.max_aT);
          EXPECT_NEAR(l.max_frame_s, b.max_frame_s, 1e-9 * b.max_frame_s);
          EXPECT_NEAR(l.frames_per_radian, b.frames_per_radian, 1e-9 * b.frames_per_radian);
          EXPECT_NEAR(l.freq_error, b.freq_error, 1e-9);
          EXPECT_NEAR(l.damping_error, b.damping_error, 1e-9);
        }
        if (std::isfinite(b.stability_limit_aT))
          EXPECT_NEAR(l.stability_limit_frame_s, b.stability_limit_frame_s, 1e-9 * b.stability_limit_frame_s);
        else
          EXPECT_TRUE(std::isnan(l.stability_limit_frame_s));
      }
    }
  }
}

namespace {

// The continuous loop's roots computed here: the patch closed through the linear tables
// (F_k = ka x + kb v feeds v' with -1), no sampling.
std::vector<std::complex<double>> coupled_roots(const test_loops::Coupled& c) {
  Eigen::Matrix4d M;
  M << 0, 1, 0, 0,                              //
      -c.a1 * c.a1, -2 * c.z1 * c.a1, c.c1, 0,  //
      0, 0, 0, 1,                               //
      c.c2, 0, -c.a2 * c.a2, -2 * c.z2 * c.a2;
  Eigen::EigenSolver<Eigen::Matrix4d> es(M);
  std::vector<std::complex<double>> out;
  for (int i = 0; i < 4; ++i)
    if (es.eigenvalues()[i].imag() > 0) out.push_back(es.eigenvalues()[i]);
  std::sort(out.begin(), out.end(), [](auto x, auto y) { return std::abs(x) < std::abs(y); });
  return out;
}

}  // namespace

// Two uncoupled paper loops in one file: each block's roots are the single loop's at its
// own a, so each mode's requirement is the built-in one (its zeta) scaled by 1 / a, and
// the loop's stability limit is the nearer of the two blocks' limits.
TEST(LoopRequire, BlockDiagonalModesAreTheSingleLoopsScaledByTheirA) {
  test_loops::Coupled c;
  c.a1 = 2 * M_PI * 1.0, c.z1 = 0.2;
  c.a2 = 2 * M_PI * 3.0, c.z2 = 0.5;
  c.c1 = c.c2 = 0;
  for (auto kind : {DampingErrorKind::Relative, DampingErrorKind::Absolute}) {
    LoopFrameRateQuery lq;
    lq.damping = kind;
    const LoopFrameRate loop = required_frame_rate(load(test_loops::coupled_loop(c), "blocks.json"), lq);
    ASSERT_EQ(loop.modes.size(), 2u);
    EXPECT_NEAR(loop.modes[0].a, c.a1, 1e-9 * c.a1);
    EXPECT_NEAR(loop.modes[1].a, c.a2, 1e-9 * c.a2);
    EXPECT_NEAR(loop.modes[0].zeta, c.z1, 1e-9);
    EXPECT_NEAR(loop.modes[1].zeta, c.z2, 1e-9);
    FrameRateQuery q1, q2;
    q1.a = 1, q1.zeta = c.z1, q1.damping = kind;
    q2.a = 1, q2.zeta = c.z2, q2.damping = kind;
    const auto b1 = required_frame_rate(q1), b2 = required_frame_rate(q2);
    for (std::size_t i = 0; i < b1.size(); ++i) {
      SCOPED_TRACE(std::string(to_string(b1[i].mechanism)) + " " + to_string(kind));
      const auto& l1 = answer(loop, 1, b1[i].mechanism);
      const auto& l2 = answer(loop, 2, b2[i].mechanism);
      ASSERT_TRUE(l1.found && l2.found);
      EXPECT_NEAR(l1.max_frame_s, b1[i].max_aT / c.a1, 1e-9 * b1[i].max_aT / c.a1);
      EXPECT_NEAR(l2.max_frame_s, b2[i].max_aT / c.a2, 1e-9 * b2[i].max_aT / c.a2);
      EXPECT_NEAR(l1.max_aT, b1[i].max_aT, 1e-9 * b1[i].max_aT);
      EXPECT_EQ(l1.limited_by, b1[i].limited_by);
      EXPECT_EQ(l2.limited_by, b2[i].limited_by);
      const double limit = std::min(b1[i].stability_limit_aT / c.a1, b2[i].stability_limit_aT / c.a2);
      EXPECT_NEAR(l1.stability_limit_frame_s, limit, 1e-9 * limit);
      EXPECT_NEAR(l2.stability_limit_frame_s, limit, 1e-9 * limit);
    }
  }
}

// A coupled loop: its modes are the eigenvalues of the closed continuous loop computed
// here, and each mode's answer meets the bound just below it and breaks it just above
// (errors recomputed from the theory's roots at those frames, nearest the mode's root).
TEST(LoopRequire, CoupledLoopModesAndTheirCrossings) {
  test_loops::Coupled c;  // 1 Hz and 12 Hz, coupled both ways
  const auto roots = coupled_roots(c);
  const LoopSpec spec = load(test_loops::coupled_loop(c), "coupled.json");
  LoopFrameRateQuery q;
  q.mechanisms = {Mechanism::None, Mechanism::Analog};
  const LoopFrameRate r = required_frame_rate(spec, q);
  ASSERT_EQ(r.modes.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_NEAR(r.modes[k].s.real(), roots[k].real(), 1e-9 * std::abs(roots[k]));
    EXPECT_NEAR(r.modes[k].s.imag(), roots[k].imag(), 1e-9 * std::abs(roots[k]));
  }
  for (const auto& a : r.answers) {
    SCOPED_TRACE("mode " + std::to_string(a.mode) + " " + to_string(a.mechanism));
    ASSERT_TRUE(a.found);
    ASSERT_FALSE(a.unbounded);
    const std::complex<double> s = roots[static_cast<std::size_t>(a.mode - 1)];
    // The largest error at T: of the root nearest e^{sT} (unambiguous this close to the bound).
    auto err = [&](double T) {
      LoopSpec l = spec;
      apply_mechanism(l, T, a.mechanism);
      const TheoryResult t = analyze(l);
      const std::complex<double> want = std::exp(s * T);
      double best = 1e300;
      std::complex<double> z;
      for (const auto& root : t.roots)
        if (std::abs(root.z - want) < best) best = std::abs(root.z - want), z = root.z;
      const double sigma = std::log(std::abs(z)) / T, omega = std::arg(z) / T;
      const double zeta = -s.real() / std::abs(s);
      const double fe = std::abs(omega / s.imag() - 1);
      const double de = std::abs(-sigma / std::abs(s) - zeta) / zeta;
      return std::max(fe, de);
    };
    EXPECT_LE(err(a.max_frame_s * (1 - 1e-6)), q.max_error);
    if (a.limited_by == "stability") {
      // The other mode's roots leave the unit circle first (12 Hz with updating).
      LoopSpec l = spec;
      apply_mechanism(l, a.max_frame_s * (1 + 1e-6), a.mechanism);
      double m = 0;
      for (const auto& root : analyze(l).roots) m = std::max(m, std::abs(root.z));
      EXPECT_GE(m, 1.0);
      EXPECT_NEAR(a.max_frame_s, a.stability_limit_frame_s, 1e-9 * a.max_frame_s);
    } else {
      EXPECT_GT(err(a.max_frame_s * (1 + 1e-6)), q.max_error);
    }
    EXPECT_NEAR(a.max_aT, std::abs(s) * a.max_frame_s, 1e-12 * a.max_aT);
  }
}

TEST(LoopRequire, ModeChoice) {
  EXPECT_TRUE(parse_mode_choice("all", 3, "--mode").empty());
  EXPECT_EQ(parse_mode_choice("2", 3, "--mode"), std::vector<int>{2});
  for (const char* bad : {"0", "4", "x", "1.5", "-1"}) {
    try {
      parse_mode_choice(bad, 3, "--mode");
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("--mode"), std::string::npos) << e.what();
    }
  }
}

TEST(LoopRequireCli, RefusesTheBuiltinLoopsFlagsWithLoop) {
  const std::string f = test_loops::write(test_loops::paper_loop(2 * M_PI, 0.2), "cli-paper.json");
  for (const char* flag : {"--zeta 0.3", "--a 6", "--freq 1Hz"}) {
    const CliResult r = run_cli("require --loop " + f + " " + flag);
    EXPECT_EQ(r.code, 2) << flag;
    EXPECT_NE(r.err.find("not with --loop"), std::string::npos) << r.err;
  }
  for (const char* flag : {"--aT 0.1", "--zeta 0.2", "--a 6"}) {
    const CliResult r = run_cli("sweep --loop " + f + " --frame 1ms " + flag);
    EXPECT_EQ(r.code, 2) << flag;
    EXPECT_NE(r.err.find("not with --loop"), std::string::npos) << r.err;
  }
  const CliResult m = run_cli("require --loop " + f + " --mode 2");
  EXPECT_EQ(m.code, 2);
  EXPECT_NE(m.err.find("--mode: 2 is out of range"), std::string::npos) << m.err;
  EXPECT_EQ(run_cli("require --mode 1").code, 2);
}

// require --loop's JSON for the paper's loop: the built-in command's numbers.
TEST(LoopRequireCli, JsonOfThePaperLoopMatchesTheBuiltinCommand) {
  const std::string f = test_loops::write(test_loops::paper_loop(2 * M_PI, 0.2), "cli-paper2.json");
  const CliResult l = run_cli("require --loop " + f + " --json - -q");
  const CliResult b = run_cli("require --json - -q");
  ASSERT_EQ(l.code, 0) << l.err;
  ASSERT_EQ(b.code, 0) << b.err;
  const auto jl = nlohmann::json::parse(l.out), jb = nlohmann::json::parse(b.out);
  ASSERT_EQ(jl["modes"].size(), 1u);
  const auto& ml = jl["modes"][0]["mechanisms"];
  ASSERT_EQ(ml.size(), jb["mechanisms"].size());
  for (std::size_t i = 0; i < ml.size(); ++i) {
    EXPECT_EQ(ml[i]["name"], jb["mechanisms"][i]["name"]);
    const double x = ml[i]["max_frame_s"], y = jb["mechanisms"][i]["max_frame_s"];
    EXPECT_NEAR(x, y, 1e-9 * y);
  }
}

// A real mode: x' = -K(x[n-1]) held, K = k x, no updating. By hand, x_{n+1} = x_n - kT x_{n-1}:
// z^2 - z + kT = 0, the mode's root z = (1 + sqrt(1 - 4kT)) / 2, zeta_hat = -ln z / (kT);
// the bound is |zeta_hat - 1| <= 1%, found here by bisection, and the loop is unstable at kT = 1.
TEST(LoopRequire, RealModeAgainstItsHandDerivedRoot) {
  const double k = 5;
  const nlohmann::json j = {{"name", "first-order"},
                            {"states", {{{"name", "x"}, {"initial", 1.0}}}},
                            {"A", {{0.0}}},
                            {"channels", {{{"name", "x"}, {"state", "x"}}}},
                            {"functions",
                             {{{"dac", {{"x", -1}}},
                               {"table",
                                {{"name", "K"},
                                 {"inputs", {"x"}},
                                 {"breakpoints", {{-4.0, 0.0, 4.0}}},
                                 {"values", {-4 * k, 0.0, 4 * k}},
                                 {"extrapolation", "linear"}}}}}}};
  LoopFrameRateQuery q;
  q.mechanisms = {Mechanism::None};
  const LoopFrameRate r = required_frame_rate(load(j, "first-order.json"), q);
  ASSERT_EQ(r.modes.size(), 1u);
  EXPECT_EQ(r.modes[0].kind, LoopMode::Kind::Real);
  EXPECT_NEAR(r.modes[0].s.real(), -k, 1e-12 * k);
  auto err = [k](double T) {
    const double z = (1 + std::sqrt(1 - 4 * k * T)) / 2;
    return std::abs(-std::log(z) / (k * T) - 1);
  };
  double lo = 1e-7, hi = 0.1;  // err(lo) < 1% < err(hi); err increases with T here
  for (int i = 0; i < 200; ++i) {
    const double mid = std::sqrt(lo * hi);
    (err(mid) <= 0.01 ? lo : hi) = mid;
  }
  const auto& a = answer(r, 1, Mechanism::None);
  ASSERT_TRUE(a.found);
  EXPECT_EQ(a.limited_by, "damping");
  EXPECT_NEAR(a.max_frame_s, lo, 1e-9 * lo);
  EXPECT_NEAR(a.freq_error, 0.0, 1e-12);  // a real root stays real
  EXPECT_NEAR(a.stability_limit_frame_s, 1 / k, 1e-9 / k);
}

namespace {

// --op: require and sweep --loop answer for the linearisation at the point given, the one
// theory --loop --op shows (its continuous modes are the ones the bound is against).
TEST(LoopRequireOperatingPoint, RequireAndSweepLineariseAtOp) {
  const std::string f16 = std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples/f16-pitch.json";
  const std::string op = " --op alpha=6deg";
  const CliResult th = run_cli("theory --loop " + f16 + op + " --frame 10ms --json -");
  ASSERT_EQ(th.code, 0) << th.err;
  const CliResult rq = run_cli("require --loop " + f16 + op + " --mode 2 --mechanisms none --json -");
  ASSERT_EQ(rq.code, 0) << rq.err;
  const CliResult rq0 = run_cli("require --loop " + f16 + " --mode 2 --mechanisms none --json -");
  ASSERT_EQ(rq0.code, 0) << rq0.err;
  const auto t = nlohmann::json::parse(th.out), r = nlohmann::json::parse(rq.out),
             r0 = nlohmann::json::parse(rq0.out);
  // The mode of the requirement (mode 2, the short period: the pair) is theory's pair at
  // that point, not the trim's.
  nlohmann::json pair;
  for (const auto& m : t["modes"])
    if (m["continuous"]["omega"].get<double>() > 0) pair = m["continuous"];
  ASSERT_FALSE(pair.is_null()) << t["modes"].dump();
  const auto& s = r["modes"][0]["s"];
  const double re = pair["sigma"], im = pair["omega"];
  EXPECT_NEAR(s["re"].get<double>(), re, 1e-9 * std::abs(re)) << r["modes"][0].dump();
  EXPECT_NEAR(std::abs(s["im"].get<double>()), im, 1e-9 * im);
  EXPECT_GT(std::abs(s["re"].get<double>() - r0["modes"][0]["s"]["re"].get<double>()), 1e-3)
      << "alpha = 6 deg is not the trim point";
  const CliResult sw =
      run_cli("sweep --loop " + f16 + op + " --mode 2 --frame 5ms,10ms --mechanisms none --json -");
  ASSERT_EQ(sw.code, 0) << sw.err;
  // Refused: a linear loop has no operating point; the built-in loop neither; a bad name.
  const std::string linear = std::string(HYBRIDSIM_TEST_DATA) + "/../../docs/examples/two-modes.json";
  const CliResult a = run_cli("require --loop " + linear + " --op x=1");
  EXPECT_EQ(a.code, 2);
  EXPECT_NE(a.err.find("--op: " + linear + " is a linear loop"), std::string::npos) << a.err;
  const CliResult b = run_cli("require --op x=1");
  EXPECT_EQ(b.code, 2);
  EXPECT_NE(b.err.find("--op: needs --loop"), std::string::npos) << b.err;
  const CliResult c = run_cli("sweep --loop " + f16 + " --op alfa=2deg --frame 5ms");
  EXPECT_EQ(c.code, 2);
  EXPECT_NE(c.err.find("--op"), std::string::npos) << c.err;
  EXPECT_NE(c.err.find("alfa"), std::string::npos) << c.err;
}

}  // namespace
