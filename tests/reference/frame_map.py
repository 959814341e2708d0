"""Independent reference for hybridsim's theory: the one-frame map of the paper's loop.

Derived from the paper (Howe) and shared/paper/NOTES.md, not from hybridsim's code. The
loop x'' = -(2 zeta a x' + a^2 x) is written in dimensionless time tau = a t with
y = x'/a, so that a = 1 and every duration is a ratio to 1/a (the frame is aT). Then
x' = y, y' = -c, c = x + 2 zeta y from the channel words.

Timing (the CLI's, docs/theory.md): channel k is sampled at nT (sample-hold) or
nT + k t_conv; the computation follows the last sample; the value computed from frame n
goes to the DAC at nT + D (D = T: the next frame clock, just after its samples) and is
held. Rate updating feeds v + h v' to the ADC: v' from the patch (analog), from
s/(1 + T_f s) (filtered: a low-pass state w per channel, v' ~ (v - w)/T_f), or from the
backward difference of successive converted words divided by T (digital).

Two backends: mpmath at high precision for the figures, numpy for the continuation that
labels the principal root (labels only need the roots well apart, not 1e-10).
"""

import cmath
import math

import mpmath as mp
import numpy as np

mp.mp.dps = 60

MECHANISMS = ("none", "analog", "filtered", "digital")


class Case:
    """One loop: zeta, aT and the frame ratios (T_f/T, D/T, t_conv/T, h/T or None)."""

    def __init__(self, zeta, aT, mech="none", tf=0.0, d=1.0, tc=0.0, sample_hold=True, h=None):
        self.zeta, self.aT, self.mech = zeta, aT, mech
        self.tf, self.d, self.tc, self.sample_hold, self.h = tf, d, tc, sample_hold, h

    def scaled(self, aT):
        return Case(self.zeta, aT, self.mech, self.tf, self.d, self.tc, self.sample_hold, self.h)

    def horizon_ratio(self):
        """h/T: the override, else T/2 + D (+ T_f when filtered)."""
        if self.mech == "none":
            return 0
        if self.h is not None:
            return self.h
        return 0.5 + self.d + (self.tf if self.mech == "filtered" else 0)


class Np:
    num = float

    @staticmethod
    def zeros(n, m):
        return np.zeros((n, m))

    @staticmethod
    def eye(n):
        return np.eye(n)

    @staticmethod
    def mul(A, B):
        return A @ B

    @staticmethod
    def expm(M):
        import scipy.linalg

        return scipy.linalg.expm(M)

    @staticmethod
    def eig(M):
        return [complex(z) for z in np.linalg.eigvals(M)]


class Mp:
    num = staticmethod(mp.mpf)

    @staticmethod
    def zeros(n, m):
        return mp.zeros(n, m)

    @staticmethod
    def eye(n):
        return mp.eye(n)

    @staticmethod
    def mul(A, B):
        return A * B

    @staticmethod
    def expm(M):
        # Taylor series with scaling and squaring at 60 digits: exact to far below 1e-10.
        n = M.rows
        norm = max(sum(abs(M[i, j]) for j in range(n)) for i in range(n))
        k = 0
        while norm > 0.05:
            norm /= 2
            k += 1
        A = M / (mp.mpf(2) ** k)
        E = mp.eye(n)
        term = mp.eye(n)
        for j in range(1, 60):
            term = term * A / j
            E = E + term
            if mp.mnorm(term, 1) < mp.mpf(10) ** (-mp.mp.dps):
                break
        for _ in range(k):
            E = E * E
        return E

    @staticmethod
    def eig(M):
        return mp.eig(M, left=False, right=False)


def _layout(c):
    names = ["x", "y"]
    if c.mech == "filtered":
        names += ["wx", "wy"]
    names += ["u", "p"]
    if c.mech == "digital":
        names += ["qx", "qy"]
    core = len(names)
    names += ["s0", "s1"]  # latched words, transient within a frame
    return {n: i for i, n in enumerate(names)}, core


def frame_map(c, be):
    """The core state's one-frame map, from just before frame n's first sample."""
    ix, core = _layout(c)
    n = len(ix)
    N = be.num
    aT = N(c.aT)
    zeta = N(c.zeta)
    tf = N(c.tf) * aT
    h = N(c.horizon_ratio()) * aT
    g = N(c.horizon_ratio())  # digital: h / T
    M = be.zeros(n, n)  # continuous dynamics between events
    M[ix["x"], ix["y"]] = 1
    M[ix["y"], ix["u"]] = -1
    if c.mech == "filtered":
        for v, w in (("x", "wx"), ("y", "wy")):
            M[ix[w], ix[v]] = 1 / tf
            M[ix[w], ix[w]] = -1 / tf

    def sample_row(k):
        v = ("x", "y")[k]
        r = [N(0)] * n
        r[ix[v]] = N(1)
        if c.mech == "analog":
            for j in range(n):
                r[j] += h * M[ix[v], j]
        elif c.mech == "filtered":
            r[ix[v]] += h / tf
            r[ix["w" + v]] -= h / tf
        return r

    def apply_row(P, dst, row):
        # P: ext x core; row applied to the current ext state
        new = [sum((row[j] * P[j, col] for j in range(n)), N(0)) for col in range(core)]
        for col in range(core):
            P[dst, col] = new[col]

    whole = abs(c.d - 1) <= 1e-12
    tc = N(c.tc) * aT if not c.sample_hold else N(0)
    D = N(c.d) * aT
    events = [(N(0), 0, "s0"), (tc, 0, "s1")]
    events.append((N(0) if whole else D, 1, "dac"))
    events.sort(key=lambda e: (e[0], e[1]))
    # The computation follows the last sample; a DAC event at that same instant (D = T)
    # applies the previous frame's value, so it goes first.
    t_last = max(e[0] for e in events if e[2] != "dac")
    last_sample = max(i for i, e in enumerate(events) if e[0] == t_last)

    P = be.zeros(n, core)
    for i in range(core):
        P[i, i] = 1
    t = N(0)
    for i, (off, _, kind) in enumerate(events):
        if off > t:
            Phi = be.expm(M * (off - t))
            P = be.mul(Phi, P)
            t = off
        if kind == "dac":
            apply_row(P, ix["u"], [N(1) if j == ix["p"] else N(0) for j in range(n)])
        else:
            k = int(kind[1])
            apply_row(P, ix[kind], sample_row(k))
        if i == last_sample:
            words = []
            for k, s in enumerate(("s0", "s1")):
                r = [N(0)] * n
                r[ix[s]] = N(1)
                if c.mech == "digital":
                    r[ix[s]] = 1 + g
                    r[ix["q" + "xy"[k]]] = -g
                words.append(r)
            crow = [words[0][j] + 2 * zeta * words[1][j] for j in range(n)]
            apply_row(P, ix["p"], crow)  # from the previous words, before q is replaced
            if c.mech == "digital":
                apply_row(P, ix["qx"], [N(1) if j == ix["s0"] else N(0) for j in range(n)])
                apply_row(P, ix["qy"], [N(1) if j == ix["s1"] else N(0) for j in range(n)])
    if aT > t:
        P = be.mul(be.expm(M * (aT - t)), P)
    Psi = be.zeros(core, core)
    for i in range(core):
        for j in range(core):
            Psi[i, j] = P[i, j]
    return Psi


def roots(c, be=Np, drop=None):
    """Non-delay z-roots of the frame map (|z| above a delay threshold)."""
    zs = be.eig(frame_map(c, be))
    if be is Mp:
        zs = [mp.mpc(z) for z in zs]
        thr = mp.mpf(10) ** -20 if drop is None else drop
    else:
        thr = 1e-9 if drop is None else drop
    return [z for z in zs if abs(z) > thr]


def max_abs(c, be=Np):
    return max(abs(z) for z in roots(c, be, drop=0))


def ideal_s(zeta):
    return complex(-zeta, math.sqrt(1 - zeta * zeta))


def _assign(rts, pred):
    """Nearest distinct roots to the two predictions; returns (indices, cost, runner-up cost)."""
    best, second = None, math.inf
    bc = math.inf
    for i in range(len(rts)):
        for j in range(len(rts)):
            if i == j:
                continue
            cost = abs(rts[i] - pred[0]) + abs(rts[j] - pred[1])
            if cost < bc:
                if best is not None:
                    second = min(second, bc)
                best, bc = (i, j), cost
            elif cost < second and set((i, j)) != set(best):
                second = cost
    return best, bc, second


def principal(c, start=1e-3, max_steps=20000):
    """Principal pair at c.aT by continuation in aT (numpy), from aT = start*... small.

    Returns the two tracked roots (the one from Im z > 0 first) at c.aT in double."""
    s = ideal_s(c.zeta)
    a0 = min(c.aT, start)
    rts = roots(c.scaled(a0))
    pred = [cmath.exp(s * a0), cmath.exp(s.conjugate() * a0)]
    idx, cost, second = _assign(rts, pred)
    if second < 4 * cost:
        raise RuntimeError("reference: ambiguous start at aT %g" % a0)
    z = [rts[idx[0]], rts[idx[1]]]
    zprev, aprev = None, None
    a = a0
    step = a0 * 0.05
    steps = 0
    while a < c.aT:
        nxt = min(c.aT, a + step)
        if zprev is None:
            p = [zi ** (nxt / a) for zi in z]
        else:
            f = (nxt - a) / (a - aprev)
            p = [z[i] + (z[i] - zprev[i]) * f for i in range(2)]
        rts = roots(c.scaled(nxt))
        idx, cost, second = _assign(rts, p)
        # The two members of one pair swap harmlessly; what must be clear is the set.
        if idx is not None and (second > 4 * cost or cost < 1e-12):
            zprev, aprev = z, a
            z = [rts[idx[0]], rts[idx[1]]]
            a = nxt
            step = min(step * 1.5, a * 0.1)
        else:
            step /= 2
            if step < 1e-14 * a:
                # A meeting (a double root): continuity cannot tell its roots apart. Each
                # track takes, of the roots about as near as the runner-up allows, the
                # slowest (largest |z|): a convention that does not depend on rounding.
                zprev, aprev = z, a
                pick = list(idx)
                for k in range(2):
                    for i in range(len(rts)):
                        if i == pick[1 - k] or abs(rts[i] - p[k]) > second * (1 + 1e-9):
                            continue
                        if abs(rts[i]) > abs(rts[pick[k]]) or (
                            abs(rts[i]) == abs(rts[pick[k]]) and rts[i].imag > rts[pick[k]].imag
                        ):
                            pick[k] = i
                z = [rts[pick[0]], rts[pick[1]]]
                a = nxt
        steps += 1
        if steps > max_steps:
            raise RuntimeError("reference: continuation did not finish")
    return z


def refine(c, z_approx):
    """The mpmath roots nearest the double-precision ones, and all mpmath roots."""
    rts = roots(c, Mp)
    out = []
    used = set()
    for za in z_approx:
        best = min((i for i in range(len(rts)) if i not in used), key=lambda i: abs(complex(rts[i]) - za))
        used.add(best)
        out.append(rts[best])
    return out, rts


def figures(c):
    """Everything the theory reports for the built-in loop, at 60 digits."""
    zd = principal(c)
    (z1, z2), allr = refine(c, zd)
    aT = mp.mpf(c.aT)
    zeta = mp.mpf(c.zeta)
    res = {"max_abs_root": max(abs(z) for z in allr)}
    split = abs(mp.im(z1)) < mp.mpf(10) ** -30 and abs(mp.im(z2)) < mp.mpf(10) ** -30
    # A complex pair that is conjugate: oscillatory. Two real roots: split.
    if not split and abs(z1 - mp.conj(z2)) > mp.mpf(10) ** -25 * abs(z1):
        # one member met an extraneous root: the real one left is the principal
        real = [z for z in (z1, z2) if abs(mp.im(z)) < mp.mpf(10) ** -30]
        res["odd"] = True
        if real:
            split = True
            z1 = z2 = real[0]
    res["oscillatory"] = not split
    if split:
        slow = max((z1, z2), key=abs)
        res["real_roots"] = sorted({float(mp.re(z1)), float(mp.re(z2))}, key=abs, reverse=True)
        res["zeta_hat"] = -mp.log(abs(slow)) / aT
        res["freq_ratio"] = None
        res["principal_z"] = complex(slow)
        return res
    zp = z1 if mp.im(z1) > 0 else z2
    sig = mp.log(abs(zp)) / aT
    om = mp.arg(zp) / aT
    res["zeta_hat"] = -sig
    res["freq_ratio"] = om / mp.sqrt(1 - zeta**2)
    res["a_hat_ratio"] = mp.sqrt(sig**2 + om**2)
    res["zeta_std"] = -sig / res["a_hat_ratio"]
    res["principal_z"] = complex(zp)
    return res


def stability_limit(c, lo=1e-3, hi=20.0, grid=400):
    """The first aT where max|z| reaches 1 going up from a small frame (numpy, bisected)."""
    prev = lo
    if max_abs(c.scaled(lo)) >= 1:
        return None
    ratio = (hi / lo) ** (1 / grid)
    a = lo
    while a < hi:
        a2 = a * ratio
        if max_abs(c.scaled(a2)) >= 1:
            lo_, hi_ = a, a2
            for _ in range(60):
                mid = 0.5 * (lo_ + hi_)
                if max_abs(c.scaled(mid)) >= 1:
                    hi_ = mid
                else:
                    lo_ = mid
            return 0.5 * (lo_ + hi_)
        a = a2
    return None


def poly_roots_A1(zeta, aT):
    """A.1 (no updating, paper timing): z^3 - 2z^2 + (1 + 2 zeta aT + (aT)^2/2) z - 2 zeta aT + (aT)^2/2."""
    zeta, aT = mp.mpf(zeta), mp.mpf(aT)
    return mp.polyroots([1, -2, 1 + 2 * zeta * aT + aT**2 / 2, -2 * zeta * aT + aT**2 / 2], maxsteps=200, extraprec=200)


def poly_roots_B1(zeta, aT):
    """B.1 (analog updating, paper timing)."""
    zeta, aT = mp.mpf(zeta), mp.mpf(aT)
    return mp.polyroots(
        [1, -2, 1 + 5 * zeta * aT + 2 * aT**2, -(8 * zeta * aT + aT**2), 3 * zeta * aT], maxsteps=200, extraprec=200
    )
