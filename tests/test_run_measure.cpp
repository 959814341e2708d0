// run --measure-channel and --mode: a two-mode loop measured from each of its channels,
// each mode against its own continuous root (computed here) and its hybrid theory.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "loop_files.hpp"

namespace {

// The continuous loop's upper roots, slowest first (the patch closed through its linear tables).
std::vector<std::complex<double>> roots_of(const test_loops::Coupled& c) {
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

nlohmann::json run_json(const std::string& args) {
  const CliResult r =
      run_cli("run --clock virtual --no-lcm --integrator exact --duration 3s -q --json - " + args);
  EXPECT_EQ(r.code, 0) << args << "\n" << r.err;
  return r.code == 0 ? nlohmann::json::parse(r.out) : nlohmann::json();
}

}  // namespace

TEST(RunMeasure, EachModeFromAChannelThatCarriesIt) {
  test_loops::Coupled c;
  c.x1_0 = 1.0, c.x2_0 = 1.0;  // both modes excited
  const auto roots = roots_of(c);
  const std::string f = test_loops::write(test_loops::coupled_loop(c), "run-coupled.json");
  struct Case {
    std::string args;
    int mode;
    std::size_t channel;
  };
  for (const Case& k :
       {Case{"--mode 1 --measure-channel x1", 1, 0}, Case{"--mode 2 --measure-channel 2", 2, 2},
        Case{"--mode 2 --measure-channel v2", 2, 3}}) {
    SCOPED_TRACE(k.args);
    const auto j = run_json("--loop " + f + " --frame 1ms " + k.args);
    if (j.is_null()) continue;
    const auto& m = j["measured"];
    const auto& from = j["measured_from"];
    EXPECT_EQ(from["channel"]["index"], k.channel);
    EXPECT_EQ(from["mode"]["number"], k.mode);
    const std::complex<double> s = roots[static_cast<std::size_t>(k.mode - 1)];
    EXPECT_NEAR(from["mode"]["s"]["re"].get<double>(), s.real(), 1e-9 * std::abs(s));
    EXPECT_NEAR(from["mode"]["s"]["im"].get<double>(), s.imag(), 1e-9 * std::abs(s));
    ASSERT_TRUE(m["ok"].get<bool>()) << m.dump();
    // The figures are against this mode's root (1 ms is aT 0.075 for the 12 Hz mode: its
    // damping is well off, as the theory says), and they are the hybrid theory's.
    const double fr = m["freq_ratio"], zh = m["zeta_hat"];
    EXPECT_NEAR(fr, 1.0, 0.05);
    EXPECT_NEAR(fr, j["theory"]["exact"]["freq_ratio"].get<double>(), 1e-6);
    EXPECT_NEAR(zh, j["theory"]["exact"]["zeta_hat"].get<double>(), 1e-6);
    // measured omega is the mode's own damped frequency (not the other mode's)
    EXPECT_NEAR(m["omega"].get<double>(), s.imag(), 0.05 * s.imag());
  }
}

TEST(RunMeasure, BadChannelOrMode) {
  test_loops::Coupled c;
  const std::string f = test_loops::write(test_loops::coupled_loop(c), "run-coupled-bad.json");
  const std::string base = "run --clock virtual --no-lcm --integrator exact --duration 1s -q --loop " + f;
  struct Bad {
    std::string args, says;
  };
  for (const Bad& b :
       {Bad{"--measure-channel nope", "--measure-channel: 'nope' is not a channel"},
        Bad{"--measure-channel 4", "--measure-channel: 4 is out of range"},
        Bad{"--mode 3", "--mode: 3 is out of range"}, Bad{"--mode all", "--mode: run measures one"},
        Bad{"--mode x", "--mode: 'x' is not a mode number"}}) {
    const CliResult r = run_cli(base + " " + b.args);
    EXPECT_EQ(r.code, 2) << b.args;
    EXPECT_NE(r.err.find(b.says), std::string::npos) << r.err;
  }
}

// Without --mode and on channel 0, the output is the one of before (the dominant mode).
TEST(RunMeasure, DefaultIsChannelZeroAndTheDominantMode) {
  const auto a = run_json("--frame 1.6ms --update");
  const auto b = run_json("--frame 1.6ms --update --measure-channel x");
  ASSERT_FALSE(a.is_null() || b.is_null());
  EXPECT_EQ(a["measured_from"]["mode"], "dominant");
  EXPECT_EQ(a["measured_from"]["channel"]["name"], "x");
  EXPECT_EQ(a["measured"]["freq_ratio"], b["measured"]["freq_ratio"]);
  EXPECT_EQ(a["theory"], b["theory"]);
}
