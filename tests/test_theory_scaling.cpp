// The theory does not depend on the loop's absolute frequency: at equal aT, zeta and
// ratios T_f/T, D/T, t_conv/T, h/T the loop is the same in dimensionless time, so every
// figure must agree from a = 1e-2 to 1e5 rad/s, and agree with a reference computed here
// by a different route: one frame of the loop simulated event by event in dimensionless
// time (a = 1, frame aT) on each basis state, with a long double Taylor exponential, and
// (paper timing) the roots of the printed polynomials A.1 and B.1.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Dense>

#include "hybridsim/analysis/frame_rate.hpp"
#include "hybridsim/theory/theory.hpp"

using namespace hybridsim;

namespace {

using ld = long double;
using MatL = Eigen::Matrix<ld, Eigen::Dynamic, Eigen::Dynamic>;
using VecL = Eigen::Matrix<ld, Eigen::Dynamic, 1>;

// One case, in ratios to the frame T.
struct ScalingCase {
  Mechanism mech = Mechanism::None;
  double zeta = 0.2, aT = 0.1;
  double tf_ratio = 0.5;       // T_f / T (filtered)
  double dac_ratio = 1.0;      // D / T
  double conv_ratio = 0.0;     // t_conv / T (no sample-hold when > 0)
  double horizon_ratio = NAN;  // h / T; NaN: the default T/2 + D (+ T_f)
  std::string name() const {
    char b[160];
    std::snprintf(b, sizeof b, "%s zeta %.3g aT %.6g D/T %.3g tconv/T %.3g h/T %.3g", to_string(mech), zeta,
                  aT, dac_ratio, conv_ratio, horizon_ratio);
    return b;
  }
};

LoopSpec spec_at(const ScalingCase& c, double a) {
  LoopSpec s = make_mechanism_loop(a, c.zeta, c.aT, c.mech, c.tf_ratio);
  const double T = s.frame();
  if (c.dac_ratio != 1.0) s.timing.dac_delay_s = c.dac_ratio * T;
  if (c.conv_ratio > 0) {
    s.adc.sample_hold = false;
    s.adc.conversion_time_s = c.conv_ratio * T;
  }
  if (!std::isnan(c.horizon_ratio)) s.update.horizon_s = c.horizon_ratio * T;
  return s;
}

// exp(A t) by Taylor series with scaling and squaring, in long double.
MatL expm(const MatL& A, ld t) {
  MatL X = A * t;
  int sq = 0;
  ld nrm = X.cwiseAbs().rowwise().sum().maxCoeff();
  while (nrm > 0.25L) X /= 2, nrm /= 2, ++sq;
  MatL E = MatL::Identity(A.rows(), A.cols()), term = E;
  for (int k = 1; k <= 30; ++k) {
    term = (term * X / static_cast<ld>(k)).eval();
    E += term;
  }
  for (int i = 0; i < sq; ++i) E = (E * E).eval();
  return E;
}

// The frame map of the built-in loop x'' = -c + f, c = a^2 x + 2 zeta a x', derived by hand
// in dimensionless time tau = a t: X = x, Y = x'/a, U = c/a^2, so X' = Y, Y' = -U, and the
// computer forms U = X_word + 2 zeta Y_word. Filter states W_k' = (V_k - W_k)/Tf, the
// filtered derivative (V_k - W_k)/Tf. State: [X, Y, (Wx, Wy), U, P (computed, pending),
// (Qx, Qy) previous words].
struct RefMap {
  MatL Psi;
};

MatL frame_map(const ScalingCase& c) {
  const bool filt = c.mech == Mechanism::Filtered, dig = c.mech == Mechanism::Digital,
             ana = c.mech == Mechanism::Analog;
  const bool upd = c.mech != Mechanism::None;
  const ld Tb = c.aT, Tf = static_cast<ld>(c.tf_ratio) * Tb, D = static_cast<ld>(c.dac_ratio) * Tb;
  const ld tc = static_cast<ld>(c.conv_ratio) * Tb;
  ld h = 0;
  if (upd)
    h = std::isnan(c.horizon_ratio) ? Tb / 2 + D + (filt ? Tf : 0) : static_cast<ld>(c.horizon_ratio) * Tb;
  const int na = filt ? 4 : 2;  // analog states
  const int iU = na, iP = na + 1, iQ = na + 2, dim = na + 2 + (dig ? 2 : 0);
  // Analog generator over [analog; U] with U constant.
  MatL G = MatL::Zero(na + 1, na + 1);
  G(0, 1) = 1;
  G(1, iU) = -1;
  if (filt) {
    G(2, 0) = 1 / Tf, G(2, 2) = -1 / Tf;
    G(3, 1) = 1 / Tf, G(3, 3) = -1 / Tf;
  }
  std::vector<std::pair<ld, MatL>> expms;  // every basis column advances by the same intervals
  auto advance = [&](VecL& s, ld dt) {
    if (dt <= 0) return;
    auto it = std::find_if(expms.begin(), expms.end(), [&](const auto& e) { return e.first == dt; });
    if (it == expms.end()) it = expms.insert(expms.end(), {dt, expm(G, dt)});
    const VecL y = it->second * s.head(na + 1);
    s.head(na + 1) = y;
  };
  auto word = [&](const VecL& s, int k) -> ld {
    const ld v = s(k);
    if (ana) return v + h * (k == 0 ? s(1) : -s(iU));
    if (filt) return v + h * (v - s(2 + k)) / Tf;
    return v;
  };
  const ld g = dig ? h / Tb : 0;
  const bool whole = c.dac_ratio == 1.0;
  MatL Psi(dim, dim);
  for (int j = 0; j < dim; ++j) {
    VecL s = VecL::Zero(dim);
    s(j) = 1;
    ld t = 0, w[2] = {0, 0};
    // Sample x at 0, x' at tc (both at 0 with sample-hold); a whole-frame DAC delay puts
    // the DAC at 0 just after the samples there, else at D, after the computation.
    w[0] = word(s, 0);
    if (tc == 0) w[1] = word(s, 1);
    if (whole) s(iU) = s(iP);
    if (tc > 0) {
      advance(s, tc);
      t = tc;
      w[1] = word(s, 1);
    }
    ld u0 = w[0], u1 = w[1];
    if (dig) {
      u0 = (1 + g) * w[0] - g * s(iQ);
      u1 = (1 + g) * w[1] - g * s(iQ + 1);
      s(iQ) = w[0], s(iQ + 1) = w[1];
    }
    s(iP) = u0 + 2 * static_cast<ld>(c.zeta) * u1;
    if (!whole) {
      advance(s, D - t);
      t = D;
      s(iU) = s(iP);
    }
    advance(s, Tb - t);
    Psi.col(j) = s;
  }
  return Psi;
}

struct Figures {
  bool oscillatory = false, split = false;
  double freq_ratio = NAN, zeta_hat = NAN, a_hat_ratio = NAN, zeta_std = NAN, max_abs = 0;
  std::vector<double> real_z;
};

// Figures of the principal root (dimensionless: a = 1, frame aT), the root defined by
// continuity in the frame time: the roots of the map at aT k/N, k = 1..N, are followed
// from the smallest frame (where the pair is the one nearest e^{s_ideal aT}, unambiguous)
// by assigning, at each step, the distinct roots nearest the tracked ones' linear
// extrapolation in z. `roots_at(aT)` gives the map's nonzero roots at a frame.
using RootsAt = std::function<std::vector<std::complex<ld>>(double)>;
constexpr int kTrackSteps = 400;

Figures tracked_figures(const RootsAt& roots_at, double zeta, double aT) {
  Figures f;
  const std::complex<ld> s_ideal(-zeta, std::sqrt(1.0L - zeta * zeta));
  std::vector<std::complex<ld>> roots = roots_at(aT / kTrackSteps);
  // The start: the root nearest e^{s_ideal aT/N} with Im >= 0, and its conjugate.
  const std::complex<ld> t0 = std::exp(s_ideal * static_cast<ld>(aT / kTrackSteps));
  std::size_t b = 0;
  for (std::size_t i = 1; i < roots.size(); ++i)
    if (std::abs(roots[i] - t0) < std::abs(roots[b] - t0)) b = i;
  std::array<std::complex<ld>, 2> cur = {roots[b], std::conj(roots[b])}, prev = cur;
  for (int k = 2; k <= kTrackSteps; ++k) {
    roots = roots_at(aT * k / kTrackSteps);
    std::array<std::complex<ld>, 2> pred;
    for (int m = 0; m < 2; ++m) pred[m] = k == 2 ? cur[m] : 2.0L * cur[m] - prev[m];
    ld best = 1e300L;
    std::size_t bi = 0, bj = 0;
    for (std::size_t i = 0; i < roots.size(); ++i)
      for (std::size_t j = 0; j < roots.size(); ++j) {
        if (i == j) continue;
        const ld d = std::abs(roots[i] - pred[0]) + std::abs(roots[j] - pred[1]);
        if (d < best) best = d, bi = i, bj = j;
      }
    prev = cur;
    cur = {roots[bi], roots[bj]};
  }
  roots = roots_at(aT);
  for (const auto& r : roots) f.max_abs = std::max(f.max_abs, static_cast<double>(std::abs(r)));
  auto is_real = [](std::complex<ld> z) { return std::abs(z.imag()) <= 1e-15L * std::abs(z); };
  if (!is_real(cur[0]) && !is_real(cur[1])) {
    const std::complex<ld> z = cur[0].imag() > 0 ? cur[0] : cur[1];
    f.oscillatory = true;
    const ld sigma = std::log(std::abs(z)) / aT, omega = std::atan2(z.imag(), z.real()) / aT;
    f.freq_ratio = static_cast<double>(omega / std::sqrt(1.0L - zeta * zeta));
    f.zeta_hat = static_cast<double>(-sigma);
    f.a_hat_ratio = static_cast<double>(std::hypot(sigma, omega));
    f.zeta_std = static_cast<double>(-sigma / std::hypot(sigma, omega));
    return f;
  }
  // A split pair, both real roots slower first; past a second meeting one of them has
  // joined an extraneous root in a new complex pair and only the real one is left.
  f.split = true;
  for (const auto& z : cur)
    if (is_real(z)) f.real_z.push_back(static_cast<double>(z.real()));
  std::sort(f.real_z.begin(), f.real_z.end(), [](double x, double y) { return std::abs(x) > std::abs(y); });
  f.zeta_hat = -std::log(std::abs(f.real_z[0])) / aT;
  return f;
}

std::vector<std::complex<ld>> nonzero_eigenvalues(const MatL& Psi) {
  Eigen::EigenSolver<MatL> es(Psi, false);
  std::vector<std::complex<ld>> out;
  for (long i = 0; i < Psi.rows(); ++i)
    if (std::abs(es.eigenvalues()(i)) > 1e-12L) out.push_back(es.eigenvalues()(i));
  return out;
}

double reference_max_abs(const ScalingCase& c) {
  double m = 0;
  for (const auto& z : nonzero_eigenvalues(frame_map(c))) m = std::max(m, static_cast<double>(std::abs(z)));
  return m;
}

Figures reference(const ScalingCase& c) {
  return tracked_figures(
      [c](double aT) {
        ScalingCase at = c;
        at.aT = aT;
        return nonzero_eigenvalues(frame_map(at));
      },
      c.zeta, c.aT);
}

std::vector<ld> poly_a1(ld z, ld t) { return {1, -2, 1 + 2 * z * t + t * t / 2, -2 * z * t + t * t / 2}; }
std::vector<ld> poly_b1(ld z, ld t) {
  return {1, -2, 1 + 5 * z * t + 2 * t * t, -(8 * z * t + t * t), 3 * z * t};
}

// Roots of a monic polynomial (highest power first) as eigenvalues of its companion
// matrix, each polished by Newton's method in long double.
std::vector<std::complex<ld>> poly_roots_ld(const std::vector<ld>& p) {
  const long n = static_cast<long>(p.size()) - 1;
  MatL Cm = MatL::Zero(n, n);
  for (long j = 0; j < n; ++j) Cm(0, j) = -p[static_cast<std::size_t>(j + 1)];
  for (long i = 1; i < n; ++i) Cm(i, i - 1) = 1;
  Eigen::EigenSolver<MatL> es(Cm, false);
  std::vector<std::complex<ld>> out;
  for (long i = 0; i < n; ++i) {
    std::complex<ld> z = es.eigenvalues()(i);
    for (int it = 0; it < 4; ++it) {
      std::complex<ld> v = 0, dv = 0;
      for (ld c : p) dv = dv * z + v, v = v * z + c;
      if (std::abs(dv) == 0) break;
      z -= v / dv;
    }
    out.push_back(z);
  }
  return out;
}

// The figures of a printed characteristic polynomial p(zeta, aT), followed in aT.
Figures poly_figures(std::vector<ld> (*poly)(ld, ld), double zeta, double aT) {
  return tracked_figures([&](double t) { return poly_roots_ld(poly(zeta, t)); }, zeta, aT);
}

Figures figures_of_product(const TheoryResult& t, double zeta) {
  Figures f;
  f.max_abs = t.max_abs_root;
  f.oscillatory = t.oscillatory;
  f.split = t.split;
  if (t.principal < 0) return f;
  f.zeta_hat = t.figures.zeta_hat;
  if (t.oscillatory) {
    f.freq_ratio = t.figures.freq_ratio;
    f.a_hat_ratio = t.figures.a_hat_ratio;
    f.zeta_std = t.figures.zeta_std;
  }
  for (int i : t.real_roots) f.real_z.push_back(t.roots[static_cast<std::size_t>(i)].z.real());
  (void)zeta;
  return f;
}

constexpr double kRel = 1e-10;

// |got - want| <= kRel |want| (NaN matches NaN: a figure that does not exist).
::testing::AssertionResult same(const char* what, double got, double want) {
  if (std::isnan(got) && std::isnan(want)) return ::testing::AssertionSuccess();
  if (std::abs(got - want) <= kRel * std::abs(want)) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << what << ": " << got << " vs " << want << " (rel " << std::abs(got - want) / std::abs(want) << ")";
}

void expect_same(const Figures& got, const Figures& want, const std::string& where) {
  SCOPED_TRACE(where);
  EXPECT_EQ(got.oscillatory, want.oscillatory);
  EXPECT_EQ(got.split, want.split);
  EXPECT_TRUE(same("freq_ratio", got.freq_ratio, want.freq_ratio));
  EXPECT_TRUE(same("zeta_hat", got.zeta_hat, want.zeta_hat));
  EXPECT_TRUE(same("a_hat_ratio", got.a_hat_ratio, want.a_hat_ratio));
  EXPECT_TRUE(same("zeta_std", got.zeta_std, want.zeta_std));
  EXPECT_TRUE(same("max|z|", got.max_abs, want.max_abs));
  ASSERT_EQ(got.real_z.size(), want.real_z.size());
  for (std::size_t i = 0; i < got.real_z.size(); ++i)
    EXPECT_TRUE(same("real root", got.real_z[i], want.real_z[i]));
}

// The aT at which the reference first reaches max|z| = 1 scanning upward from 0.01
// (bisection), or 3 when it is stable that far.
double reference_stability_limit(ScalingCase c) {
  double lo = 0.01, hi = lo;
  for (;;) {
    hi = lo * 1.25;
    if (hi > 3) return 3;
    c.aT = hi;
    if (reference_max_abs(c) >= 1) break;
    lo = hi;
  }
  for (int i = 0; i < 50; ++i) {
    c.aT = std::sqrt(lo * hi);
    (reference_max_abs(c) < 1 ? lo : hi) = c.aT;
  }
  return lo;
}

const std::array<double, 7> kA = {1e-2, 1.0, 2 * M_PI, 1e2, 1e3, 1e4, 1e5};

// Every mechanism, with and without DAC delay, conversion time and horizon override, over
// zeta 0.02..0.95 and aT from 0.01 up to 0.95 of the mechanism's stability limit.
std::vector<ScalingCase> grid() {
  std::vector<ScalingCase> out;
  for (Mechanism m : all_mechanisms())
    for (double zeta : {0.02, 0.2, 0.5, 0.95}) {
      std::vector<ScalingCase> variants;
      ScalingCase base;
      base.mech = m;
      base.zeta = zeta;
      variants.push_back(base);
      ScalingCase d = base;
      d.dac_ratio = 0.6;
      variants.push_back(d);
      ScalingCase tc = base;
      tc.conv_ratio = 0.1;
      variants.push_back(tc);
      ScalingCase both = base;
      both.dac_ratio = 0.7, both.conv_ratio = 0.2;
      variants.push_back(both);
      if (m != Mechanism::None) {
        ScalingCase h = base;
        h.horizon_ratio = 1.2;
        variants.push_back(h);
      }
      if (m == Mechanism::Filtered) {
        ScalingCase f = base;
        f.tf_ratio = 0.1;
        variants.push_back(f);
      }
      for (ScalingCase v : variants) {
        const double lim = reference_stability_limit(v);
        for (double aT : {0.01, 0.1, 0.5 * lim, 0.9 * lim, 0.95 * lim}) {
          v.aT = aT;
          out.push_back(v);
        }
      }
    }
  return out;
}

}  // namespace

// The reference itself: at the paper's timing its roots are those of A.1 and B.1.
TEST(TheoryScaling, ReferenceMapReproducesA1AndB1) {
  for (double zeta : {0.02, 0.2, 0.7, 0.95})
    for (double aT : {0.01, 0.1, 0.5}) {
      ScalingCase c;
      c.zeta = zeta, c.aT = aT;
      c.mech = Mechanism::None;
      expect_same(reference(c), poly_figures(poly_a1, zeta, aT), "A.1 " + c.name());
      c.mech = Mechanism::Analog;
      expect_same(reference(c), poly_figures(poly_b1, zeta, aT), "B.1 " + c.name());
    }
}

// The product at every a, against the hand-derived reference and against A.1/B.1.
TEST(TheoryScaling, EveryFigureIsInvariantAndMatchesTheReference) {
  int cases = 0;
  for (const ScalingCase& c : grid()) {
    const Figures ref = reference(c);
    for (double a : kA) {
      const TheoryResult t = analyze(spec_at(c, a));
      expect_same(figures_of_product(t, c.zeta), ref, c.name() + " a " + std::to_string(a));
      ++cases;
    }
  }
  EXPECT_GT(cases, 2000);
}

TEST(TheoryScaling, PaperTimingMatchesClosedPolynomialsAtEveryFrequency) {
  for (double zeta : {0.02, 0.2, 0.5, 0.95})
    for (double aT : {0.001, 0.01, 0.1, 0.3, 0.7})
      for (double a : kA) {
        ScalingCase c;
        c.zeta = zeta, c.aT = aT, c.mech = Mechanism::None;
        expect_same(figures_of_product(analyze(spec_at(c, a)), zeta), poly_figures(poly_a1, zeta, aT),
                    "A.1 " + c.name() + " a " + std::to_string(a));
        c.mech = Mechanism::Analog;
        expect_same(figures_of_product(analyze(spec_at(c, a)), zeta), poly_figures(poly_b1, zeta, aT),
                    "B.1 " + c.name() + " a " + std::to_string(a));
      }
}

// The example: a 1.6 kHz loop with a 10 us frame is stable, as at 1 Hz.
TEST(TheoryScaling, FastFilteredLoopIsStable) {
  ScalingCase c;
  c.mech = Mechanism::Filtered, c.zeta = 0.2, c.aT = 0.1;
  const TheoryResult fast = analyze(spec_at(c, 1e4));
  const TheoryResult slow = analyze(spec_at(c, 2 * M_PI));
  EXPECT_TRUE(fast.stable);
  EXPECT_FALSE(fast.marginal);
  EXPECT_NEAR(fast.max_abs_root, 0.97715, 5e-6);
  EXPECT_NEAR(fast.max_abs_root, slow.max_abs_root, 1e-12);
}

// A loop given without a single a (a loop file: a and zeta NaN, the ideal pair read off
// A + B J C) is scaled from its model and frame alone: the same figures at every a.
TEST(TheoryScaling, LoopWithoutANamedFrequencyIsInvariantToo) {
  for (Mechanism m : all_mechanisms())
    for (double zeta : {0.05, 0.5}) {
      ScalingCase c;
      c.mech = m, c.zeta = zeta, c.aT = 0.2;
      const Figures ref = reference(c);
      for (double a : kA) {
        LoopSpec s = spec_at(c, a);
        s.a = s.zeta = NAN;
        const TheoryResult t = analyze(s);
        EXPECT_NEAR(t.a, a, 1e-12 * a);
        EXPECT_NEAR(t.zeta, zeta, 1e-12);
        expect_same(figures_of_product(t, zeta), ref, c.name() + " unnamed, a " + std::to_string(a));
      }
    }
}
