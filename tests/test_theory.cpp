// The transition-matrix theory against the paper's closed forms (an independent route).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/theory/closed_forms.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

LoopSpec paper_loop(double zeta, double aT, bool update, Derivative d = Derivative::Analog) {
  BuiltinLoopParams p;
  p.a = 2 * M_PI;
  p.zeta = zeta;
  LoopSpec s = make_builtin_loop(p);
  s.timing.frame_s = aT / p.a;
  s.timing.duration_s = 1000 * s.timing.frame_s;
  s.update.enabled = update;
  s.update.derivative = d;
  if (d == Derivative::Filtered) s.update.tf_s = 0.5 * s.timing.frame_s;
  return s;
}

class TheoryPolynomials : public ::testing::TestWithParam<std::pair<double, double>> {};

TEST_P(TheoryPolynomials, NoUpdatingReproducesA1) {
  const auto [zeta, aT] = GetParam();
  const auto r = analyze(paper_loop(zeta, aT, false));
  const auto want = closed_forms::poly_a1(zeta, aT);
  const auto got = characteristic_polynomial(r);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-12) << "coefficient " << i;
}

TEST_P(TheoryPolynomials, AnalogUpdatingReproducesB1) {
  const auto [zeta, aT] = GetParam();
  const auto r = analyze(paper_loop(zeta, aT, true));
  const auto want = closed_forms::poly_b1(zeta, aT);
  const auto got = characteristic_polynomial(r);
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-12) << "coefficient " << i;
}

INSTANTIATE_TEST_SUITE_P(Grid, TheoryPolynomials,
                         ::testing::Values(std::pair{0.2, 0.1}, std::pair{0.05, 0.01}, std::pair{0.5, 0.2},
                                           std::pair{0.9, 0.05}, std::pair{0.7, 0.5}, std::pair{0.2, 1.0}));

TEST(Theory, PaperExampleFiguresBothConventions) {
  const auto r = analyze(paper_loop(0.2, 0.1, false));
  ASSERT_TRUE(r.stable);
  ASSERT_TRUE(r.oscillatory);
  EXPECT_NEAR(r.figures.freq_ratio, 1.03829, 5e-5);
  EXPECT_NEAR(r.figures.zeta_hat, 0.12938, 5e-5);
  EXPECT_NEAR(r.figures.a_hat_ratio, 1.02550, 5e-5);
  EXPECT_NEAR(r.figures.zeta_std, 0.12617, 5e-5);
  ASSERT_EQ(r.extraneous.size(), 1u);  // the real root of A.3
  EXPECT_NEAR(r.roots[static_cast<std::size_t>(r.extraneous[0])].z.real(),
              closed_forms::series_a3_root(0.2, 0.1), 2e-3);
  const auto u = analyze(paper_loop(0.2, 0.1, true));
  EXPECT_NEAR(u.figures.freq_ratio, 1.00356, 5e-5);
  EXPECT_NEAR(u.figures.zeta_hat, 0.205366, 5e-6);
  EXPECT_EQ(u.extraneous.size(), 2u);  // the pair of B.3
}

TEST(Theory, ExtraneousUpdatingPairNearAQuarterOfTheSampleFrequency) {
  const double aT = 0.01, zeta = 0.2, T = aT / (2 * M_PI);
  const auto r = analyze(paper_loop(zeta, aT, true));
  ASSERT_EQ(r.extraneous.size(), 2u);
  const auto& e = r.roots[static_cast<std::size_t>(r.extraneous[0])];
  EXPECT_NEAR(std::abs(e.omega) * T, M_PI / 2, 0.1);              // B.5
  EXPECT_NEAR(e.sigma * T, 0.5 * std::log(3 * zeta * aT), 0.05);  // B.4
}

TEST(Theory, UnstableLoopSaysSo) {
  const auto r = analyze(paper_loop(0.2, 1.5, false));
  EXPECT_FALSE(r.stable);
  EXPECT_GT(r.max_abs_root, 1.0);
  EXPECT_NE(r.message.find("unstable (max|z| = "), std::string::npos);
}

TEST(Theory, OverdampedLoopHasNoOscillatoryPair) {
  const auto r = analyze(paper_loop(1.5, 0.01, false));
  EXPECT_FALSE(r.oscillatory);
  EXPECT_NE(r.message.find("zeta >= 1"), std::string::npos);
}

TEST(Theory, FilteredAndDigitalUpdatingAddTheirStates) {
  const auto f = analyze(paper_loop(0.2, 0.1, true, Derivative::Filtered));
  EXPECT_EQ(f.transition.rows(), 2 + 2 + 1 + 1);
  EXPECT_TRUE(f.stable);
  // Much closer to the ideal 0.2 than without updating (0.129), not exact: the filter's
  // lag is compensated only to first order.
  EXPECT_LT(std::abs(f.figures.zeta_hat - 0.2), 0.05);
  const auto d = analyze(paper_loop(0.2, 0.1, true, Derivative::Digital));
  EXPECT_EQ(d.transition.rows(), 2 + 1 + 1 + 2);
  EXPECT_TRUE(d.stable);
}

}  // namespace
