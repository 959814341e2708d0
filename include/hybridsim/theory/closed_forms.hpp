#pragma once
// The paper's closed forms for the second-order loop (Howe), as corrected in
// shared/paper/NOTES.md: an independent route to the loop's roots besides the
// transition-matrix theory.
#include <array>
#include <complex>
#include <vector>

namespace hybridsim::closed_forms {

/// Coefficients of the characteristic polynomial A.1 (no updating), highest power first:
/// z^3 - 2z^2 + (1 + 2 zeta aT + (aT)^2/2) z - 2 zeta aT + (aT)^2/2.
std::array<double, 4> poly_a1(double zeta, double aT);
/// B.1 (updating with analog derivatives), highest power first:
/// z^4 - 2z^3 + (1 + 5 zeta aT + 2 (aT)^2) z^2 - (8 zeta aT + (aT)^2) z + 3 zeta aT.
std::array<double, 5> poly_b1(double zeta, double aT);

/// Roots of a real polynomial (highest power first), by companion-matrix eigenvalues.
std::vector<std::complex<double>> poly_roots(const std::vector<double>& coeffs_high_first);

/// Series 3.3: damped-frequency ratio omega_hat / (a sqrt(1-zeta^2)), no updating.
double series_freq_ratio_no_update(double zeta, double aT);
/// Series 3.4: zeta_hat = -sigma_hat / a, no updating.
double series_zeta_hat_no_update(double zeta, double aT);
/// Series 4.1: damped-frequency ratio with updating.
double series_freq_ratio_update(double zeta, double aT);
/// Series 4.2: zeta_hat with updating.
double series_zeta_hat_update(double zeta, double aT);
/// Series A.3: the real extraneous root without updating.
double series_a3_root(double zeta, double aT);
/// Series A.4 / B.2: the principal root z_1 (positive imaginary part).
std::complex<double> series_a4_root(double zeta, double aT);
std::complex<double> series_b2_root(double zeta, double aT);
/// Series B.3: the extraneous pair z_3 (positive imaginary part), updating.
std::complex<double> series_b3_root(double zeta, double aT);

}  // namespace hybridsim::closed_forms
