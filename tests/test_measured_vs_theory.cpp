// The emulator, measured from its own output, against the exact theory: the product's
// central claim. Grid of issue 3: zeta x aT x mechanism wherever the loop is stable.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/theory/theory.hpp"
#include "mechanism_loops.hpp"

using namespace hybridsim;

namespace {

using mechtest::Mech;
using mechtest::name;

// At the built-in loop's default a (1 Hz).
LoopSpec make(double zeta, double aT, Mech mech) {
  return mechtest::make_loop(hybridsim::BuiltinLoopParams{}.a, zeta, aT, mech);
}

// Long enough for a clean fit: a few periods, stopping before the response sinks to the
// table's round-off floor.
void size_run(LoopSpec& s) {
  const double decay = std::max(s.zeta * s.a, 1e-3);
  const double t_floor = std::log(1e8) / decay;
  const double period = 2 * M_PI / (s.a * std::sqrt(1 - s.zeta * s.zeta));
  s.timing.duration_s = std::max(std::min(6 * period, t_floor), 400 * s.timing.frame_s);
}

struct Outcome {
  TheoryResult theory;
  Measurement measured;
  RunStats run;
};

Outcome run_and_measure(LoopSpec s) {
  size_run(s);
  Outcome o;
  o.theory = analyze(s);
  Emulator em(s);
  ResponseRecorder rec(em.spec());
  o.run = em.run(&rec);
  o.measured = measure(rec.samples(), s.frame(), o.theory.a, o.theory.zeta);
  return o;
}

void expect_agreement(const LoopSpec& s, const std::string& what) {
  const Outcome o = run_and_measure(s);
  if (!o.theory.stable) {
    // Unstable: the run must not be fitted as a stable loop.
    EXPECT_FALSE(o.measured.ok && !o.measured.divergent && o.measured.sigma < 0)
        << what << " theory unstable";
    return;
  }
  ASSERT_TRUE(o.run.completed) << what << ": " << o.run.error;
  ASSERT_TRUE(o.measured.ok) << what << ": " << o.measured.message;
  // Relative; a principal root on the real axis (overdamped hybrid loop) has ratio 0.
  const double fr_t = o.theory.figures.freq_ratio, fr_m = o.measured.figures.freq_ratio;
  const double fr_err = fr_t == 0 ? std::abs(fr_m) : std::abs(fr_m / fr_t - 1);
  const double zh_err = std::abs(o.measured.figures.zeta_hat - o.theory.figures.zeta_hat);
  EXPECT_LE(fr_err, 1e-6) << what << " freq_ratio measured " << o.measured.figures.freq_ratio << " theory "
                          << o.theory.figures.freq_ratio;
  EXPECT_LE(zh_err, 1e-6) << what << " zeta_hat measured " << o.measured.figures.zeta_hat << " theory "
                          << o.theory.figures.zeta_hat;
}

class MeasuredVsTheory : public ::testing::TestWithParam<Mech> {};

TEST_P(MeasuredVsTheory, AgreesToOneMillionthOverTheGridExactIntegrator) {
  const Mech mech = GetParam();
  int stable = 0;
  for (double zeta : {0.05, 0.1, 0.2, 0.5, 0.7, 0.9})
    for (double aT : {0.005, 0.01, 0.05, 0.1, 0.2}) {
      const LoopSpec s = make(zeta, aT, mech);
      stable += analyze(s).stable;
      expect_agreement(
          s, std::string(name(mech)) + " zeta " + std::to_string(zeta) + " aT " + std::to_string(aT));
    }
  RecordProperty("stable_cases", stable);
  EXPECT_GT(stable, 20);
}

INSTANTIATE_TEST_SUITE_P(Mechanisms, MeasuredVsTheory,
                         ::testing::Values(Mech::None, Mech::Analog, Mech::Filtered, Mech::Digital),
                         [](const auto& info) { return std::string(name(info.param)); });

TEST(MeasuredVsTheoryCvode, RepresentativeSubsetOnTheCvodePath) {
  for (Mech mech : {Mech::None, Mech::Analog, Mech::Filtered, Mech::Digital})
    for (auto [zeta, aT] : {std::pair{0.2, 0.1}, std::pair{0.5, 0.01}, std::pair{0.05, 0.05}}) {
      LoopSpec s = make(zeta, aT, mech);
      s.solver.integrator = SolverSpec::Integrator::Cvode;
      expect_agreement(s, std::string("cvode ") + name(mech) + " zeta " + std::to_string(zeta) + " aT " +
                              std::to_string(aT));
    }
}

TEST(MeasuredVsTheorySkew, NoSampleHoldAndDacDelay) {
  for (Mech mech : {Mech::None, Mech::Analog, Mech::Digital})
    for (double aT : {0.01, 0.1}) {
      LoopSpec s = make(0.2, aT, mech);
      s.adc.sample_hold = false;
      s.adc.conversion_time_s = 0.3 * s.frame();
      expect_agreement(s, std::string("skew ") + name(mech) + " aT " + std::to_string(aT));
      s.solver.integrator = SolverSpec::Integrator::Cvode;
      expect_agreement(s, std::string("skew cvode ") + name(mech) + " aT " + std::to_string(aT));

      LoopSpec d = make(0.2, aT, mech);
      d.timing.dac_delay_s = 0.4 * d.frame();
      expect_agreement(d, std::string("dac-delay ") + name(mech) + " aT " + std::to_string(aT));
      d.solver.integrator = SolverSpec::Integrator::Cvode;
      expect_agreement(d, std::string("dac-delay cvode ") + name(mech) + " aT " + std::to_string(aT));
    }
}

TEST(MeasuredVsTheorySkew, SkewAndDacDelayChangeTheDynamics) {
  // Guards against a theory that ignores the timing: the predictions must move.
  const auto base = analyze(make(0.2, 0.1, Mech::None));
  LoopSpec s = make(0.2, 0.1, Mech::None);
  s.adc.sample_hold = false;
  s.adc.conversion_time_s = 0.3 * s.frame();
  EXPECT_GT(std::abs(analyze(s).figures.freq_ratio - base.figures.freq_ratio), 5e-3);
  EXPECT_GT(std::abs(analyze(s).figures.zeta_hat - base.figures.zeta_hat), 5e-4);
  LoopSpec d = make(0.2, 0.1, Mech::None);
  d.timing.dac_delay_s = 0.4 * d.frame();
  EXPECT_GT(analyze(d).figures.zeta_hat, base.figures.zeta_hat + 1e-3);  // less delay, less lost damping
}

TEST(MeasuredVsTheoryUnstable, DivergentRunIsReportedUnstableNotFitted) {
  LoopSpec s = make(0.2, 1.2, Mech::None);
  s.timing.duration_s = 400 * s.frame();
  ASSERT_FALSE(analyze(s).stable);
  Emulator em(s);
  ResponseRecorder rec(em.spec());
  em.run(&rec);
  const auto m = measure(rec.samples(), s.frame(), s.a, s.zeta);
  EXPECT_TRUE(m.divergent);
  EXPECT_FALSE(m.ok);
  EXPECT_GE(rec.left_adc_range_at(), 0);
}

}  // namespace
