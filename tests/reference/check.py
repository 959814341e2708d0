#!/usr/bin/python3
"""Checks `hybridsim theory` and `hybridsim run` against the independent reference (frame_map.py)
on a seeded random sample of loops across the range the tool accepts.

  check.py --hybridsim build/release/hybridsim --theory 150 --run 30 --seed 1 [--time-limit 50]

Exit 0 when every check holds, 1 when one fails (each failure printed with its command
line), 77 when mpmath/numpy/scipy are missing (ctest SKIP_RETURN_CODE).
"""

import argparse
import csv as _csv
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

    def check_loop_file(self, c, a, ref):
        # The same loop as a loop file (no single a: the theory scales by the frame time).
        self.count("theory --loop (built-in loop as a file)")
        zeta = c.zeta
        loop = {
            "name": "ref-loop",
            "states": [{"name": "x", "initial": 1.0}, {"name": "xdot", "initial": 0.0}],
            "A": [[0, 1], [0, 0]],
            "input": {"xdot": 1},
            "channels": [{"name": "x", "state": "x"}, {"name": "xdot", "state": "xdot"}],
            "functions": [{"dac": {"xdot": -1}, "table": {
                "name": "F", "inputs": ["x", "xdot"],
                "breakpoints": [[-1, 0, 1], [-a, 0, a]],
                "values": [[a * a * x + 2 * zeta * a * v for v in (-a, 0, a)] for x in (-1, 0, 1)],
                "extrapolation": "linear"}}],
        }
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "loop.json")
            with open(path, "w") as f:
                json.dump(loop, f)
            args = [self.exe, "theory", "--loop", path] + cli_args(c, a, extra_frame=True)[4:] + ["--json", "-", "-q"]
            self.current = " ".join(args)
            p = subprocess.run(args, capture_output=True, text=True)
        if p.returncode != 0:
            self.fail("theory --loop exit %d: %s" % (p.returncode, p.stderr.strip()))
            return
        ex = json.loads(p.stdout)["theory"]["exact"]
        # the loop's own a and zeta come from an eigen solve: compare the roots' figures
        keys = ["max_abs_root", "zeta_hat"] + (["freq_ratio", "a_hat_ratio", "zeta_std"] if ref["oscillatory"] else [])
        for k in keys:
            if ex.get(k) is None:
                self.fail("loop file: %s null" % k)
                continue
            e = rel(ex[k], ref[k])
            self.err("loop-file " + k, e)
            if e > TOL:
                self.fail("loop file %s %r vs reference %.17g (rel %.2g)" % (k, ex[k], float(ref[k]), e))

    def check_invariance(self, c, ref):
        # The same loop at a 1e-2 and 1e5 rad/s: every figure equal to 1e-10 (and to the reference).
        base = None
        for a in (1e-2, 1.0, 1e5):
            self.count("theory invariance (x3 a)")
            ex = self.theory(c, a)
            if ex is None:
                return
            if base is None:
                base = ex
                continue
            for k in ("freq_ratio", "zeta_hat", "a_hat_ratio", "zeta_std", "max_abs_root"):
                if (ex[k] is None) != (base[k] is None):
                    self.fail("%s null at one a only" % k)
                elif ex[k] is not None:
                    e = rel(ex[k], base[k])
                    self.err("a-invariance", e)
                    if e > TOL:
                        self.fail("%s %r at a = %g vs %r at a = 1e-2" % (k, ex[k], a, base[k]))

    def check_sweep(self, rng):
        # sweep's help says the errors do not depend on --freq: 1 Hz, 50 Hz and 1 kHz equal.
        zetas = ",".join("%.4f" % rng.uniform(0.02, 0.95) for _ in range(3))
        aTs = ",".join("%.4f" % rng.uniform(0.001, 0.6) for _ in range(3))
        out = {}
        for f in ("1Hz", "50Hz", "1kHz"):
            self.count("sweep --freq (9 points x 4 mechanisms)")
            args = [self.exe, "sweep", "--zeta", zetas, "--aT", aTs, "--freq", f, "--no-measure", "--json", "-", "-q"]
            self.current = " ".join(args)
            pr = subprocess.run(args, capture_output=True, text=True)
            if pr.returncode != 0:
                self.fail("sweep exit %d: %s" % (pr.returncode, pr.stderr.strip()))
                return
            out[f] = json.loads(pr.stdout)["points"]
        for f in ("50Hz", "1kHz"):
            for p0, p1 in zip(out["1Hz"], out[f]):
                for k in ("freq_ratio", "zeta_hat"):
                    v0, v1 = p0["exact"].get(k), p1["exact"].get(k)
                    if (v0 is None) != (v1 is None) or p0["stability"] != p1["stability"]:
                        self.fail("sweep point %s %s: %s differs at %s" % (p0["zeta"], p0["aT"], k, f))
                    elif v0 is not None:
                        e = rel(v1, v0)
                        self.err("sweep freq", e)
                        if e > TOL:
                            self.fail("sweep %s at zeta %s aT %s %s: %r vs %r at 1Hz" % (k, p0["zeta"], p0["aT"], f, v1, v0))

    def check_verdict(self, c, a, limit):
        # Just inside and outside the band around the reference's limit: the verdict must be
        # right wherever the reference's max|z| is outside 1 +- 1e-9.
        for f in (1 - 1e-6, 1 - 1e-8, 1 + 1e-8, 1 + 1e-6):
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
        frames = int(max(min(max(40 * per, tau) / c.aT, 400000), 1.5 * per / c.aT)) + 50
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
            # diverged_frame is the first frame whose channel feed left the ADC range: the
            # first CSV row with a channel's raw value past it (the run itself stops later,
            # where a channel passes the divergence bound).
            n = d["measured"]["diverged_frame"] if d else None
            adc_range = d["config"]["adc_range"] if d else None
            with open(csv) as f:
                reader = _csv.DictReader(f)
                raw = [k for k in reader.fieldnames if k.endswith("_raw")]
                first = next((int(r["frame"]) for r in reader
                              if any(not abs(float(r[k])) <= adc_range for k in raw)), None)
            if n is None or first is None or n != first:
                self.fail("divergent run: diverged_frame %r but the CSV first leaves the ADC range at frame %r" % (n, first))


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
    # The reference itself against the paper's closed polynomials, at the paper's timing.
    for _ in range(4):
        zeta, aT = rng.uniform(0.02, 0.95), rng.uniform(0.001, 0.5)
        for mech, poly in (("none", fm.poly_roots_A1), ("analog", fm.poly_roots_B1)):
            mine = sorted(fm.roots(fm.Case(zeta, aT, mech), fm.Mp), key=lambda z: (float(abs(z)), float(mp.im(z))))
            paper = sorted(poly(zeta, aT), key=lambda z: (float(abs(z)), float(mp.im(z))))
            ck.count("reference vs A.1/B.1")
            if len(mine) != len(paper) or max(abs(x - y) for x, y in zip(mine, paper)) > 1e-40:
                ck.current = "zeta %r aT %r %s" % (zeta, aT, mech)
                ck.fail("reference frame map differs from the paper's polynomial")
    ck.check_sweep(rng)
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
        if u < 0.1 and kind == "theory":
            # where a pair splits: no updating or analog, zeta near 1, large frames
            c = fm.Case(rng.uniform(0.8, 0.95), 0.1, rng.choice(("none", "analog")))
            limit = fm.stability_limit(c)
            top = 0.99 * limit
            aT = top * rng.uniform(0.3, 1.0)
        elif u < 0.55:
            aT = top * rng.uniform(0.5, 1.0)
        elif u < 0.8:
            aT = top * math.exp(rng.uniform(math.log(1e-3), 0))
        else:
            # small frames (a 1 Hz loop at 10 us is aT 6e-5): |z| - 1 ~ zeta aT
            # (runs from 1e-5: a record must span a good part of a period, 6e5 frames at 1e-5)
            aT = math.exp(rng.uniform(math.log(1e-7 if kind == "theory" else 1e-5), math.log(1e-3)))
        c = c.scaled(aT)
        try:
            ref = fm.figures(c)
        except RuntimeError as e:
            ck.fail("reference: %s" % e)
            continue
        if kind == "theory":
            ck.check_theory(c, a, ref)
            if rng.random() < 0.1:
                ck.check_invariance(c, ref)
            if rng.random() < 0.15:
                ck.check_loop_file(c, a, ref)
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
