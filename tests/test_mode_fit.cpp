// Tests of fit_dominant_mode (include/hybridsim/mode_fit.hpp) on signals synthesised
// from known z-roots: y_n = sum_i Re(c_i z_i^n), the sampled response of a loop whose
// true discrete-time roots are z_i. The principal pair is z1 = exp(s T) perturbed; the
// extraneous roots are those of the characteristic polynomials A.1 / B.1 (computed here
// independently, by companion-matrix eigenvalues) or chosen by hand up to |z| = 0.95.
// Conventions: a = 2 pi (1 Hz loop), 10 s records, sigma = ln|z1| / T,
// omega = arg(z1) / T, zeta_hat = -sigma / a.
#include "hybridsim/analysis/mode_fit.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <complex>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace {

using hybridsim::fit_dominant_mode;
using hybridsim::ModeFit;
using hybridsim::ModeFitOptions;
using cplx = std::complex<double>;

constexpr double kA = 2 * std::numbers::pi;  // loop natural frequency, rad/s

struct Mode {
  cplx z;  // z-root (a real root has Im z = 0 and a real amplitude)
  cplx c;  // amplitude: contributes Re(c z^n)
};

std::vector<double> synth(const std::vector<Mode>& modes, std::size_t n_samples) {
  std::vector<double> y(n_samples, 0.0);
  for (const Mode& m : modes) {
    const cplx lz = std::log(m.z);
    for (std::size_t n = 0; n < n_samples; ++n) {
      y[n] += (m.c * std::exp(lz * static_cast<double>(n))).real();
    }
  }
  return y;
}

/// Roots of a real polynomial, highest power first.
std::vector<cplx> poly_roots(const std::vector<double>& c) {
  const int n = static_cast<int>(c.size()) - 1;
  Eigen::MatrixXd comp = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) comp(0, i) = -c[static_cast<std::size_t>(i) + 1] / c[0];
  for (int i = 1; i < n; ++i) comp(i, i - 1) = 1;
  Eigen::EigenSolver<Eigen::MatrixXd> es(comp, false);
  std::vector<cplx> r;
  for (int i = 0; i < n; ++i) r.push_back(es.eigenvalues()(i));
  return r;
}

/// The loop's modes from a characteristic polynomial: the principal root (nearest
/// exp(s T), Im > 0) with amplitude 1, the others (one of each conjugate pair) with
/// amplitude ~0.3. Returns false if a root is on or outside the unit circle.
bool loop_modes(const std::vector<double>& poly, double zeta, double aT, std::vector<Mode>& modes, cplx& z1) {
  const std::vector<cplx> r = poly_roots(poly);
  const cplx nominal = std::exp(cplx(-zeta * aT, aT * std::sqrt(1 - zeta * zeta)));
  std::size_t ip = r.size();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (std::abs(r[i]) >= 1) return false;
    if (r[i].imag() > 0 && std::abs(r[i] - nominal) < best) {
      best = std::abs(r[i] - nominal);
      ip = i;
    }
  }
  if (ip == r.size()) return false;
  z1 = r[ip];
  modes = {{z1, cplx(0.8, 0.6)}};
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (i == ip || r[i].imag() < 0) continue;
    modes.push_back({r[i], r[i].imag() == 0 ? cplx(0.3, 0) : cplx(0.2, -0.1)});
  }
  return true;
}

/// A.1 (no updating): z^3 - 2z^2 + (1 + 2 zeta aT + (aT)^2/2) z - 2 zeta aT + (aT)^2/2.
std::vector<double> poly_a1(double zeta, double aT) {
  return {1, -2, 1 + 2 * zeta * aT + aT * aT / 2, -2 * zeta * aT + aT * aT / 2};
}
/// B.1 (updating): z^4 - 2z^3 + (1 + 5 zeta aT + 2 (aT)^2) z^2 - (8 zeta aT + (aT)^2) z
/// + 3 zeta aT.
std::vector<double> poly_b1(double zeta, double aT) {
  return {1, -2, 1 + 5 * zeta * aT + 2 * aT * aT, -(8 * zeta * aT + aT * aT), 3 * zeta * aT};
}

std::size_t samples_for(double aT) { return static_cast<std::size_t>(10.0 * kA / aT); }

/// Deterministic standard normal deviates (mt19937_64 is fully specified; Box-Muller).
class Gauss {
 public:
  explicit Gauss(std::uint64_t seed) : gen_(seed) {}
  double operator()() {
    const double u1 = (static_cast<double>(gen_() >> 11) + 0.5) / 9007199254740992.0;
    const double u2 = static_cast<double>(gen_() >> 11) / 9007199254740992.0;
    return std::sqrt(-2 * std::log(u1)) * std::cos(2 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 gen_;
};

void quantize(std::vector<double>& y, double q) {
  for (double& v : y) v = std::round(v / q) * q;
}

struct Errors {
  double omega_rel;  // |omega - omega_true| / omega_true
  double zeta_abs;   // |zeta_hat - zeta_hat_true|
};

Errors errors(const ModeFit& f, cplx z1, double T) {
  const cplx s = std::log(z1) / T;
  return {std::abs(f.omega - s.imag()) / s.imag(), std::abs(f.sigma - s.real()) / kA};
}

std::string describe(const ModeFit& f) {
  return "ok=" + std::to_string(f.ok) + " sigma=" + std::to_string(f.sigma) +
         " omega=" + std::to_string(f.omega) + " stride=" + std::to_string(f.stride) +
         " order=" + std::to_string(f.order) + " msg='" + f.message + "'";
}

// ---------------------------------------------------------------------------------
// Noise-free accuracy

TEST(ModeFitExact, PrincipalPairWithRealExtraneousRootA1) {
  for (double aT : {0.001, 0.01, 0.1, 0.3}) {
    for (double zeta : {0.05, 0.2, 0.5, 0.9}) {
      if (aT == 0.001 && zeta != 0.05 && zeta != 0.9) continue;  // keep the suite fast
      std::vector<Mode> modes;
      cplx z1;
      if (!loop_modes(poly_a1(zeta, aT), zeta, aT, modes, z1)) continue;  // unstable
      const double T = aT / kA;
      const ModeFit f = fit_dominant_mode(synth(modes, samples_for(aT)), T);
      SCOPED_TRACE("aT=" + std::to_string(aT) + " zeta=" + std::to_string(zeta) + " " + describe(f));
      ASSERT_TRUE(f.ok);
      EXPECT_TRUE(f.oscillatory);
      EXPECT_FALSE(f.divergent);
      const Errors e = errors(f, z1, T);
      EXPECT_LT(e.omega_rel, 1e-8);
      EXPECT_LT(e.zeta_abs, 1e-8);
      // Clean data: the reported uncertainty is at the round-off level.
      EXPECT_LT(f.sigma_uncertainty / kA, 1e-9);
      EXPECT_LT(f.omega_uncertainty / f.omega, 1e-9);
    }
  }
}

TEST(ModeFitExact, PrincipalPairWithExtraneousPairB1) {
  for (double aT : {0.001, 0.01, 0.1, 0.3, 0.5}) {
    for (double zeta : {0.05, 0.3, 0.7, 0.9}) {
      if (aT == 0.001 && zeta != 0.3) continue;
      std::vector<Mode> modes;
      cplx z1;
      if (!loop_modes(poly_b1(zeta, aT), zeta, aT, modes, z1)) continue;
      const double T = aT / kA;
      const ModeFit f = fit_dominant_mode(synth(modes, samples_for(aT)), T);
      SCOPED_TRACE("aT=" + std::to_string(aT) + " zeta=" + std::to_string(zeta) + " " + describe(f));
      ASSERT_TRUE(f.ok);
      EXPECT_TRUE(f.oscillatory);
      const Errors e = errors(f, z1, T);
      EXPECT_LT(e.omega_rel, 1e-8);
      EXPECT_LT(e.zeta_abs, 1e-8);
    }
  }
}

// Large frames up to the stability limit: 41..125 samples per record, with slow
// extraneous modes (|z| up to 0.95) fitted as modes of their own.
TEST(ModeFitExact, LargeFramesWithSlowExtraneousModes) {
  const std::vector<double> reals = {0.0, 0.05, 0.5, 0.9, -0.5};
  const std::vector<cplx> pairs = {0.0,
                                   std::polar(0.1, 1.6),
                                   std::polar(0.5, 1.3),
                                   std::polar(0.9, 1.6),
                                   std::polar(0.95, 1.6),
                                   std::polar(0.9, 2.0)};
  int cases = 0;
  for (double aT : {0.5, 1.0, 1.5}) {
    for (double zeta : {0.05, 0.3, 0.7, 0.9}) {
      for (double xr : reals) {
        for (cplx xp : pairs) {
          const double T = aT / kA;
          const cplx s(-zeta * kA, kA * std::sqrt(1 - zeta * zeta));
          const cplx z1 = std::exp(s * T);
          std::vector<Mode> modes = {{z1, cplx(0.8, 0.6)}};
          if (xr != 0) modes.push_back({xr, 0.3});
          if (xp != 0.0) modes.push_back({xp, cplx(0.2, -0.1)});
          const ModeFit f = fit_dominant_mode(synth(modes, samples_for(aT)), T);
          SCOPED_TRACE("aT=" + std::to_string(aT) + " zeta=" + std::to_string(zeta) + " xr=" +
                       std::to_string(xr) + " |xp|=" + std::to_string(std::abs(xp)) + " " + describe(f));
          ASSERT_TRUE(f.ok);
          const Errors e = errors(f, z1, T);
          EXPECT_LT(e.omega_rel, 1e-8);
          EXPECT_LT(e.zeta_abs, 1e-8);
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, 3 * 4 * 5 * 6);
}

TEST(ModeFitExact, DcOffsetDoesNotHideThePair) {
  const double T = 0.01;
  std::vector<double> y = synth({{std::exp(cplx(-0.3, 6.0) * T), cplx(0.8, 0.6)}}, 1000);
  for (double& v : y) v += 0.7;
  const ModeFit f = fit_dominant_mode(y, T);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_NEAR(f.sigma, -0.3, 1e-9);
  EXPECT_NEAR(f.omega, 6.0, 1e-9);
}

TEST(ModeFitExact, ShortRecords) {
  // 8..40 samples of a mode advancing 0.06 rad per sample, and 40 samples at 1.8 rad.
  for (std::size_t n : {8, 12, 20, 40}) {
    const double T = 0.01;
    const ModeFit f = fit_dominant_mode(synth({{std::exp(cplx(-0.3, 6.0) * T), 1.0}}, n), T);
    ASSERT_TRUE(f.ok) << n << " " << describe(f);
    EXPECT_NEAR(f.sigma, -0.3, 1e-8);
    EXPECT_NEAR(f.omega, 6.0, 1e-8);
  }
  const double T = 0.3;
  const ModeFit f = fit_dominant_mode(synth({{std::exp(cplx(-0.3, 6.0) * T), 1.0}}, 40), T);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_NEAR(f.omega, 6.0, 1e-9);
}

// ---------------------------------------------------------------------------------
// Stride

TEST(ModeFitStride, MillionSamplesTinyFrameChoosesStride) {
  const double aT = 1e-5, zeta = 0.3, T = aT / kA;
  const cplx s(-zeta * kA, kA * std::sqrt(1 - zeta * zeta));
  // Principal pair plus the fast extraneous pair of B.1 (|z| ~ sqrt(3 zeta aT)).
  std::vector<Mode> modes = {{std::exp(s * T), cplx(0.8, 0.6)},
                             {std::polar(std::sqrt(3 * zeta * aT), std::numbers::pi / 2), cplx(0.3, 0.1)}};
  std::vector<double> y = synth(modes, 1000000);
  const ModeFit f = fit_dominant_mode(y, T);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_GT(f.stride, 1000u);
  const double step = std::abs(s) * static_cast<double>(f.stride) * T;  // rad per used sample
  EXPECT_GT(step, 0.05);
  EXPECT_LT(step, 1.5);
  EXPECT_GT(f.samples_used, 500000u);
  EXPECT_LT(std::abs(f.omega - s.imag()) / s.imag(), 1e-8);
  EXPECT_LT(std::abs(f.sigma - s.real()) / kA, 1e-8);

  // Quantized to 1e-4 the estimate degrades but stays within its uncertainty.
  quantize(y, 1e-4);
  const ModeFit q = fit_dominant_mode(y, T);
  ASSERT_TRUE(q.ok) << describe(q);
  EXPECT_GT(q.sigma_uncertainty, 100 * f.sigma_uncertainty);
  EXPECT_LT(std::abs(q.sigma - s.real()), 4 * q.sigma_uncertainty);
  EXPECT_LT(std::abs(q.omega - s.imag()), 4 * q.omega_uncertainty);
  EXPECT_LT(std::abs(q.omega - s.imag()) / s.imag(), 1e-4);
}

TEST(ModeFitStride, ExplicitStrideSkipAndOrderAreHonoured) {
  const double aT = 0.01, T = aT / kA;
  const cplx s(-0.2 * kA, kA * std::sqrt(1 - 0.04));
  const std::vector<double> y = synth({{std::exp(s * T), 1.0}, {0.02, 0.5}}, samples_for(aT));
  ModeFitOptions opt;
  opt.stride = 7;
  opt.skip = 10;
  opt.order = 3;
  const ModeFit f = fit_dominant_mode(y, T, opt);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_EQ(f.stride, 7u);
  EXPECT_EQ(f.skip, 10);
  EXPECT_EQ(f.order, 3u);
  EXPECT_NEAR(f.omega, s.imag(), 1e-8 * s.imag());
  EXPECT_NEAR(f.sigma, s.real(), 1e-8 * kA);
}

TEST(ModeFitStride, WeakFastPairIsNotAliased) {
  // A slow real mode dominates the sample-to-sample differences, so the first stride
  // guess aliases the weak 20 rad/s pair; the cross-check at another stride catches it.
  const double T = 0.001;
  std::vector<double> y(20000);
  for (std::size_t n = 0; n < y.size(); ++n) {
    const double t = static_cast<double>(n) * T;
    y[n] = std::exp(-0.05 * t) + 0.1 * std::exp(-0.2 * t) * std::cos(20 * t + 0.3);
  }
  const ModeFit f = fit_dominant_mode(y, T);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_TRUE(f.oscillatory);
  EXPECT_NEAR(f.omega, 20.0, 1e-8);
  EXPECT_NEAR(f.sigma, -0.2, 1e-8);
}

TEST(ModeFitStride, OmegaHintSelectsThePrincipalPair) {
  // Near the stability limit an extraneous pair at |z| = 0.97 carries more energy than
  // a well-damped principal pair; omega_hint picks the principal one.
  const double aT = 0.5, zeta = 0.7, T = aT / kA;
  const cplx s(-zeta * kA, kA * std::sqrt(1 - zeta * zeta));
  const std::vector<double> y =
      synth({{std::exp(s * T), 0.5}, {std::polar(0.97, 1.6), 0.5}}, samples_for(aT));
  const ModeFit by_energy = fit_dominant_mode(y, T);
  ASSERT_TRUE(by_energy.ok);
  EXPECT_NEAR(by_energy.omega, 1.6 / T, 1e-8 / T);
  ModeFitOptions opt;
  opt.omega_hint = kA;
  const ModeFit hinted = fit_dominant_mode(y, T, opt);
  ASSERT_TRUE(hinted.ok) << describe(hinted);
  EXPECT_NEAR(hinted.omega, s.imag(), 1e-8 * s.imag());
  EXPECT_NEAR(hinted.sigma, s.real(), 1e-8 * kA);
}

TEST(ModeFitIdeal, NearestTheIdealRootWinsOverALargerExtraneousPair) {
  // The principal pair weak and far from the ideal frequency (as near the stability
  // limit), an extraneous pair strong and at a frequency nearer the ideal one: the
  // z-plane distance to e^{s_ideal T} still picks the principal pair.
  const double T = 0.08, zeta = 0.2;
  const cplx si(-zeta * kA, kA * std::sqrt(1 - zeta * zeta));
  const cplx zp = std::exp(cplx(-0.38, 10.6) * T), zx = std::exp(cplx(-9.2, 4.1) * T);
  const std::vector<double> y = synth({{zp, 0.2}, {zx, 1.0}}, 800);
  ModeFitOptions opt;
  opt.s_ideal = si;
  const ModeFit f = fit_dominant_mode(y, T, opt);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_NEAR(f.omega, 10.6, 1e-8);
  EXPECT_NEAR(f.sigma, -0.38, 1e-8);
  EXPECT_FALSE(f.ambiguous) << describe(f);
  ModeFitOptions by_freq;
  by_freq.omega_hint = si.imag();
  EXPECT_NEAR(fit_dominant_mode(y, T, by_freq).omega, 4.1, 1e-8);  // the old rule's pick
}

TEST(ModeFitIdeal, TwoNearEqualCandidatesAreBothNamed) {
  // Two pairs at nearly the same z-plane distance from the ideal root.
  const double T = 0.01;
  const cplx si(-0.2 * kA, kA * std::sqrt(1 - 0.04));
  const cplx zi = std::exp(si * T);
  const cplx z1 = zi * std::polar(1.0, 0.02), z2 = zi * std::polar(1.0, -0.021);
  const std::vector<double> y = synth({{z1, 1.0}, {z2, 1.0}}, 3000);
  ModeFitOptions opt;
  opt.s_ideal = si;
  const ModeFit f = fit_dominant_mode(y, T, opt);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_TRUE(f.ambiguous);
  EXPECT_NEAR(f.omega, std::arg(z1) / T, 1e-6);
  EXPECT_NEAR(f.alt_omega, std::arg(z2) / T, 1e-6);
  EXPECT_NEAR(f.alt_sigma, std::log(std::abs(z2)) / T, 1e-6);
}

TEST(ModeFitIdeal, SplitPairIsReportedByBothRealRootsSlowerFirst) {
  const double T = 0.05;
  const cplx si(-0.9 * kA, kA * std::sqrt(1 - 0.81));
  const std::vector<double> y = synth({{0.93, 1.0}, {0.75, -0.6}}, 600);
  ModeFitOptions opt;
  opt.s_ideal = si;
  const ModeFit f = fit_dominant_mode(y, T, opt);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_FALSE(f.oscillatory);
  ASSERT_EQ(f.real_roots.size(), 2u);
  EXPECT_NEAR(f.real_roots[0].z, 0.93, 1e-9);
  EXPECT_NEAR(f.real_roots[1].z, 0.75, 1e-9);
  EXPECT_NEAR(f.sigma, std::log(0.93) / T, 1e-8);
}

// ---------------------------------------------------------------------------------
// Quantization and noise

TEST(ModeFitNoise, QuantizationWithinUncertainty) {
  struct Case {
    double aT, zeta;
    double xr;
    cplx xp;
  };
  for (const Case c :
       {Case{0.001, 0.1, 0.0, 0.0}, Case{0.01, 0.3, 0.0, 0.0}, Case{0.1, 0.2, 0.2, 0.0},
        Case{0.5, 0.1, 0.0, std::polar(0.9, 1.6)}, Case{1.0, 0.05, 0.3, std::polar(0.9, 1.5)}}) {
    const double T = c.aT / kA;
    const cplx s(-c.zeta * kA, kA * std::sqrt(1 - c.zeta * c.zeta));
    std::vector<Mode> modes = {{std::exp(s * T), cplx(0.8, 0.6)}};
    if (c.xr != 0) modes.push_back({c.xr, 0.3});
    if (c.xp != 0.0) modes.push_back({c.xp, cplx(0.2, -0.1)});
    std::vector<double> y = synth(modes, samples_for(c.aT));
    const ModeFit clean = fit_dominant_mode(y, T);
    quantize(y, 1e-4);
    const ModeFit f = fit_dominant_mode(y, T);
    SCOPED_TRACE("aT=" + std::to_string(c.aT) + " zeta=" + std::to_string(c.zeta) + " " + describe(f));
    ASSERT_TRUE(clean.ok);
    ASSERT_TRUE(f.ok);
    EXPECT_TRUE(f.oscillatory);
    // The uncertainty grew with the quantization ...
    EXPECT_GT(f.sigma_uncertainty, 100 * clean.sigma_uncertainty);
    EXPECT_GT(f.omega_uncertainty, 100 * clean.omega_uncertainty);
    EXPECT_GT(f.residual_rms, 1e-5);
    // ... and covers the error.
    EXPECT_LT(std::abs(f.sigma - s.real()), 4 * f.sigma_uncertainty);
    EXPECT_LT(std::abs(f.omega - s.imag()), 4 * f.omega_uncertainty);
    EXPECT_LT(std::abs(f.omega - s.imag()) / s.imag(), 1e-3);
    EXPECT_LT(std::abs(f.sigma - s.real()) / kA, 1e-3);
  }
}

TEST(ModeFitNoise, GaussianNoiseUncertaintyIsCalibrated) {
  // 24 noise realisations: the RMS error is of the order of the reported 1-sigma
  // uncertainty (not 10x smaller, not 3x larger), and no error exceeds 5 of them.
  const double aT = 0.1, zeta = 0.2, T = aT / kA, noise = 1e-3;
  const cplx s(-zeta * kA, kA * std::sqrt(1 - zeta * zeta));
  const std::vector<double> y0 = synth({{std::exp(s * T), cplx(0.8, 0.6)}, {0.2, 0.3}}, samples_for(aT));
  Gauss g(12345);
  double es2 = 0, eo2 = 0, us = 0, uo = 0;
  const int trials = 24;
  for (int t = 0; t < trials; ++t) {
    std::vector<double> y = y0;
    for (double& v : y) v += noise * g();
    const ModeFit f = fit_dominant_mode(y, T);
    ASSERT_TRUE(f.ok) << describe(f);
    const double ds = f.sigma - s.real(), dom = f.omega - s.imag();
    EXPECT_LT(std::abs(ds), 5 * f.sigma_uncertainty);
    EXPECT_LT(std::abs(dom), 5 * f.omega_uncertainty);
    es2 += ds * ds;
    eo2 += dom * dom;
    us += f.sigma_uncertainty;
    uo += f.omega_uncertainty;
  }
  const double ratio_s = std::sqrt(es2 / trials) / (us / trials);
  const double ratio_o = std::sqrt(eo2 / trials) / (uo / trials);
  EXPECT_GT(ratio_s, 0.3);
  EXPECT_LT(ratio_s, 3.0);
  EXPECT_GT(ratio_o, 0.3);
  EXPECT_LT(ratio_o, 3.0);
  // 1e-3 noise on a unit response: ~1e-4 relative.
  EXPECT_LT(uo / trials / s.imag(), 1e-3);
}

TEST(ModeFitNoise, UncertaintyGrowsWithNoise) {
  const double aT = 0.01, zeta = 0.3, T = aT / kA;
  const cplx s(-zeta * kA, kA * std::sqrt(1 - zeta * zeta));
  const std::vector<double> y0 = synth({{std::exp(s * T), cplx(0.8, 0.6)}}, samples_for(aT));
  double prev = -1;
  for (double noise : {0.0, 1e-6, 1e-4, 1e-2}) {
    Gauss g(7);
    std::vector<double> y = y0;
    for (double& v : y) v += noise * g();
    const ModeFit f = fit_dominant_mode(y, T);
    ASSERT_TRUE(f.ok) << noise << " " << describe(f);
    EXPECT_GT(f.omega_uncertainty, prev) << noise;
    EXPECT_LT(std::abs(f.omega - s.imag()), 5 * f.omega_uncertainty + 1e-12) << noise;
    prev = f.omega_uncertainty;
  }
}

// ---------------------------------------------------------------------------------
// Divergent, marginal, overdamped

TEST(ModeFitDivergence, ExceedsLimit) {
  const double T = 0.01;
  const std::vector<double> y = synth({{std::exp(cplx(0.5, 6.0) * T), cplx(0.8, 0.6)}}, 5000);
  long first = -1;
  for (std::size_t n = 0; n < y.size(); ++n) {
    if (std::abs(y[n]) > 1e6) {
      first = static_cast<long>(n);
      break;
    }
  }
  ASSERT_GT(first, 0);
  const ModeFit f = fit_dominant_mode(y, T);
  EXPECT_FALSE(f.ok);
  EXPECT_TRUE(f.divergent);
  EXPECT_EQ(f.diverged_at, first);
  EXPECT_FALSE(f.message.empty());
  // The growth rate from the samples before the limit; never a decaying fit.
  EXPECT_NEAR(f.sigma, 0.5, 1e-8);
  EXPECT_NEAR(f.omega, 6.0, 1e-8);

  ModeFitOptions opt;
  opt.divergence_limit = 10;
  const ModeFit g = fit_dominant_mode(y, T, opt);
  EXPECT_TRUE(g.divergent);
  EXPECT_LT(g.diverged_at, first);
  EXPECT_GT(g.sigma, 0);
}

TEST(ModeFitDivergence, GrowingEnvelopeBelowLimit) {
  const double T = 0.01;
  const ModeFit f = fit_dominant_mode(synth({{std::exp(cplx(0.05, 6.0) * T), cplx(0.8, 0.6)}}, 1000), T);
  EXPECT_FALSE(f.ok);
  EXPECT_TRUE(f.divergent);
  EXPECT_EQ(f.diverged_at, -1);
  EXPECT_NEAR(f.sigma, 0.05, 1e-9);
  EXPECT_FALSE(f.message.empty());
}

TEST(ModeFitDivergence, WeakGrowingExtraneousMode) {
  // A decaying principal pair plus a weak real mode growing at 0.9 1/s.
  const double T = 0.01;
  const ModeFit f =
      fit_dominant_mode(synth({{std::exp(cplx(-0.3, 6.0) * T), 1.0}, {std::exp(0.9 * T), 1e-3}}, 1000), T);
  EXPECT_FALSE(f.ok);
  EXPECT_TRUE(f.divergent);
  EXPECT_NEAR(f.sigma, 0.9, 1e-8);
}

TEST(ModeFitDivergence, NonFiniteSample) {
  const double T = 0.01;
  std::vector<double> y = synth({{std::exp(cplx(-0.3, 6.0) * T), 1.0}}, 1000);
  y[500] = std::numeric_limits<double>::quiet_NaN();
  const ModeFit f = fit_dominant_mode(y, T);
  EXPECT_FALSE(f.ok);
  EXPECT_TRUE(f.divergent);
  EXPECT_EQ(f.diverged_at, 500);
  EXPECT_FALSE(f.message.empty());
  EXPECT_EQ(f.sigma, 0.0);  // the samples before it decay: no growth rate to report
  y[500] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(fit_dominant_mode(y, T).diverged_at, 500);
}

TEST(ModeFitDivergence, UndampedIsNotDivergent) {
  const double T = 0.01;
  const ModeFit f = fit_dominant_mode(synth({{std::exp(cplx(0.0, 6.0) * T), 1.0}}, 1000), T);
  ASSERT_TRUE(f.ok) << describe(f);
  EXPECT_FALSE(f.divergent);
  EXPECT_NEAR(f.sigma, 0.0, 1e-10);
  EXPECT_NEAR(f.omega, 6.0, 1e-10);
}

TEST(ModeFitOverdamped, DominantRealMode) {
  for (double zeta : {1.0, 1.01, 1.5, 2.0}) {
    const double T = 0.01 / kA;
    const double root = std::sqrt(zeta * zeta - 1);
    const double r1 = -kA * (zeta - root), r2 = -kA * (zeta + root);
    std::vector<double> y(samples_for(0.01));
    for (std::size_t n = 0; n < y.size(); ++n) {
      const double t = static_cast<double>(n) * T;
      y[n] = zeta == 1.0 ? (1 + 2 * kA * t) * std::exp(-kA * t)
                         : 1.5 * std::exp(r1 * t) - 0.5 * std::exp(r2 * t);
    }
    const ModeFit f = fit_dominant_mode(y, T);
    SCOPED_TRACE("zeta=" + std::to_string(zeta) + " " + describe(f));
    ASSERT_TRUE(f.ok);
    EXPECT_FALSE(f.oscillatory);
    EXPECT_EQ(f.omega, 0.0);
    EXPECT_FALSE(f.divergent);
    // The slow root (the double root at zeta = 1).
    EXPECT_NEAR(f.sigma, r1, 1e-8 * kA);
  }
}

// ---------------------------------------------------------------------------------
// Degenerate input

void expect_clean_failure(const ModeFit& f) {
  EXPECT_FALSE(f.ok);
  EXPECT_FALSE(f.divergent);
  EXPECT_FALSE(f.message.empty());
  EXPECT_TRUE(std::isfinite(f.sigma));
  EXPECT_TRUE(std::isfinite(f.omega));
  EXPECT_TRUE(std::isfinite(f.sigma_uncertainty));
  EXPECT_TRUE(std::isfinite(f.omega_uncertainty));
}

TEST(ModeFitDegenerate, TooFewSamples) {
  const double T = 0.01;
  expect_clean_failure(fit_dominant_mode({}, T));
  expect_clean_failure(fit_dominant_mode({1.0}, T));
  expect_clean_failure(fit_dominant_mode(synth({{std::exp(cplx(-0.3, 6.0) * T), 1.0}}, 5), T));
  ModeFitOptions opt;
  opt.skip = 995;
  expect_clean_failure(fit_dominant_mode(synth({{std::exp(cplx(-0.3, 6.0) * T), 1.0}}, 1000), T, opt));
}

TEST(ModeFitDegenerate, ZeroAndConstantSignals) {
  const ModeFit zero = fit_dominant_mode(std::vector<double>(1000, 0.0), 0.01);
  expect_clean_failure(zero);
  EXPECT_NE(zero.message.find("zero"), std::string::npos);
  const ModeFit constant = fit_dominant_mode(std::vector<double>(1000, 2.5), 0.01);
  expect_clean_failure(constant);
  EXPECT_NE(constant.message.find("constant"), std::string::npos);
}

TEST(ModeFitDegenerate, BadSampleInterval) {
  const std::vector<double> y = synth({{std::exp(cplx(-0.3, 6.0) * 0.01), 1.0}}, 1000);
  expect_clean_failure(fit_dominant_mode(y, 0.0));
  expect_clean_failure(fit_dominant_mode(y, -0.01));
  expect_clean_failure(fit_dominant_mode(y, std::numeric_limits<double>::quiet_NaN()));
}

TEST(ModeFitDegenerate, PureNoiseDoesNotCrash) {
  Gauss g(99);
  std::vector<double> y(5000);
  for (double& v : y) v = g();
  const ModeFit f = fit_dominant_mode(y, 0.01);
  EXPECT_TRUE(std::isfinite(f.sigma));
  EXPECT_TRUE(std::isfinite(f.omega));
  EXPECT_TRUE(std::isfinite(f.sigma_uncertainty));
  EXPECT_TRUE(std::isfinite(f.omega_uncertainty));
}

}  // namespace
