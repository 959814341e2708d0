// The measured principal mode against the exact theory up to 0.99 x the stability limit
// of every mechanism, and over six decades of a at equal aT: where an extraneous mode
// carries more energy than the principal one, or decays more slowly, the fit must still
// report the loop's own mode (issue 10, item 2).
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <string>

#include "hybridsim/spec/builtin_loop.hpp"
#include "hybridsim/emulator/emulator.hpp"
#include "hybridsim/analysis/measurement.hpp"
#include "hybridsim/theory/theory.hpp"
#include "mechanism_loops.hpp"

using namespace hybridsim;

namespace {

using mechtest::Mech;
using mechtest::name;

LoopSpec make(double a, double zeta, double aT, Mech mech) { return mechtest::make_loop(a, zeta, aT, mech); }

double max_abs(double zeta, double aT, Mech mech) { return analyze(make(1.0, zeta, aT, mech)).max_abs_root; }

/// The smallest aT at which the loop turns unstable: doubling from a stable aT to an
/// unstable one, then bisection on the theory's max|z| = 1.
double stability_limit(double zeta, Mech mech) {
  double lo = 1e-3, hi = 0.05;
  while (max_abs(zeta, hi, mech) < 1) {
    lo = hi;
    hi *= 2;
    if (hi > 64) return NAN;
  }
  for (int i = 0; i < 60 && hi - lo > 1e-12 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (max_abs(zeta, mid, mech) < 1 ? lo : hi) = mid;
  }
  return lo;
}

/// The theory's principal figures; a split (real) principal pair by its slower root,
/// as the measurement reports it.
struct Expected {
  bool oscillatory;
  double freq_ratio, zeta_hat;
};

Expected expected_of(const TheoryResult& t, double T) {
  if (t.oscillatory) return {true, t.figures.freq_ratio, t.figures.zeta_hat};
  // A split pair: the theory lists its real roots slower first (test_theory_scaling
  // checks that choice against its own continuation of the roots in aT).
  const double zmax = t.roots.at(static_cast<std::size_t>(t.real_roots.at(0))).z.real();
  return {false, NAN, -std::log(zmax) / (T * t.a)};
}

/// Long enough for the principal mode to decay to ~1e-8 of its start (the slowest root
/// sets it), at least a few periods, bounded so that the grid stays quick.
void size_run(LoopSpec& s, const TheoryResult& t) {
  const double per_frame = -std::log(t.max_abs_root);
  const double frames = std::clamp(std::log(1e8) / per_frame, 400.0, 300000.0);
  s.timing.duration_s = frames * s.frame();
}

int g_split_cases = 0;      // grid cases whose principal pair split into two real roots
int g_ambiguous_cases = 0;  // cases where the fit named the theory's principal as the other candidate

void expect_principal(LoopSpec s, const std::string& what, double tol = 1e-6) {
  const TheoryResult t = analyze(s);
  ASSERT_TRUE(t.stable) << what;
  size_run(s, t);
  Emulator em(s);
  ResponseRecorder rec(em.spec());
  const RunStats run = em.run(&rec);
  ASSERT_TRUE(run.completed) << what << ": " << run.error;
  // The fit gets the samples and the loop's ideal a and zeta, never the theory's roots.
  const Measurement m = measure(rec, s.frame(), s.a, s.zeta);
  ASSERT_TRUE(m.ok) << what << ": " << m.message;
  const Expected e = expected_of(t, s.frame());
  // Where one record cannot tell the principal mode from an extraneous one (a lone real
  // mode beside a complex one), the fit must say so and name the other: then one of the
  // two is the theory's principal root.
  auto matches = [&](double sigma, double omega) {
    const double a = s.a, zeta_hat = -sigma / a;
    if (std::abs(zeta_hat - e.zeta_hat) > tol) return false;
    if (!e.oscillatory) return omega == 0;
    return omega > 0 && std::abs(omega / (a * std::sqrt(1 - s.zeta * s.zeta)) / e.freq_ratio - 1.0) <= tol;
  };
  if (m.ambiguous && !matches(m.sigma, m.oscillatory ? m.omega : 0.0)) {
    ++g_ambiguous_cases;
    EXPECT_TRUE(matches(m.alt_sigma, m.alt_omega))
        << what << ": neither the reported mode (sigma " << m.sigma << ", omega " << m.omega
        << ") nor the named candidate (sigma " << m.alt_sigma << ", omega " << m.alt_omega
        << ") is the theory's principal (zeta_hat " << e.zeta_hat << ", freq_ratio " << e.freq_ratio << ")";
    EXPECT_NE(m.message.find("near-equal candidates"), std::string::npos) << what << ": " << m.message;
    return;
  }
  ASSERT_EQ(m.oscillatory, e.oscillatory)
      << what << " zeta_hat measured " << m.figures.zeta_hat << " theory " << e.zeta_hat;
  EXPECT_NEAR(m.figures.zeta_hat, e.zeta_hat, tol) << what << " freq_ratio measured " << m.figures.freq_ratio;
  if (e.oscillatory) EXPECT_NEAR(m.figures.freq_ratio / e.freq_ratio, 1.0, tol) << what;
  if (!e.oscillatory) {
    ++g_split_cases;
    EXPECT_GE(m.real_roots.size(), 1u) << what;
  }
}

class NearTheLimit : public ::testing::TestWithParam<Mech> {};

TEST_P(NearTheLimit, PrincipalModeUpTo99PercentOfTheLimit) {
  const Mech mech = GetParam();
  for (double zeta : {0.02, 0.05, 0.2, 0.5, 0.7, 0.95}) {
    const double lim = stability_limit(zeta, mech);
    ASSERT_TRUE(std::isfinite(lim)) << name(mech) << " zeta " << zeta << ": no stability limit below aT 64";
    for (double frac : {0.5, 0.9, 0.97, 0.99}) {
      const std::string what = std::string(name(mech)) + " zeta " + std::to_string(zeta) + " aT " +
                               std::to_string(frac * lim) + " (" + std::to_string(frac) + " x limit " +
                               std::to_string(lim) + ")";
      expect_principal(make(2 * M_PI, zeta, frac * lim, mech), what);
    }
  }
  RecordProperty("split_cases_so_far", g_split_cases);
  RecordProperty("ambiguous_cases_so_far", g_ambiguous_cases);
}

INSTANTIATE_TEST_SUITE_P(Mechanisms, NearTheLimit,
                         ::testing::Values(Mech::None, Mech::Analog, Mech::Filtered, Mech::Digital),
                         [](const auto& info) { return std::string(name(info.param)); });

TEST(NearTheLimitIssueRepro, FilteredAt97PercentFindsThePrincipalPair) {
  // issue 10's example: an extraneous pair (zeta_hat 1.457, freq_ratio 0.662) carries
  // more energy and lies nearer the ideal frequency than the principal pair.
  LoopSpec s = make(6.283185307179586, 0.2, 0.08215277104937033 * 6.283185307179586, Mech::Filtered);
  s.update.tf_s = 0.04107638552468516;
  s.timing.duration_s = 60;
  Emulator em(s);
  ResponseRecorder rec(em.spec());
  ASSERT_TRUE(em.run(&rec).completed);
  const Measurement m = measure(rec, s.frame(), s.a, s.zeta);
  ASSERT_TRUE(m.ok) << m.message;
  const TheoryResult t = analyze(s);
  EXPECT_NEAR(m.figures.zeta_hat, t.figures.zeta_hat, 1e-6);
  EXPECT_NEAR(m.figures.freq_ratio, t.figures.freq_ratio, 1e-6);
  EXPECT_NEAR(m.figures.zeta_hat, 0.0607, 1e-4);
}

TEST(SixDecadesOfA, MeasuredFiguresDependOnlyOnAT) {
  // At equal aT (and T_f/T) the frame map is the same in dimensionless time, so the
  // figures at any a equal the theory at a = 1 rad/s.
  for (Mech mech : {Mech::None, Mech::Analog, Mech::Filtered, Mech::Digital})
    for (double aT : {0.1, 0.9 * stability_limit(0.2, mech)}) {
      const TheoryResult t1 = analyze(make(1.0, 0.2, aT, mech));
      for (double a : {1e-2, 1e-1, 1.0, 1e1, 1e2, 1e3, 1e4}) {
        LoopSpec s = make(a, 0.2, aT, mech);
        size_run(s, t1);
        Emulator em(s);
        ResponseRecorder rec(em.spec());
        ASSERT_TRUE(em.run(&rec).completed);
        const Measurement m = measure(rec, s.frame(), s.a, s.zeta);
        const std::string what =
            std::string(name(mech)) + " aT " + std::to_string(aT) + " a " + std::to_string(a);
        ASSERT_TRUE(m.ok && m.oscillatory) << what << ": " << m.message;
        EXPECT_NEAR(m.figures.zeta_hat, t1.figures.zeta_hat, 1e-6) << what;
        EXPECT_NEAR(m.figures.freq_ratio / t1.figures.freq_ratio, 1.0, 1e-6) << what;
      }
    }
}

}  // namespace
