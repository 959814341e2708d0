// The paper's closed forms for the second-order hybrid loop (Howe), with the
// OCR corrections of shared/paper/NOTES.md.  See closed_forms.hpp.
#include "hybridsim/theory/closed_forms.hpp"

// GCC 12 reports a false -Wmaybe-uninitialized inside Eigen's Hessenberg /
// real-Schur code that EigenSolver instantiates; silence it for Eigen only.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <Eigen/Eigenvalues>
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif

#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>

namespace hybridsim::closed_forms {

std::array<double, 4> poly_a1(double zeta, double aT) {
  const double h2 = aT * aT;
  return {1.0, -2.0, 1.0 + 2.0 * zeta * aT + 0.5 * h2, -2.0 * zeta * aT + 0.5 * h2};
}

std::array<double, 5> poly_b1(double zeta, double aT) {
  const double h2 = aT * aT;
  return {1.0, -2.0, 1.0 + 5.0 * zeta * aT + 2.0 * h2, -(8.0 * zeta * aT + h2), 3.0 * zeta * aT};
}

namespace {

// Horner evaluation of p and p' at z (coefficients highest power first).
void eval_poly(const std::vector<double>& c, std::complex<double> z, std::complex<double>& p,
               std::complex<double>& dp) {
  p = 0.0;
  dp = 0.0;
  for (double ck : c) {
    dp = dp * z + p;
    p = p * z + ck;
  }
}

}  // namespace

std::vector<std::complex<double>> poly_roots(const std::vector<double>& coeffs_high_first) {
  if (coeffs_high_first.empty()) {
    throw std::invalid_argument("poly_roots: empty coefficient list");
  }
  for (double c : coeffs_high_first) {
    if (!std::isfinite(c)) {
      throw std::invalid_argument("poly_roots: non-finite coefficient");
    }
  }
  const double lead = coeffs_high_first.front();
  if (lead == 0.0) {
    throw std::invalid_argument("poly_roots: leading coefficient is zero");
  }
  const std::size_t n = coeffs_high_first.size() - 1;  // degree
  if (n == 0) {
    return {};  // nonzero constant: no roots
  }

  // Monic normalisation, then the companion matrix (first row -c_{k}/c_0,
  // ones on the subdiagonal).  Its eigenvalues are the roots.
  Eigen::MatrixXd companion =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    companion(0, static_cast<Eigen::Index>(k)) = -coeffs_high_first[k + 1] / lead;
  }
  for (std::size_t k = 1; k < n; ++k) {
    companion(static_cast<Eigen::Index>(k), static_cast<Eigen::Index>(k - 1)) = 1.0;
  }

  Eigen::EigenSolver<Eigen::MatrixXd> solver(companion, /*computeEigenvectors=*/false);
  if (solver.info() != Eigen::Success) {
    throw std::runtime_error("poly_roots: eigenvalue computation did not converge");
  }

  std::vector<std::complex<double>> roots;
  roots.reserve(n);
  for (Eigen::Index k = 0; k < static_cast<Eigen::Index>(n); ++k) {
    std::complex<double> z = solver.eigenvalues()(k);
    // Polish with a few Newton steps on the original polynomial; a step is
    // kept only while it reduces the residual, so a multiple or clustered
    // root (where Newton is slow or erratic) is never made worse.
    std::complex<double> p;
    std::complex<double> dp;
    eval_poly(coeffs_high_first, z, p, dp);
    for (int it = 0; it < 3 && std::abs(p) > 0.0 && std::abs(dp) > 0.0; ++it) {
      const std::complex<double> zn = z - p / dp;
      std::complex<double> pn;
      std::complex<double> dpn;
      eval_poly(coeffs_high_first, zn, pn, dpn);
      if (!(std::abs(pn) < std::abs(p))) {
        break;
      }
      z = zn;
      p = pn;
      dp = dpn;
    }
    // Keep real roots of the real polynomial exactly real.
    if (solver.eigenvalues()(k).imag() == 0.0) {
      z = {z.real(), 0.0};
    }
    roots.push_back(z);
  }
  return roots;
}

// --- Section 3, no updating --------------------------------------------------

double series_freq_ratio_no_update(double zeta, double aT) {
  // (3.3) as corrected: omega_hat / (a sqrt(1-zeta^2)) = 1 + (9 zeta - 12 zeta^3)/(4(1-zeta^2)) aT
  const double z2 = zeta * zeta;
  return 1.0 + (9.0 * zeta - 12.0 * zeta * z2) / (4.0 * (1.0 - z2)) * aT;
}

double series_zeta_hat_no_update(double zeta, double aT) {
  // (3.4): zeta_hat = zeta - (3/4 - 3 zeta^2) aT
  return zeta - (0.75 - 3.0 * zeta * zeta) * aT;
}

// --- Section 4, updating with analog derivatives ------------------------------

double series_freq_ratio_update(double zeta, double aT) {
  // (4.1) as corrected: 1 + (13/24 - 41/6 zeta^2 + 23/3 zeta^4)/(1-zeta^2) (aT)^2
  const double z2 = zeta * zeta;
  const double num = 13.0 / 24.0 - 41.0 / 6.0 * z2 + 23.0 / 3.0 * z2 * z2;
  return 1.0 + num / (1.0 - z2) * aT * aT;
}

double series_zeta_hat_update(double zeta, double aT) {
  // (4.2): zeta_hat = zeta [1 + (3 - 23/3 zeta^2) (aT)^2]
  return zeta * (1.0 + (3.0 - 23.0 / 3.0 * zeta * zeta) * aT * aT);
}

// --- Appendix A ---------------------------------------------------------------

double series_a3_root(double zeta, double aT) {
  // (A.3): z_3 = 2 zeta aT + (4 zeta^2 - 1/2) (aT)^2
  return 2.0 * zeta * aT + (4.0 * zeta * zeta - 0.5) * aT * aT;
}

std::complex<double> series_a4_root(double zeta, double aT) {
  // (A.4): z_1 = 1 - zeta aT + (1/4 - 2 zeta^2)(aT)^2
  //            + j aT (sqrt(1-zeta^2) + (5 zeta - 8 zeta^3)/(4 sqrt(1-zeta^2)) aT)
  const double z2 = zeta * zeta;
  const double s = std::sqrt(1.0 - z2);
  const double re = 1.0 - zeta * aT + (0.25 - 2.0 * z2) * aT * aT;
  const double im = aT * (s + (5.0 * zeta - 8.0 * zeta * z2) / (4.0 * s) * aT);
  return {re, im};
}

// --- Appendix B ---------------------------------------------------------------

std::complex<double> series_b2_root(double zeta, double aT) {
  // (B.2) with the OCR "375" read as 0.375:
  // z_1 = 1 - zeta aT + (zeta^2 - 0.5)(aT)^2 + (7 zeta^3 - 2.5 zeta)(aT)^3
  //     + j aT sqrt(1-zeta^2) [1 - zeta aT + (0.375 - 6 zeta^2 + 7 zeta^4)/(1-zeta^2) (aT)^2]
  const double z2 = zeta * zeta;
  const double h2 = aT * aT;
  const double re = 1.0 - zeta * aT + (z2 - 0.5) * h2 + (7.0 * zeta * z2 - 2.5 * zeta) * h2 * aT;
  const double im =
      aT * std::sqrt(1.0 - z2) * (1.0 - zeta * aT + (0.375 - 6.0 * z2 + 7.0 * z2 * z2) / (1.0 - z2) * h2);
  return {re, im};
}

std::complex<double> series_b3_root(double zeta, double aT) {
  // (B.3): z_3 = zeta aT + (1/2 - zeta^2)(aT)^2 + j sqrt(3 zeta aT (1 + 5/3 zeta aT))
  const double re = zeta * aT + (0.5 - zeta * zeta) * aT * aT;
  const double im = std::sqrt(3.0 * zeta * aT * (1.0 + 5.0 / 3.0 * zeta * aT));
  return {re, im};
}

}  // namespace hybridsim::closed_forms
