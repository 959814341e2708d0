// ResponseRecorder and the measurement around it: a bounded record that spans the whole
// run, divergence that stops the run at the frame it happened, and the notes a user
// relies on when the loop is not the linear one of the theory (issue 10, items 3, 5, 6).
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/digital/digital_computer.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/analysis/mode_fit.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

LoopSpec paper_loop(double zeta, double frame_s) {
  BuiltinLoopParams p;
  p.zeta = zeta;
  LoopSpec s = make_builtin_loop(p);
  s.timing.frame_s = frame_s;
  s.solver.integrator = SolverSpec::Integrator::Exact;
  return s;
}

/// Channel 0 of every frame, and how many frames it saw.
class EveryFrame final : public FrameSink {
 public:
  void on_frame(const FrameRecord& r) override { y.push_back(r.digital->raw(0)); }
  std::vector<double> y;
};

class Both final : public FrameSink {
 public:
  Both(FrameSink& a, FrameSink& b) : a_(a), b_(b) {}
  void on_frame(const FrameRecord& r) override {
    a_.on_frame(r);
    b_.on_frame(r);
  }

 private:
  FrameSink& a_;
  FrameSink& b_;
};

TEST(ResponseRecorder, LongRunKeepsABoundedRecordOfTheWholeSpanWithoutReallocating) {
  // Past two halvings: 2.1 M frames -> every 2nd, 4.2 M -> every 4th.
  LoopSpec s = paper_loop(0.05, 1e-4);
  s.timing.duration_s = 4.5e6 * s.frame();
  Emulator em(s);
  ResponseRecorder rec(em.spec());
  const std::size_t cap = rec.samples().capacity();
  EveryFrame all;
  Both both(all, rec);
  ASSERT_TRUE(em.run(&both).completed);
  EXPECT_EQ(rec.samples().capacity(), cap);
  EXPECT_LE(rec.samples().size(), ResponseRecorder::kCapacity);
  ASSERT_EQ(rec.stride(), 4u);
  EXPECT_EQ(rec.samples().size(), (all.y.size() + 3) / 4);
  for (std::size_t i = 0; i < rec.samples().size(); i += 997) ASSERT_EQ(rec.samples()[i], all.y[i * 4]) << i;
  const Measurement m = measure(rec, s.frame(), s.a, s.zeta);
  ASSERT_TRUE(m.ok) << m.message;
  EXPECT_EQ(m.stride, 4u);
  const TheoryResult t = analyze(s);
  EXPECT_NEAR(m.figures.zeta_hat, t.figures.zeta_hat, 1e-6);
  EXPECT_NEAR(m.figures.freq_ratio, t.figures.freq_ratio, 1e-6);
}

TEST(ResponseRecorder, ARunEndingWhileTheRecordIsThinnedStillGivesEveryOtherFrame) {
  // The thinning after a halving is spread over the next frames: stop the run midway.
  LoopSpec s = paper_loop(0.05, 1e-4);
  const std::size_t frames = ResponseRecorder::kCapacity + 5000;
  s.timing.duration_s = static_cast<double>(frames) * s.frame();
  Emulator em(s);
  ResponseRecorder rec(em.spec());
  EveryFrame all;
  Both both(all, rec);
  ASSERT_TRUE(em.run(&both).completed);
  ASSERT_EQ(all.y.size(), frames);
  ASSERT_EQ(rec.stride(), 2u);
  const std::vector<double>& y = rec.samples();
  ASSERT_EQ(y.size(), (frames + 1) / 2);
  for (std::size_t i = 0; i < y.size(); ++i) ASSERT_EQ(y[i], all.y[2 * i]) << i;
}

TEST(ResponseRecorder, DivergenceStopsTheRunAtTheFrameThatCrossedTheBound) {
  // issue 10: digital-derivative updating at zeta 0.9, max|z| = 1.08.
  LoopSpec s = paper_loop(0.9, 0.0477464829275686);
  s.update.enabled = true;
  s.update.derivative = Derivative::Digital;
  s.timing.duration_s = 2000 * s.frame();
  ASSERT_FALSE(analyze(s).stable);
  Emulator em(s);
  EveryFrame before;
  ResponseRecorder rec(em.spec());
  Both both(before, rec);  // the recorder last, as in `run`
  const RunStats r = em.run(&both);
  ASSERT_FALSE(r.completed);
  EXPECT_EQ(r.error.rfind("diverged at frame " + std::to_string(rec.diverged_at()) + ":", 0), 0u) << r.error;
  ASSERT_GT(rec.diverged_at(), 10);
  EXPECT_LT(rec.diverged_at(), 2000);
  EXPECT_EQ(static_cast<std::int64_t>(before.y.size()),
            rec.diverged_at() + 1);  // frame N reached the sinks before
  const Measurement m = measure(rec, s.frame(), s.a, s.zeta);
  EXPECT_TRUE(m.divergent);
  EXPECT_FALSE(m.ok);
  EXPECT_EQ(m.diverged_frame, rec.diverged_at());
}

TEST(ResponseRecorder, StableLoopNeverReachesTheBound) {
  // Lightly damped and long: the response stays within its first swing.
  LoopSpec s = paper_loop(0.05, 0.002);
  s.timing.duration_s = 120;
  ASSERT_TRUE(analyze(s).stable);
  Emulator em(s);
  ResponseRecorder rec(em.spec());
  EXPECT_TRUE(em.run(&rec).completed);
  EXPECT_EQ(rec.diverged_at(), -1);
  EXPECT_TRUE(std::isfinite(rec.divergence_bound(0)));
}

TEST(ResponseRecorder, QuantizationAndNoiseAreNamedAsDeparturesFromTheLinearTheory) {
  LoopSpec lin = paper_loop(0.2, 0.01);
  EXPECT_TRUE(ResponseRecorder(lin).nonlinear_note().empty());
  LoopSpec q = lin;
  q.adc.bits = 12;  // step 20/4096 on a unit response
  const ResponseRecorder rq(q);
  EXPECT_NEAR(rq.nonlinear_rel(), 20.0 / 4096 / std::sqrt(12.0), 1e-12);
  EXPECT_NE(rq.nonlinear_note().find("quantization"), std::string::npos);
  LoopSpec n = lin;
  n.adc.noise_rms = 1e-3;
  const ResponseRecorder rn(n);
  EXPECT_NEAR(rn.nonlinear_rel(), 1e-3, 1e-15);
  EXPECT_NE(rn.nonlinear_note().find("noise"), std::string::npos);
}

TEST(ModeFitGlitch, AGrowingModeTheSamplesDoNotShowIsNotDivergence) {
  // A decaying pair with a jump in the last samples (a late real-time frame): the pencil
  // fits a fast growing mode to it, but the record does not grow.
  const double T = 1e-3, a = 2 * M_PI, zeta = 0.2;
  const std::complex<double> s(-zeta * a, a * std::sqrt(1 - zeta * zeta));
  std::vector<double> y(500);
  for (std::size_t k = 0; k < y.size(); ++k) y[k] = std::exp(s.real() * k * T) * std::cos(s.imag() * k * T);
  y[498] += 0.05;
  y[499] += 0.2;
  ModeFitOptions o;
  o.s_ideal = s;
  const ModeFit f = fit_dominant_mode(y, T, o);
  EXPECT_FALSE(f.divergent) << f.message;
}

TEST(RunDivergence, ExitsOneWithDivergedAtFrameAndEveryFrameWritten) {
  const std::string csv = ::testing::TempDir() + "/diverged.csv";
  const auto r = run_cli(
      "run --clock virtual --no-lcm --zeta 0.9 --frame 0.0477464829275686 --integrator exact --update "
      "--derivative digital --csv " +
      csv + " -q");
  EXPECT_EQ(r.code, 1) << r.err;
  const auto at = r.err.find("diverged at frame ");
  ASSERT_NE(at, std::string::npos) << r.err;
  const long n = std::stol(r.err.substr(at + 18));
  EXPECT_EQ(static_cast<long>(lines_of(slurp(csv)).size()), n + 2) << "header + frames 0..N";  // frames 0..N
}

TEST(RunDivergence, AGrowingFittedModeSaysSoAndThatTheRunWentOn) {
  // Unstable (aT 0.41 past the limit at zeta 0.2), but within 30 s the response stays
  // under the divergence bound: the run completes and the fit finds the growing mode.
  const std::string csv = ::testing::TempDir() + "/diverging.csv";
  const auto r = run_cli(
      "run --clock virtual --no-lcm --integrator exact --a 1 --zeta 0.2 --aT 0.41 --duration 30s --csv " +
      csv + " -q");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(r.err.find("diverged at frame"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("diverging: the fitted mode grows (sigma "), std::string::npos) << r.err;
  const long rows = static_cast<long>(lines_of(slurp(csv)).size()) - 1;
  EXPECT_EQ(rows, 73);  // frames 0..72: 30 s / (0.41 s)
  EXPECT_NE(r.err.find("all " + std::to_string(rows) + " frames written"), std::string::npos) << r.err;
  const auto at = r.err.find("first left the ADC range at frame ");
  ASSERT_NE(at, std::string::npos) << r.err;
  EXPECT_LT(std::stol(r.err.substr(at + 34)), rows);
  // |z| of the fitted mode agrees with the theory's max|z| for this loop.
  const auto jz = r.err.find("|z| ");
  ASSERT_NE(jz, std::string::npos);
  const auto t = run_cli("theory --a 1 --zeta 0.2 --aT 0.41 --json - -q");
  const double theory_max = nlohmann::json::parse(t.out)["theory"]["exact"]["max_abs_root"].get<double>();
  EXPECT_NEAR(std::stod(r.err.substr(jz + 4)), theory_max, 1e-3);
}

TEST(RunSplitPair, AnUnresolvedSecondRealRootIsSaidNotSilentlyDropped) {
  // Filtered derivative, D < T: the pair has split; the faster real root sits near the
  // filter pole and the fit sees only the slower one.
  const auto r = run_cli(
      "run --a 91.82991942220681 --zeta 0.5697785744328171 --frame 0.006861280086903886s "
      "--dac-delay 0.0022496337923128195s --update --derivative filtered --tf 0.012704563914322196s "
      "--clock virtual --no-lcm --integrator exact --duration 2.058384026071166s --json - -q");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["theory"]["exact"]["real_roots"].size(), 2u);
  if (j["measured"]["real_roots"].size() == 1)
    EXPECT_NE(j["measured"].value("note", "").find("second real root not resolved"), std::string::npos);
  else
    EXPECT_EQ(j["measured"]["real_roots"].size(), 2u);
}

TEST(RunDivergence, AStableRunStillExitsZero) {
  const auto r = run_cli("run --clock virtual --no-lcm --aT 0.1 --zeta 0.2 --integrator exact --json - -q");
  EXPECT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["measured"]["divergent"].get<bool>());
  EXPECT_TRUE(j["measured"].contains("fit_resolution"));
  EXPECT_TRUE(j["measured"]["linear_theory"].is_null());
  EXPECT_TRUE(j["measured"]["real_roots"].is_null());
}

}  // namespace
