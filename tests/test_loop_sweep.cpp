// sweep --loop: each mode's errors over a grid of frames. Two uncoupled paper loops in one
// file: at every frame each mode's errors are the built-in sweep's at aT = a_k T (the same
// exact theory on a different loop description, roots found by nearest e^{sT} there).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/analysis/loop_frame_rate.hpp"
#include "hybridsim/analysis/loop_sweep.hpp"
#include "hybridsim/analysis/sweep.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/spec/errors.hpp"
#include "hybridsim/spec/loop_file.hpp"
#include "loop_files.hpp"

using namespace hybridsim;

TEST(LoopSweep, UncoupledModesMatchTheBuiltinSweepAtTheirOwnAT) {
  test_loops::Coupled c;
  c.a1 = 2 * M_PI * 1.0, c.z1 = 0.2;
  c.a2 = 2 * M_PI * 3.0, c.z2 = 0.6;
  c.c1 = c.c2 = 0;
  LoopSpec spec = make_builtin_loop({});
  load_loop_file(test_loops::write(test_loops::coupled_loop(c), "sweep-blocks.json"), spec);
  const auto modes = continuous_modes(analyze(spec));
  ASSERT_EQ(modes.size(), 2u);
  LoopSweepOptions o;
  o.frames_s = {4e-3, 1e-4, 1e-3, 2.5e-3};  // any order
  const auto pts = run_loop_sweep(spec, modes, o);
  ASSERT_EQ(pts.size(), 4u * 4u * 2u);
  SweepOptions so;
  so.measure = false;
  double last_T = 0;
  for (const auto& p : pts) {
    SCOPED_TRACE(std::to_string(p.frame_s) + " " + to_string(p.mechanism) + " mode " +
                 std::to_string(p.mode));
    EXPECT_GE(p.frame_s, last_T);  // increasing frames
    last_T = p.frame_s;
    const double a = p.mode == 1 ? c.a1 : c.a2, zeta = p.mode == 1 ? c.z1 : c.z2;
    EXPECT_NEAR(p.aT, a * p.frame_s, 1e-9 * p.aT);
    const SweepPoint b = sweep_point(zeta, a * p.frame_s, p.mechanism, so);
    ASSERT_TRUE(p.has_root);
    EXPECT_EQ(p.oscillatory, b.exact_oscillatory);
    EXPECT_NEAR(p.freq_err_pct, b.exact_freq_err_pct, 1e-7);
    EXPECT_NEAR(p.zeta_err, b.exact_zeta_err, 1e-9);
  }
}

TEST(LoopSweep, BadInput) {
  LoopSpec spec = make_builtin_loop({});
  load_loop_file(test_loops::write(test_loops::paper_loop(2 * M_PI, 0.2), "sweep-paper.json"), spec);
  const auto modes = continuous_modes(analyze(spec));
  for (const auto& frames :
       {std::vector<double>{}, std::vector<double>{-1e-3}, std::vector<double>{1e-3, 1e-3}}) {
    LoopSweepOptions o;
    o.frames_s = frames;
    EXPECT_THROW(run_loop_sweep(spec, modes, o), InputError);
  }
  LoopSweepOptions o;
  o.frames_s = {1e-3};
  o.modes = {2};
  EXPECT_THROW(run_loop_sweep(spec, modes, o), InputError);
}

TEST(LoopSweepCli, CsvAndJsonOfATwoModeLoop) {
  test_loops::Coupled c;
  const std::string f = test_loops::write(test_loops::coupled_loop(c), "sweep-cli.json");
  const CliResult r =
      run_cli("sweep --loop " + f + " --frame 0.5ms:2ms:x2 --mechanisms none,analog --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["modes"].size(), 2u);
  EXPECT_EQ(j["points"].size(), 3u * 2u * 2u);
  EXPECT_EQ(j["sweep"]["frames_s"].size(), 3u);
  const CliResult m = run_cli("sweep --loop " + f + " --frame 1ms --mode 2 --csv - -q");
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(lines_of(m.out).size(), 1u + 4u);  // header, 4 mechanisms of mode 2
  for (const char* bad : {"", "--frame 1ms --plot x.svg", "--frame 1ms --mode 3", "--frame nope"}) {
    const CliResult b = run_cli("sweep --loop " + f + " " + bad);
    EXPECT_EQ(b.code, 2) << bad;
  }
}
