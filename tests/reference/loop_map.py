"""Independent reference for hybridsim's theory of a loop file: the one-frame map of a
linear(ised) loop x' = A x + B u, channels c = C x, tables u = J c (their slopes at the
operating point), and each continuous mode's hybrid root by continuation in T.

Derived from docs/loop-file.md and shared/paper/NOTES.md, not from hybridsim's code:
- channel k is sampled at nT (sample-hold; the only timing used here), just before the
  DAC update of that instant, so a sample sees the DAC value still held;
- the digital computer forms p = J words after the samples; p goes to the DAC at nT + D
  (D = T by default: the next frame clock, after that clock's samples) and is held;
- with updating the ADC is fed c + h c' with h = T/2 + D (+ T_f when filtered):
  analog: c' = C (A x + B u); filtered: c' ~ (c - w)/T_f with w' = (c - w)/T_f, one w per
  channel (s/(1 + T_f s)); digital: the word is s + (h/T)(s - q), q the previous raw word.

The continuation: each continuous root s (T -> 0) is followed from a frame where the
fastest mode has |s| T = 1e-4 up to the asked frame through a geometric grid of T (every
time of the frame scaled with T), each step assigning the tracked roots to the frame
map's roots by a minimum-cost matching on the predicted z (extrapolated in s), the step
halved until every track's root is clearly nearer than any other. numpy for the track,
mpmath (50 digits) for the roots at the asked frame.
"""

import cmath
import math

import mpmath as mp
import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

mp.mp.dps = 50


class LoopCase:
    """A linear loop and its frame: A (n x n), B (n x m), C (nch x n), J (m x nch); T s,
    mech in none/analog/filtered/digital, tf (s), d (DAC delay, s, None: T), h (s, None:
    the default horizon)."""

    def __init__(self, A, B, C, J, T, mech="none", tf=0.0, d=None, h=None):
        self.A, self.B, self.C, self.J = A, B, C, J
        self.T, self.mech, self.tf, self.d, self.h = T, mech, tf, d, h

    def at(self, T):
        """The same loop with every time of the frame scaled to frame T."""
        k = T / self.T
        return LoopCase(
            self.A,
            self.B,
            self.C,
            self.J,
            T,
            self.mech,
            self.tf * k,
            None if self.d is None else self.d * k,
            None if self.h is None else self.h * k,
        )

    def delay(self):
        return self.T if self.d is None else self.d

    def horizon(self):
        if self.mech == "none":
            return 0.0
        if self.h is not None:
            return self.h
        return self.T / 2 + self.delay() + (self.tf if self.mech == "filtered" else 0.0)


def _dims(c):
    n = len(c.A)
    m = len(c.B[0]) if n and c.B else 0
    nch = len(c.C)
    return n, m, nch


def _layout(c):
    """Core state: x (n), w (nch, filtered), u (m, held DAC), p (m, computed words), q
    (nch, digital); then the latched samples s (nch), transient within a frame."""
    n, m, nch = _dims(c)
    ix = {}
    k = 0
    for name, size in (("x", n), ("w", nch if c.mech == "filtered" else 0), ("u", m), ("p", m)):
        ix[name] = list(range(k, k + size))
        k += size
    ix["q"] = list(range(k, k + (nch if c.mech == "digital" else 0)))
    k += len(ix["q"])
    core = k
    ix["s"] = list(range(k, k + nch))
    return ix, core, k + nch


def frame_map(c, mpmode=False):
    """The core state's map over one frame, from just before frame n's samples."""
    ix, core, dim = _layout(c)
    n, m, nch = _dims(c)
    if mpmode:
        N = mp.mpf
        zeros = lambda r, q: mp.zeros(r, q)  # noqa: E731
    else:
        N = float
        zeros = lambda r, q: np.zeros((r, q))  # noqa: E731
    T, tf, h, D = N(c.T), N(c.tf), N(c.horizon()), N(c.delay())
    M = zeros(dim, dim)  # the analog side between events
    for i in range(n):
        for j in range(n):
            M[ix["x"][i], ix["x"][j]] = N(c.A[i][j])
        for j in range(m):
            M[ix["x"][i], ix["u"][j]] = N(c.B[i][j])
    if c.mech == "filtered":
        for k in range(nch):
            for j in range(n):
                M[ix["w"][k], ix["x"][j]] += N(c.C[k][j]) / tf
            M[ix["w"][k], ix["w"][k]] -= 1 / tf

    def expm(X):
        if not mpmode:
            return scipy.linalg.expm(X)
        return mp.expm(X, method="taylor")

    def rows(P):
        return P.rows if mpmode else P.shape[0]

    # P: the extended state as a function of the core state at the frame's start.
    P = zeros(dim, core)
    for i in range(core):
        P[i, i] = 1

    def set_row(P, dst, coeffs):
        """Replace state dst by sum coeffs[j] * state j (of the current extended state)."""
        new = [sum((coeffs[j] * P[j, col] for j in coeffs), N(0)) for col in range(core)]
        for col in range(core):
            P[dst, col] = new[col]

    def sample(P):
        for k in range(nch):
            co = {}
            for j in range(n):
                ck = N(c.C[k][j])
                if ck == 0:
                    continue
                co[ix["x"][j]] = co.get(ix["x"][j], N(0)) + ck
                if c.mech == "analog":
                    # c' = C (A x + B u): the state's derivative, the DAC value still held.
                    for l in range(n):
                        co[ix["x"][l]] = co.get(ix["x"][l], N(0)) + h * ck * N(c.A[j][l])
                    for l in range(m):
                        co[ix["u"][l]] = co.get(ix["u"][l], N(0)) + h * ck * N(c.B[j][l])
                elif c.mech == "filtered":
                    co[ix["x"][j]] += h * ck / tf
            if c.mech == "filtered":
                co[ix["w"][k]] = co.get(ix["w"][k], N(0)) - h / tf
            set_row(P, ix["s"][k], co)

    def compute(P):
        # The words (digital: the backward difference on the previous raw sample), then
        # p = J words, then the raw samples become the previous ones.
        g = h / T
        for j in range(m):
            co = {}
            for k in range(nch):
                jk = N(c.J[j][k])
                if jk == 0:
                    continue
                if c.mech == "digital":
                    co[ix["s"][k]] = co.get(ix["s"][k], N(0)) + jk * (1 + g)
                    co[ix["q"][k]] = co.get(ix["q"][k], N(0)) - jk * g
                else:
                    co[ix["s"][k]] = co.get(ix["s"][k], N(0)) + jk
            set_row(P, ix["p"][j], co)
        for k in range(len(ix["q"])):
            set_row(P, ix["q"][k], {ix["s"][k]: N(1)})

    def dac(P):
        for j in range(m):
            set_row(P, ix["u"][j], {ix["p"][j]: N(1)})

    whole = abs(c.delay() - c.T) <= 1e-12 * c.T
    sample(P)
    if whole:
        dac(P)  # the word of the previous frame, after this clock's samples
        compute(P)
        P = expm(M * T) * P if mpmode else expm(M * T) @ P
    else:
        compute(P)
        Phi1, Phi2 = expm(M * D), expm(M * (T - D))
        P = Phi1 * P if mpmode else Phi1 @ P
        dac(P)
        P = Phi2 * P if mpmode else Phi2 @ P
    Psi = zeros(core, core)
    for i in range(core):
        for j in range(core):
            Psi[i, j] = P[i, j]
    del rows
    return Psi


def map_roots(c, mpmode=False):
    """The frame map's roots other than the delays (z = 0)."""
    Psi = frame_map(c, mpmode)
    if mpmode:
        zs = [mp.mpc(z) for z in mp.eig(Psi, left=False, right=False)]
        return [z for z in zs if abs(z) > mp.mpf(10) ** -30]
    zs = [complex(z) for z in np.linalg.eigvals(Psi)]
    scale = max(1.0, np.abs(Psi).max())
    return [z for z in zs if abs(z) > 1e-12 * scale]


def continuous_roots(c):
    """The continuous loop's roots, eig(A + B J C)."""
    A, B, C, J = (np.array(v, dtype=float) for v in (c.A, c.B, c.C, c.J))
    Ac = A + B @ J @ C if B.size else A
    return [complex(s) for s in np.linalg.eigvals(Ac)]


class Mode:
    """A continuous mode: a pair (s with Im s > 0) or a real root."""

    def __init__(self, s, pair):
        self.s, self.pair = s, pair


def continuous_modes(c):
    """The modes, slowest |s| first (as hybridsim numbers them)."""
    out = []
    for s in continuous_roots(c):
        scale = abs(s)
        if abs(s.imag) <= 1e-12 * max(scale, 1e-300):
            out.append(Mode(complex(s.real, 0), False))
        elif s.imag > 0:
            out.append(Mode(s, True))
    out.sort(key=lambda md: abs(md.s))
    return out


def _match(roots, pred):
    """Min-cost assignment of the predictions to distinct roots; per track, its cost and
    the distance to the nearest root it was not given."""
    cost = np.array([[abs(r - p) for r in roots] for p in pred])
    rows, cols = linear_sum_assignment(cost)
    got = [0] * len(pred)
    margin = []
    for r, col in zip(rows, cols):
        got[r] = col
    for t, col in enumerate(got):
        d1 = cost[t, col]
        others = [cost[t, j] for j in range(len(roots)) if j != col]
        margin.append((d1, min(others) if others else math.inf))
    return got, margin


def track(c, modes=None, start_aT=1e-4, ratio=1.1):
    """Each mode's tracks (pair: both members; real: one) at c.T, as double z-roots, by
    continuation from the frame where the fastest mode has |s| T = start_aT."""
    modes = modes if modes is not None else continuous_modes(c)
    s_tracks = []
    for md in modes:
        s_tracks.append(md.s)
        if md.pair:
            s_tracks.append(md.s.conjugate())
    fastest = max(abs(md.s) for md in modes)
    T0 = min(c.T, start_aT / fastest)
    roots = map_roots(c.at(T0))
    pred = [cmath.exp(s * T0) for s in s_tracks]
    got, margin = _match(roots, pred)
    for d1, d2 in margin:
        if not d1 < 0.1 * d2:
            raise RuntimeError("reference: ambiguous start at T = %g" % T0)
    z = [roots[j] for j in got]
    low = [abs(zi) for zi in z]  # each track's smallest |z| on the way
    s_prev, T_prev = None, None
    T = T0
    step = ratio
    while T < c.T * (1 - 1e-15):
        Tn = min(c.T, T * step)
        s_now = [cmath.log(zi) / T for zi in z]
        if s_prev is None:
            pr = [cmath.exp(s * Tn) for s in s_now]
        else:
            # linear in log T extrapolation of s
            f = math.log(Tn / T) / math.log(T / T_prev)
            pr = [cmath.exp((s1 + (s1 - s0) * f) * Tn) for s0, s1 in zip(s_prev, s_now)]
        # a root through z = 0 or the negative axis: predict in z instead
        for i, zi in enumerate(z):
            if abs(zi) < 0.05 or abs(cmath.phase(zi)) > 2.5:
                pr[i] = zi if s_prev is None else zi + (zi - z_prev[i]) * (Tn - T) / (T - T_prev)
        roots = map_roots(c.at(Tn))
        got, margin = _match(roots, pr)
        clear = all(d1 < 0.25 * d2 or d1 < 1e-12 for d1, d2 in margin)
        if clear or step - 1 < 1e-9:
            s_prev, T_prev, z_prev = s_now, T, z
            z = [roots[j] for j in got]
            low = [min(lo, abs(zi)) for lo, zi in zip(low, z)]
            T = Tn
            step = min(ratio, 1 + 2 * (step - 1))
        else:
            step = 1 + (step - 1) / 2
    out = []
    k = 0
    for md in modes:
        n = 2 if md.pair else 1
        out.append((z[k : k + n], min(low[k : k + n])))
        k += n
    return out


def mode_root(tracks):
    """The mode's hybrid root from its tracks: a pair still complex: its Im > 0 member;
    split into two real roots: the slower (larger |z|); one member joined an extraneous
    root: the real one left. A real mode: its root."""
    if len(tracks) == 1:
        return tracks[0]
    a, b = tracks
    ra, rb = abs(a.imag) < 1e-14 * abs(a), abs(b.imag) < 1e-14 * abs(b)
    if ra and rb:
        return a if abs(a) >= abs(b) else b
    if ra != rb:
        return a if ra else b
    return a if a.imag > 0 else b


def hybrid_roots(c, modes=None, gone=1e-4):
    """Per mode: (s_hat as mpc at 50 digits, kind) with kind 'complex', 'real', 'split', or
    'gone' when its root fell under |z| = gone on the way (roots crowd near z = 0: the
    continuation is not followed through there, by convention, here as in hybridsim)."""
    modes = modes if modes is not None else continuous_modes(c)
    tr = track(c, modes)
    mp_roots = map_roots(c, mpmode=True)
    out = []
    for md, (t, low) in zip(modes, tr):
        if low < gone:
            out.append((mp.mpc(0), "gone"))
            continue
        zd = mode_root(t)
        zm = min(mp_roots, key=lambda r: abs(complex(r) - zd))
        if abs(mp.im(zm)) < mp.mpf(10) ** -40 * abs(zm):
            zm = mp.mpc(mp.re(zm), 0)
        s = mp.log(zm) / mp.mpf(c.T)
        kind = "complex" if abs(mp.im(zm)) > 0 else ("split" if md.pair else "real")
        out.append((s, kind))
    return out, max(abs(r) for r in mp_roots)
