// The digital computer on its own: what a frame's table reads and what updated() shows,
// with and without digital rate updating, and in a frame that is sampled but not computed.
#include <gtest/gtest.h>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/digital/digital_computer.hpp"

using namespace hybridsim;

namespace {

LoopSpec builtin(bool digital_update) {
  LoopSpec s = make_builtin_loop({});
  s.update.enabled = digital_update;
  s.update.derivative = Derivative::Digital;
  return s;
}

// The built-in table is F(x, x') = 2 zeta a x' + a^2 x, bilinear and so exact on its grid.
double F(const LoopSpec& s, double x, double xd) { return 2 * s.zeta * s.a * xd + s.a * s.a * x; }

/// Frame n with plain samples x and x' (raw = feed), computed.
void computed_frame(DigitalComputer& d, std::int64_t n, double x, double xd) {
  d.sample(0, x, x);
  d.sample(1, xd, xd);
  d.compute(n);
}

}  // namespace

TEST(DigitalComputer, WithoutUpdatingTheTableReadsTheConvertedWords) {
  const LoopSpec s = builtin(false);
  DigitalComputer d(s);
  computed_frame(d, 0, 0.25, -0.5);
  EXPECT_EQ(d.updated(0), 0.25);
  EXPECT_EQ(d.updated(1), -0.5);
  EXPECT_NEAR(d.function_value(0), F(s, 0.25, -0.5), 1e-12);
  EXPECT_EQ(d.outputs(0)[0], d.function_value(0));
}

TEST(DigitalComputer, AFrameSampledButNotComputedShowsTheLastComputedInputs) {
  // A slipped real-time frame: the ADC converts (adc() is new), the tables do not run,
  // so updated() and the function value stay those of the last computed frame.
  const LoopSpec s = builtin(false);
  DigitalComputer d(s);
  computed_frame(d, 0, 0.25, -0.5);
  const double f0 = d.function_value(0);
  d.sample_uncomputed(0, 0.75, 0.75);
  d.sample_uncomputed(1, 0.125, 0.125);
  EXPECT_EQ(d.adc(0), 0.75);
  EXPECT_EQ(d.adc(1), 0.125);
  EXPECT_EQ(d.updated(0), 0.25);
  EXPECT_EQ(d.updated(1), -0.5);
  EXPECT_EQ(d.function_value(0), f0);
  // The next computed frame reads its own words again.
  computed_frame(d, 2, 1.0, 2.0);
  EXPECT_EQ(d.updated(0), 1.0);
  EXPECT_EQ(d.updated(1), 2.0);
  EXPECT_NEAR(d.function_value(0), F(s, 1.0, 2.0), 1e-12);
}

TEST(DigitalComputer, DigitalUpdatingFeedsTheTableTheExtrapolatedWords) {
  const LoopSpec s = builtin(true);
  const double gain = s.horizon() / s.frame();
  DigitalComputer d(s);
  computed_frame(d, 0, 0.25, -0.5);  // frame 0: no previous sample, zero derivative
  EXPECT_EQ(d.updated(0), 0.25);
  EXPECT_EQ(d.updated(1), -0.5);
  computed_frame(d, 1, 0.5, -0.25);
  EXPECT_DOUBLE_EQ(d.updated(0), 0.5 + gain * 0.25);
  EXPECT_DOUBLE_EQ(d.updated(1), -0.25 + gain * 0.25);
  EXPECT_NEAR(d.function_value(0), F(s, d.updated(0), d.updated(1)), 1e-12);
  // Not computed: the words move, the extrapolated inputs stay.
  d.sample_uncomputed(0, 9.0, 9.0);
  EXPECT_EQ(d.adc(0), 9.0);
  EXPECT_DOUBLE_EQ(d.updated(0), 0.5 + gain * 0.25);
}
