"""The theory of the paper's loop, independently of hybridsim's code: the roots of the
paper's characteristic polynomials (A.1 without updating, B.1 with; docs/theory.md), for
the package checks (check-install, check-pip)."""
import cmath
import math


def poly_roots(c):
    """Roots of the monic polynomial c[0] z^n + ... + c[n] (Durand-Kerner, Newton-polished)."""
    n = len(c) - 1
    c = [x / c[0] for x in c]

    def p(z):
        v = 0j
        for x in c:
            v = v * z + x
        return v

    def dp(z):
        v = 0j
        for k, x in enumerate(c[:-1]):
            v = v * z + (n - k) * x
        return v

    r = [(0.4 + 0.9j) ** k for k in range(n)]
    for _ in range(2000):
        new = []
        for i, zi in enumerate(r):
            d = 1
            for j, zj in enumerate(r):
                if i != j:
                    d *= zi - zj
            new.append(zi - p(zi) / d)
        done = max(abs(a - b) for a, b in zip(new, r)) < 1e-15
        r = new
        if done:
            break
    for _ in range(3):
        r = [z - p(z) / dp(z) if dp(z) != 0 else z for z in r]
    return r


def paper_figures(a, zeta, T, update):
    """freq_ratio = omega/(a sqrt(1-zeta^2)), zeta_hat = -sigma/a of the principal root: the
    one nearest e^{sT}, s the ideal loop's root."""
    q = a * T
    if update:  # (B.1)
        c = [1, -2, 1 + 5 * zeta * q + 2 * q * q, -(8 * zeta * q + q * q), 3 * zeta * q]
    else:  # (A.1)
        c = [1, -2, 1 + 2 * zeta * q + q * q / 2, -2 * zeta * q + q * q / 2]
    s = complex(-zeta * a, a * math.sqrt(1 - zeta * zeta))
    target = cmath.exp(s * T)
    z = min(poly_roots(c), key=lambda r: abs(r - target))
    sigma, omega = math.log(abs(z)) / T, math.atan2(z.imag, z.real) / T
    return omega / (a * math.sqrt(1 - zeta * zeta)), -sigma / a
