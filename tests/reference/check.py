#!/usr/bin/python3
"""Checks `hybridsim theory` and `hybridsim run` against the independent reference (frame_map.py)
on a seeded random sample of loops across the range the tool accepts.

  check.py --hybridsim build/release/hybridsim --theory 150 --run 30 --seed 1 [--time-limit 50]

Exit 0 when every check holds, 1 when one fails (each failure printed with its command
line), 77 when mpmath/numpy/scipy are missing (ctest SKIP_RETURN_CODE).
"""

import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile
import time

try:
    import mpmath as mp  # noqa: F401
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
except ImportError as e:
    print("reference check skipped: %s (tools/install-deps installs python3-mpmath, python3-scipy)" % e)
    sys.exit(77)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import frame_map as fm  # noqa: E402

TOL = 1e-10  # theory vs reference, relative
FIT_TOL = 1e-6  # run's fit vs reference
MARGINAL = 1e-9


def rel(a, b):
    a, b = float(a), float(b)
    return abs(a - b) / max(abs(b), 1e-300)


def random_case(rng):
    zeta = rng.uniform(0.02, 0.95)
    mech = rng.choice(fm.MECHANISMS)
    c = fm.Case(zeta, 0.1, mech)
    if mech == "filtered":
        c.tf = math.exp(rng.uniform(math.log(0.1), math.log(2.0)))
    if rng.random() < 0.4:
        c.sample_hold = False
        c.tc = rng.uniform(0.01, 0.3)
    if rng.random() < 0.4:
        c.d = rng.uniform(max(0.2, 2 * c.tc + 0.01), 0.99)
    if mech != "none" and rng.random() < 0.25:
        c.h = rng.uniform(0.3, 2.5)
    return c


def cli_args(c, a, extra_frame=None):
    T = c.aT / a
    args = ["--a", repr(a), "--zeta", repr(c.zeta)]
    args += ["--frame", repr(T) + "s"] if extra_frame else ["--aT", repr(c.aT)]
    if c.mech != "none":
        args += ["--update", "--derivative", c.mech]
        if c.mech == "filtered":
            args += ["--tf", repr(c.tf * T) + "s"]
        if c.h is not None:
            args += ["--horizon", repr(c.h * T) + "s"]
    if abs(c.d - 1) > 1e-12:
        args += ["--dac-delay", repr(c.d * T) + "s"]
    if not c.sample_hold:
        args += ["--no-sample-hold", "--conversion-time", repr(c.tc * T) + "s"]
    return args


class Checker:
    def __init__(self, exe, verbose):
        self.exe, self.verbose = exe, verbose
        self.failures = []
        self.worst = {}
        self.counts = {}

    def count(self, what):
        self.counts[what] = self.counts.get(what, 0) + 1

    def err(self, key, value):
        if value > self.worst.get(key, (0, None))[0]:
            self.worst[key] = (value, self.current)

    def fail(self, msg):
        self.failures.append("%s\n    %s" % (msg, self.current))

    def theory(self, c, a):
        args = [self.exe, "theory"] + cli_args(c, a) + ["--json", "-", "-q"]
        self.current = " ".join(args)
        p = subprocess.run(args, capture_output=True, text=True)
        if p.returncode != 0:
            self.fail("theory exit %d: %s" % (p.returncode, p.stderr.strip()))
            return None
        return json.loads(p.stdout)["theory"]["exact"]

    def check_theory(self, c, a, ref):
        self.count("theory")
        ex = self.theory(c, a)
        if ex is None:
            return
        m = float(ref["max_abs_root"])
        e = rel(ex["max_abs_root"], m)
        self.err("max|z|", e)
        if e > TOL:
            self.fail("max|z| %r vs reference %.17g (rel %.2g)" % (ex["max_abs_root"], m, e))
        verdict = ex["stability"]
        want = "stable" if m < 1 - MARGINAL else "unstable" if m > 1 + MARGINAL else None
        if want is not None and verdict != want:
            self.fail("verdict %s, reference max|z| = %.17g" % (verdict, m))
        if ref["oscillatory"] != ex["oscillatory"]:
            self.fail("oscillatory %s, reference %s" % (ex["oscillatory"], ref["oscillatory"]))
            return
        if not ref["oscillatory"]:
            self.count("theory split")
            if ex["freq_ratio"] is not None or ex.get("a_hat_ratio") is not None:
                self.fail("split pair: freq_ratio %r, a_hat_ratio %r (want null)" % (ex["freq_ratio"], ex["a_hat_ratio"]))
            rr = ex.get("real_roots")
            if not rr or len(rr) != len(ref["real_roots"]):
                self.fail("split pair: real_roots %r, reference %r" % (rr, ref["real_roots"]))
            else:
                for got, want_z in zip(rr, ref["real_roots"]):
                    e = rel(got["z"], want_z)
                    self.err("split z", e)
                    if e > TOL:
                        self.fail("split root %r vs %r" % (got["z"], want_z))
            keys = ["zeta_hat"]
        else:
            keys = ["freq_ratio", "zeta_hat", "a_hat_ratio", "zeta_std"]
        for k in keys:
            e = rel(ex[k], ref[k])
            self.err(k, e)
            if e > TOL:
                self.fail("%s %r vs reference %.17g (rel %.2g)" % (k, ex[k], float(ref[k]), e))

    def check_verdict(self, c, a, limit):
        # Just inside and outside the band around the reference's limit: the verdict must be
        # right wherever the reference's max|z| is outside 1 +- 1e-9.
        for f in (1 - 1e-6, 1 + 1e-6):
            cc = c.scaled(limit * f)
            m = fm.max_abs(cc, fm.Mp)
            self.count("verdict")
            ex = self.theory(cc, a)
            if ex is None:
                continue
            want = "stable" if m < 1 - MARGINAL else "unstable" if m > 1 + MARGINAL else None
            if want is not None and ex["stability"] != want:
                self.fail("verdict %s, reference max|z| = %.17g" % (ex["stability"], float(m)))

    def run(self, c, a, frames, csv=None):
        T = c.aT / a
        args = [self.exe, "run", "--clock", "virtual", "--no-lcm", "--integrator", "exact"]
        args += cli_args(c, a, extra_frame=True) + ["--duration", repr(frames * T) + "s", "--json", "-", "-q"]
        if csv:
            args += ["--csv", csv]
        self.current = " ".join(args)
        p = subprocess.run(args, capture_output=True, text=True)
        return p, (json.loads(p.stdout) if p.stdout.strip() else None)

    def check_run_stable(self, c, a, ref):
        self.count("run stable")
        zeta_hat = float(ref["zeta_hat"])
        # long enough for the mode to be seen (40 periods or 12 time constants), bounded
        per = 2 * math.pi / max(1e-9, math.sqrt(1 - c.zeta**2))
        tau = 12 / max(zeta_hat, 1e-3)
        frames = int(min(max(40 * per, tau) / c.aT, 400000)) + 50
        p, d = self.run(c, a, frames)
        if p.returncode != 0 or d is None:
            self.fail("run exit %d: %s" % (p.returncode, p.stderr.strip()[-300:]))
            return
        m = d["measured"]
        keys = ["zeta_hat"] + (["freq_ratio"] if ref["oscillatory"] else [])

        def agrees(fig):
            return all(fig.get(k) is not None and rel(fig[k], ref[k]) <= FIT_TOL for k in keys)

        if ref["oscillatory"] != m["oscillatory"] and not m.get("ambiguous"):
            self.fail("run oscillatory %s, reference %s (z %r)" % (m["oscillatory"], ref["oscillatory"], ref["principal_z"]))
            return
        if agrees(m):
            for k in keys:
                self.err("fit " + k, rel(m[k], ref[k]))
            return
        alt = m.get("alternative")
        if m.get("ambiguous") and alt and agrees(alt):
            self.count("run ambiguous, alternative is the reference")
            return
        self.fail(
            "fit zeta_hat %r freq_ratio %r (ambiguous %s, alternative %r) vs reference %.12g / %s"
            % (m["zeta_hat"], m["freq_ratio"], m.get("ambiguous"), alt, zeta_hat,
               ("%.12g" % float(ref["freq_ratio"])) if ref["oscillatory"] else "split")
        )

    def check_run_divergent(self, c, a, m_ref):
        self.count("run divergent")
        # enough frames for the growth to reach the bound (1e3 x table range) from x0 = 1
        grow = math.log(max(m_ref, 1 + 1e-9))
        frames = int(min(25 / grow, 2000000)) + 100
        with tempfile.TemporaryDirectory() as tmp:
            csv = os.path.join(tmp, "f.csv")
            p, d = self.run(c, a, frames, csv)
            if p.returncode != 1 or "diverged" not in p.stderr:
                self.fail("divergent run (max|z| %.6g): exit %d, %s" % (m_ref, p.returncode, p.stderr.strip()[-200:]))
                return
            n = d["measured"]["diverged_frame"] if d else None
            with open(csv) as f:
                rows = sum(1 for _ in f) - 1
            if n is None or rows != n + 1:
                self.fail("divergent run: diverged_frame %r but %d CSV rows" % (n, rows))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hybridsim", required=True)
    ap.add_argument("--theory", type=int, default=150)
    ap.add_argument("--run", type=int, default=30)
    ap.add_argument("--divergent", type=int, default=None, help="default run/3")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--time-limit", type=float, default=1e9, help="stop starting cases after this many seconds")
    ap.add_argument("-v", "--verbose", action="store_true")
    o = ap.parse_args()
    rng = random.Random(o.seed)
    ck = Checker(o.hybridsim, o.verbose)
    t0 = time.time()
    ndiv = o.run // 3 if o.divergent is None else o.divergent
    plan = ["theory"] * o.theory + ["run"] * o.run + ["div"] * ndiv
    rng.shuffle(plan)
    done = 0
    for kind in plan:
        if time.time() - t0 > o.time_limit:
            break
        c = random_case(rng)
        a = math.exp(rng.uniform(math.log(1e-2), math.log(1e5)))
        limit = fm.stability_limit(c)
        ck.current = "case %s" % vars(c)
        if kind == "div":
            if limit is None:
                continue
            c = c.scaled(limit * rng.uniform(1.001, 1.3))
            m = float(fm.max_abs(c, fm.Mp))
            if m <= 1 + 1e-6:  # not divergent there (a second stable window)
                continue
            ck.check_run_divergent(c, a, m)
            done += 1
            continue
        top = 0.99 * limit if limit else 5.0
        u = rng.random()
        aT = top * (rng.uniform(0.5, 1.0) if u < 0.6 else math.exp(rng.uniform(math.log(1e-3), 0)))
        c = c.scaled(aT)
        try:
            ref = fm.figures(c)
        except RuntimeError as e:
            ck.fail("reference: %s" % e)
            continue
        if kind == "theory":
            ck.check_theory(c, a, ref)
            if limit and rng.random() < 0.2:
                ck.check_verdict(c, a, limit)
        else:
            if limit is None or float(ref["max_abs_root"]) >= 1:
                continue
            ck.check_run_stable(c, a, ref)
        done += 1
    print("reference check: %d cases in %.1f s (seed %d)" % (done, time.time() - t0, o.seed))
    for k, v in sorted(ck.counts.items()):
        print("  %-45s %d" % (k, v))
    for k, (v, cmd) in sorted(ck.worst.items()):
        print("  worst rel error %-12s %.3g" % (k, v) + ("\n      %s" % cmd if o.verbose else ""))
    for f in ck.failures:
        print("FAIL " + f)
    print("%d failures" % len(ck.failures))
    return 1 if ck.failures else 0


if __name__ == "__main__":
    sys.exit(main())
