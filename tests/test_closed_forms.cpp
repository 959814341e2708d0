// Tests of the paper's closed forms (include/hybridsim/closed_forms.hpp) against
// the exact roots of the characteristic polynomials A.1 and B.1, and of the
// figures quoted in shared/paper/NOTES.md.
//
// Conventions (NOTES.md): a z-root maps to s = sigma + j omega by
// sigma = ln|z| / T, omega = atan2(Im z, Re z) / T.  With a = 1 we have T = aT.
// The "damped-frequency ratio" is omega_hat / (a sqrt(1-zeta^2)) (what series
// 3.3 / 4.1 give), "zeta_hat" is -sigma_hat / a (what 3.4 / 4.2 give).  The
// principal root is the root nearest exp(s_ideal T), s_ideal = a(-zeta + j sqrt(1-zeta^2)).
#include "hybridsim/theory/closed_forms.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace cf = hybridsim::closed_forms;
using cplx = std::complex<double>;

template <class Poly>
std::vector<cplx> roots_of(const Poly& p) {
  return cf::poly_roots(std::vector<double>(p.begin(), p.end()));
}

cplx ideal_z(double zeta, double aT) { return std::exp(cplx(-zeta * aT, aT * std::sqrt(1.0 - zeta * zeta))); }

cplx nearest(const std::vector<cplx>& roots, cplx target) {
  return *std::min_element(roots.begin(), roots.end(),
                           [&](cplx x, cplx y) { return std::abs(x - target) < std::abs(y - target); });
}

// Exact principal root z_1 (positive imaginary part) of A.1 / B.1.
cplx exact_a1_principal(double zeta, double aT) {
  return nearest(roots_of(cf::poly_a1(zeta, aT)), ideal_z(zeta, aT));
}
cplx exact_b1_principal(double zeta, double aT) {
  return nearest(roots_of(cf::poly_b1(zeta, aT)), ideal_z(zeta, aT));
}

// Exact real extraneous root z_3 of A.1: the real root nearest 0.
double exact_a1_extraneous(double zeta, double aT) {
  const cplx z = nearest(roots_of(cf::poly_a1(zeta, aT)), cplx(0.0, 0.0));
  EXPECT_EQ(z.imag(), 0.0);
  return z.real();
}

// Exact extraneous root z_3 of B.1 with positive imaginary part.
cplx exact_b1_extraneous(double zeta, double aT) {
  const auto r = roots_of(cf::poly_b1(zeta, aT));
  // The extraneous pair sits near +-j sqrt(3 zeta aT), far from z = 1.
  return nearest(r, cplx(0.0, std::sqrt(3.0 * zeta * aT)));
}

// a = 1, T = aT.
double freq_ratio(cplx z, double zeta, double aT) {
  return std::atan2(z.imag(), z.real()) / aT / std::sqrt(1.0 - zeta * zeta);
}
double zeta_hat(cplx z, double aT) { return -std::log(std::abs(z)) / aT; }
cplx s_of(cplx z, double aT) { return cplx(std::log(std::abs(z)), std::atan2(z.imag(), z.real())) / aT; }

const std::vector<double> kSteps = {0.02, 0.01, 0.005, 0.0025};
const std::vector<double> kZetas = {0.05, 0.2, 0.5, 0.7, 0.9};

// Observed order log2(e(h)/e(h/2)) for each successive halving in kSteps must
// lie in [lo, hi].
void expect_order(const std::function<double(double)>& err, double lo, double hi, const std::string& what) {
  for (std::size_t k = 0; k + 1 < kSteps.size(); ++k) {
    const double e1 = std::abs(err(kSteps[k]));
    const double e2 = std::abs(err(kSteps[k + 1]));
    ASSERT_GT(e2, 0.0) << what;
    const double order = std::log2(e1 / e2);
    EXPECT_GE(order, lo) << what << " aT=" << kSteps[k] << "->" << kSteps[k + 1] << " e=" << e1 << "," << e2;
    EXPECT_LE(order, hi) << what << " aT=" << kSteps[k] << "->" << kSteps[k + 1] << " e=" << e1 << "," << e2;
  }
}

std::string tag(const char* name, double zeta) { return std::string(name) + " zeta=" + std::to_string(zeta); }

}  // namespace

// ---------------------------------------------------------------------------
// Polynomials and the root finder
// ---------------------------------------------------------------------------

TEST(ClosedFormsPoly, A1CoefficientsAsInNotes) {
  const double zeta = 0.3;
  const double h = 0.07;
  const auto p = cf::poly_a1(zeta, h);
  EXPECT_DOUBLE_EQ(p[0], 1.0);
  EXPECT_DOUBLE_EQ(p[1], -2.0);
  EXPECT_DOUBLE_EQ(p[2], 1.0 + 2.0 * zeta * h + h * h / 2.0);
  EXPECT_DOUBLE_EQ(p[3], -2.0 * zeta * h + h * h / 2.0);
}

TEST(ClosedFormsPoly, B1CoefficientsAsInNotes) {
  const double zeta = 0.3;
  const double h = 0.07;
  const auto p = cf::poly_b1(zeta, h);
  EXPECT_DOUBLE_EQ(p[0], 1.0);
  EXPECT_DOUBLE_EQ(p[1], -2.0);
  EXPECT_DOUBLE_EQ(p[2], 1.0 + 5.0 * zeta * h + 2.0 * h * h);
  EXPECT_DOUBLE_EQ(p[3], -(8.0 * zeta * h + h * h));
  EXPECT_DOUBLE_EQ(p[4], 3.0 * zeta * h);
}

TEST(ClosedFormsPoly, AtZeroFrameTimeTheLoopIsAPureDoubleIntegratorWithDelay) {
  // aT = 0: A.1 = z (z-1)^2, B.1 = z^2 (z-1)^2.
  const auto a = cf::poly_a1(0.4, 0.0);
  EXPECT_EQ(a[2], 1.0);
  EXPECT_EQ(a[3], 0.0);
  const auto b = cf::poly_b1(0.4, 0.0);
  EXPECT_EQ(b[2], 1.0);
  EXPECT_EQ(b[3], 0.0);
  EXPECT_EQ(b[4], 0.0);
}

TEST(ClosedFormsRoots, RealRootsOfMonicCubic) {
  // (z-1)(z-2)(z-3) = z^3 - 6z^2 + 11z - 6
  auto r = cf::poly_roots({1.0, -6.0, 11.0, -6.0});
  ASSERT_EQ(r.size(), 3u);
  std::sort(r.begin(), r.end(), [](cplx x, cplx y) { return x.real() < y.real(); });
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(r[k].real(), k + 1.0, 1e-12);
    EXPECT_EQ(r[k].imag(), 0.0);
  }
}

TEST(ClosedFormsRoots, LeadingCoefficientIsNormalisedAway) {
  // -2.5 (z-1)(z-2)(z-3) and 4 (z^2 + 1)(z + 0.5)
  auto r = cf::poly_roots({-2.5, 15.0, -27.5, 15.0});
  ASSERT_EQ(r.size(), 3u);
  std::sort(r.begin(), r.end(), [](cplx x, cplx y) { return x.real() < y.real(); });
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(std::abs(r[k] - cplx(k + 1.0, 0.0)), 0.0, 1e-12);
  }
  // 4 (z^3 + 0.5 z^2 + z + 0.5)
  auto c = cf::poly_roots({4.0, 2.0, 4.0, 2.0});
  ASSERT_EQ(c.size(), 3u);
  EXPECT_NEAR(std::abs(nearest(c, cplx(0.0, 1.0)) - cplx(0.0, 1.0)), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(nearest(c, cplx(0.0, -1.0)) - cplx(0.0, -1.0)), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(nearest(c, cplx(-0.5, 0.0)) - cplx(-0.5, 0.0)), 0.0, 1e-12);
}

TEST(ClosedFormsRoots, LowDegrees) {
  auto r1 = cf::poly_roots({2.0, -3.0});
  ASSERT_EQ(r1.size(), 1u);
  EXPECT_NEAR(r1[0].real(), 1.5, 1e-15);
  EXPECT_EQ(r1[0].imag(), 0.0);
  EXPECT_TRUE(cf::poly_roots({7.0}).empty());
}

TEST(ClosedFormsRoots, RejectsZeroLeadingCoefficient) {
  EXPECT_THROW(cf::poly_roots({0.0, 1.0, 2.0}), std::invalid_argument);
  EXPECT_THROW(cf::poly_roots({}), std::invalid_argument);
  EXPECT_THROW(cf::poly_roots({1.0, std::nan(""), 2.0}), std::invalid_argument);
}

TEST(ClosedFormsRoots, LoopRootsSatisfyTheirPolynomialsAndComeInConjugatePairs) {
  for (double zeta : kZetas) {
    for (double h : {0.1, 0.01, 0.001}) {
      const auto pa = cf::poly_a1(zeta, h);
      const auto pb = cf::poly_b1(zeta, h);
      const auto ra = roots_of(pa);
      const auto rb = roots_of(pb);
      ASSERT_EQ(ra.size(), 3u);
      ASSERT_EQ(rb.size(), 4u);
      auto residual = [](const auto& p, cplx z) {
        cplx v = 0.0;
        for (double c : p) v = v * z + c;
        return std::abs(v);
      };
      for (cplx z : ra) {
        EXPECT_LT(residual(pa, z), 1e-14) << zeta << " " << h;
        EXPECT_LT(std::abs(nearest(ra, std::conj(z)) - std::conj(z)), 1e-13);
      }
      for (cplx z : rb) {
        EXPECT_LT(residual(pb, z), 1e-14) << zeta << " " << h;
        EXPECT_LT(std::abs(nearest(rb, std::conj(z)) - std::conj(z)), 1e-13);
      }
      // Vieta: the roots sum to 2 (both polynomials have z^{n-1} coefficient -2).
      cplx sa = 0.0;
      cplx sb = 0.0;
      for (cplx z : ra) sa += z;
      for (cplx z : rb) sb += z;
      EXPECT_NEAR(std::abs(sa - 2.0), 0.0, 1e-13);
      EXPECT_NEAR(std::abs(sb - 2.0), 0.0, 1e-13);
    }
  }
}

// ---------------------------------------------------------------------------
// The paper's worked example zeta = 0.2, aT = 0.1 (figures from NOTES.md;
// tolerances are half a unit in the last printed digit).
// ---------------------------------------------------------------------------

TEST(ClosedFormsPaperExample, NoUpdatingZeta02AT01) {
  const double zeta = 0.2;
  const double h = 0.1;
  const cplx z1 = exact_a1_principal(zeta, h);
  // Exact: damped-frequency error +3.83% ("about +3.8%"), zeta_hat 0.1294 ("about 0.129").
  EXPECT_NEAR(100.0 * (freq_ratio(z1, zeta, h) - 1.0), 3.8, 0.05);
  EXPECT_NEAR(zeta_hat(z1, h), 0.129, 0.0005);
  // Undamped natural frequency |s_hat| error: +2.55% ("about +2.6%").
  EXPECT_NEAR(100.0 * (std::abs(s_of(z1, h)) - 1.0), 2.6, 0.05);
  // Series 3.3: +4.44% ("+4.4%"); series 3.4: 0.137.
  EXPECT_NEAR(100.0 * (cf::series_freq_ratio_no_update(zeta, h) - 1.0), 4.4, 0.05);
  EXPECT_NEAR(cf::series_zeta_hat_no_update(zeta, h), 0.137, 0.0005);
  // The paper's own text says "damping ratio 0.13", which agrees; its "2% high"
  // frequency agrees with neither the exact root nor the series.
  EXPECT_NEAR(zeta_hat(z1, h), 0.13, 0.005);
  EXPECT_GT(std::abs(100.0 * (freq_ratio(z1, zeta, h) - 1.0) - 2.0), 1.0);
}

TEST(ClosedFormsPaperExample, UpdatingZeta02AT01) {
  const double zeta = 0.2;
  const double h = 0.1;
  const cplx z1 = exact_b1_principal(zeta, h);
  // Exact: damped-frequency error +0.356% ("about +0.36%"), zeta_hat 0.20537 ("about 0.2054").
  EXPECT_NEAR(100.0 * (freq_ratio(z1, zeta, h) - 1.0), 0.36, 0.005);
  EXPECT_NEAR(zeta_hat(z1, h), 0.2054, 0.00005);
  // Series 4.1: +0.292% ("+0.29%", also high, not 0.27% low as the text says).
  EXPECT_NEAR(100.0 * (cf::series_freq_ratio_update(zeta, h) - 1.0), 0.29, 0.005);
  // Series 4.2: 0.20539; the text's "0.205" agrees with both.
  EXPECT_NEAR(cf::series_zeta_hat_update(zeta, h), 0.2054, 0.00005);
  EXPECT_NEAR(zeta_hat(z1, h), 0.205, 0.0005);
  EXPECT_GT(freq_ratio(z1, zeta, h), 1.0);  // high, not low
}

TEST(ClosedFormsPaperExample, NoUpdatingFrameTimeMatchingUpdatingAccuracy) {
  // "With no updating, zeta = 0.2 needs aT ~ 0.0085 (117 frames per radian) to
  // match the damping error that updating gives at aT = 0.1."  Bisection on
  // |zeta_hat - zeta| from the exact A.1 roots (monotone in aT on this bracket).
  const double zeta = 0.2;
  const double target = std::abs(zeta_hat(exact_b1_principal(zeta, 0.1), 0.1) - zeta);
  EXPECT_NEAR(target, 0.00537, 0.000005);
  auto err = [&](double h) { return std::abs(zeta_hat(exact_a1_principal(zeta, h), h) - zeta); };
  double lo = 0.001;
  double hi = 0.05;
  ASSERT_LT(err(lo), target);
  ASSERT_GT(err(hi), target);
  for (int it = 0; it < 60; ++it) {
    const double mid = 0.5 * (lo + hi);
    (err(mid) > target ? hi : lo) = mid;
  }
  const double aT = 0.5 * (lo + hi);
  // Measured: aT = 0.00843 (119 frames per radian).
  EXPECT_NEAR(aT, 0.0085, 0.0003);
}

TEST(ClosedFormsPaperExample, NoUpdatingDampingErrorAtAT001) {
  // "At aT = 0.01 the damping error without updating is about -0.0063 (3.2%)."
  // Measured: the exact root gives -0.00638 (-3.19%), which rounds to -0.0064 as
  // the paper's text prints it; NOTES.md's -0.0063 is exactly the series 3.4 value
  // -(3/4 - 3 zeta^2) aT = -0.0063.  Both are within one unit of the last digit.
  const double zeta = 0.2;
  const double h = 0.01;
  const double exact_err = zeta_hat(exact_a1_principal(zeta, h), h) - zeta;
  EXPECT_NEAR(exact_err, -0.0063, 0.0001);
  EXPECT_NEAR(exact_err, -0.0064, 0.00005);
  EXPECT_NEAR(100.0 * exact_err / zeta, -3.2, 0.05);
  EXPECT_NEAR(cf::series_zeta_hat_no_update(zeta, h) - zeta, -0.0063, 1e-12);
}

// ---------------------------------------------------------------------------
// Convergence orders of the series against the exact roots.
// Measured first (aT = 0.02, 0.01, 0.005, 0.0025; zeta = 0.05 ... 0.9): the
// observed orders log2(e(h)/e(h/2)) are
//   3.3, 3.4  (no updating, freq ratio / zeta_hat) : 2   (series first-order accurate)
//   4.1, 4.2  (updating)                           : 3   (series second-order accurate)
//   A.3  real extraneous root                       : 3   (4 at zeta = 0.5, where the
//                                                          (aT)^3 coefficient 4 zeta (4 zeta^2 - 1) vanishes)
//   A.4  principal root, no updating                : 3
//   B.2  principal root, updating                   : 4
//   B.3  extraneous pair, updating: real part 3, imaginary part (and |error|) 2.5,
//        since the neglected (aT)^2 term inside the square root contributes (aT)^{5/2}.
// ---------------------------------------------------------------------------

TEST(ClosedFormsConvergence, Series33And34AreFirstOrderAccurate) {
  for (double zeta : kZetas) {
    expect_order(
        [&](double h) {
          return freq_ratio(exact_a1_principal(zeta, h), zeta, h) - cf::series_freq_ratio_no_update(zeta, h);
        },
        1.7, 2.3, tag("3.3", zeta));
    expect_order(
        [&](double h) {
          return zeta_hat(exact_a1_principal(zeta, h), h) - cf::series_zeta_hat_no_update(zeta, h);
        },
        1.7, 2.3, tag("3.4", zeta));
  }
}

TEST(ClosedFormsConvergence, Series41And42AreSecondOrderAccurate) {
  for (double zeta : kZetas) {
    expect_order(
        [&](double h) {
          return freq_ratio(exact_b1_principal(zeta, h), zeta, h) - cf::series_freq_ratio_update(zeta, h);
        },
        2.6, 3.4, tag("4.1", zeta));
    expect_order(
        [&](double h) {
          return zeta_hat(exact_b1_principal(zeta, h), h) - cf::series_zeta_hat_update(zeta, h);
        },
        2.6, 3.4, tag("4.2", zeta));
  }
}

TEST(ClosedFormsConvergence, SeriesA3ExtraneousRoot) {
  for (double zeta : {0.05, 0.2, 0.7, 0.9}) {
    expect_order([&](double h) { return exact_a1_extraneous(zeta, h) - cf::series_a3_root(zeta, h); }, 2.6,
                 3.4, tag("A.3", zeta));
    // The first neglected term, derived by hand: 4 zeta (4 zeta^2 - 1) (aT)^3.
    const double h = 0.0025;
    EXPECT_NEAR((exact_a1_extraneous(zeta, h) - cf::series_a3_root(zeta, h)) / (h * h * h),
                4.0 * zeta * (4.0 * zeta * zeta - 1.0),
                0.005 + 0.02 * std::abs(4.0 * zeta * (4.0 * zeta * zeta - 1.0)))
        << zeta;
  }
  // At zeta = 0.5 the (aT)^3 term vanishes and the error is O((aT)^4).
  expect_order([&](double h) { return exact_a1_extraneous(0.5, h) - cf::series_a3_root(0.5, h); }, 3.6, 4.4,
               "A.3 zeta=0.5");
}

TEST(ClosedFormsConvergence, SeriesA4PrincipalRootNoUpdating) {
  for (double zeta : kZetas) {
    expect_order(
        [&](double h) { return std::abs(exact_a1_principal(zeta, h) - cf::series_a4_root(zeta, h)); }, 2.6,
        3.4, tag("A.4", zeta));
  }
}

TEST(ClosedFormsConvergence, SeriesB2PrincipalRootUpdating) {
  for (double zeta : kZetas) {
    // Observed 3.70 ... 4.16 (pre-asymptotic at zeta = 0.9 for the coarsest pair).
    expect_order(
        [&](double h) { return std::abs(exact_b1_principal(zeta, h) - cf::series_b2_root(zeta, h)); }, 3.5,
        4.5, tag("B.2", zeta));
  }
}

TEST(ClosedFormsConvergence, SeriesB3ExtraneousPairUpdating) {
  for (double zeta : kZetas) {
    expect_order(
        [&](double h) { return (exact_b1_extraneous(zeta, h) - cf::series_b3_root(zeta, h)).real(); }, 2.6,
        3.4, tag("B.3 re", zeta));
    expect_order(
        [&](double h) { return (exact_b1_extraneous(zeta, h) - cf::series_b3_root(zeta, h)).imag(); }, 2.2,
        2.8, tag("B.3 im", zeta));
    expect_order(
        [&](double h) { return std::abs(exact_b1_extraneous(zeta, h) - cf::series_b3_root(zeta, h)); }, 2.2,
        2.8, tag("B.3 abs", zeta));
  }
}

// ---------------------------------------------------------------------------
// The series are the leading terms of the exact roots (sanity: relative error
// of the lowest-order content is small at small aT).
// ---------------------------------------------------------------------------

TEST(ClosedFormsSeries, PrincipalRootsApproachTheIdealRoot) {
  for (double zeta : kZetas) {
    const double h = 1e-3;
    EXPECT_NEAR(freq_ratio(exact_a1_principal(zeta, h), zeta, h), 1.0, 0.01);
    EXPECT_NEAR(zeta_hat(exact_a1_principal(zeta, h), h), zeta, 0.002);
    EXPECT_NEAR(freq_ratio(exact_b1_principal(zeta, h), zeta, h), 1.0, 1e-5);
    EXPECT_NEAR(zeta_hat(exact_b1_principal(zeta, h), h), zeta, 1e-5);
    EXPECT_GT(exact_a1_principal(zeta, h).imag(), 0.0);
    EXPECT_GT(exact_b1_principal(zeta, h).imag(), 0.0);
  }
}

TEST(ClosedFormsSeries, ExtraneousUpdatingPairIsNearQuarterSampleFrequency) {
  // (B.4)/(B.5): sigma ~ ln(3 zeta aT)/(2T) and omega ~ pi/(2T) for aT << 1.
  const double zeta = 0.2;
  const double h = 1e-4;
  const cplx z3 = exact_b1_extraneous(zeta, h);
  EXPECT_NEAR(std::log(std::abs(z3)), 0.5 * std::log(3.0 * zeta * h), 0.01);
  EXPECT_NEAR(std::atan2(z3.imag(), z3.real()), std::acos(-1.0) / 2.0, 0.03);
}
