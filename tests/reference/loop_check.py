#!/usr/bin/python3
"""Checks every mode's hybrid root of `hybridsim sweep --loop` and `theory --loop` against
the independent reference for loop files (loop_map.py) on the grid of loop_grid.py:
linear and equations loops, 1-4 tables, stiff (mode spread up to 1e6), a split pair, an
unstable operating point; every mechanism at each loop's frames.

  loop_check.py --hybridsim build/release/hybridsim [--tol 1e-9] [--verbose]

Per mode: |s_hat - s_ref| / |s| <= tol (s the mode's continuous root), the same kind
(complex, real, or no root left: |z| < 1e-4), and theory --loop's modes table the same
roots. Exit 0 when every check holds, 1 when one fails (each printed with its command), 77
when mpmath/numpy/scipy are missing (ctest SKIP_RETURN_CODE).
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

try:
    import mpmath as mp
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
except ImportError as e:
    print("loop reference check skipped: %s (tools/install-deps installs python3-mpmath, python3-scipy)" % e)
    sys.exit(77)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import loop_grid  # noqa: E402
import loop_map as lm  # noqa: E402

GONE = 1e-4  # |z| under which a mode has no root left (docs/loop-file.md)
MECHS = ("none", "analog", "filtered", "digital")
TF_RATIO = 0.5


def run(exe, args):
    env = dict(os.environ, LCM_DEFAULT_URL="memq://")
    p = subprocess.run([exe] + args, capture_output=True, text=True, env=env, timeout=300)
    return p.returncode, p.stdout, p.stderr


class Checker:
    def __init__(self, exe, tol, verbose):
        self.exe, self.tol, self.verbose = exe, tol, verbose
        self.failures, self.checked, self.worst = [], 0, 0.0

    def fail(self, what, cmd):
        self.failures.append("%s\n    %s" % (what, " ".join(cmd)))

    def reference(self, A, B, C, J, T, mech):
        c = lm.LoopCase(A, B, C, J, T, mech, tf=TF_RATIO * T if mech == "filtered" else 0.0)
        modes = lm.continuous_modes(c)
        roots, max_abs = lm.hybrid_roots(c, modes, GONE)
        out = [(md, s, kind) for md, (s, kind) in zip(modes, roots)]
        return out, max_abs

    def compare(self, label, md, s_ref, kind, root, cmd):
        """root: None or (sigma, omega, oscillatory) from the product."""
        self.checked += 1
        if kind == "gone":
            if root is not None:
                self.fail("%s: the reference has no root left (|z| < %g), the product gives %r" % (label, GONE, root), cmd)
            return
        if root is None:
            self.fail("%s: no root from the product; reference s^ = %s (%s)" % (label, mp.nstr(s_ref, 12), kind), cmd)
            return
        sigma, omega, osc = root
        if osc != (kind == "complex"):
            self.fail("%s: oscillatory %s, the reference's root is %s (s^ = %s)" % (label, osc, kind, mp.nstr(s_ref, 12)), cmd)
            return
        err = float(abs(mp.mpc(sigma, omega) - s_ref) / abs(md.s))
        self.worst = max(self.worst, err)
        if self.verbose:
            print("  %-40s %-8s s^ = %-32s err %.2e" % (label, kind, mp.nstr(s_ref, 10), err))
        if not err <= self.tol:
            self.fail(
                "%s: s^ = %.15g%+.15gi, reference %s: error %.3g of |s| (tolerance %g)"
                % (label, sigma, omega, mp.nstr(s_ref, 15), err, self.tol),
                cmd,
            )

    def sweep(self, path, name, A, B, C, J, frames):
        cmd = ["sweep", "--loop", path, "--frame", ",".join(repr(T) + "s" for T in frames)]
        cmd += ["--mechanisms", "all", "--tf-ratio", repr(TF_RATIO), "--json", "-", "-q"]
        rc, out, err = run(self.exe, cmd)
        if rc != 0:
            self.fail("%s: sweep exit %d: %s" % (name, rc, err.strip()), cmd)
            return
        pts = json.loads(out)["points"]
        by = {(round(p["frame_s"] / frames[0], 9), p["mechanism"], p["mode"]): p for p in pts}
        for T in frames:
            for mech in MECHS:
                ref, _ = self.reference(A, B, C, J, T, mech)
                for k, (md, s, kind) in enumerate(ref, start=1):
                    p = by.get((round(T / frames[0], 9), mech, k))
                    label = "%s T=%g %s mode %d" % (name, T, mech, k)
                    if p is None:
                        self.fail("%s: missing from the sweep" % label, cmd)
                        continue
                    r = p["root"]
                    root = None if r is None else (r["sigma"], r["omega"], r["oscillatory"])
                    self.compare(label, md, s, kind, root, cmd)

    def theory(self, path, name, A, B, C, J, T, mech):
        cmd = ["theory", "--loop", path, "--frame", repr(T) + "s", "--json", "-", "-q"]
        if mech != "none":
            cmd += ["--update", "--derivative", mech]
            if mech == "filtered":
                cmd += ["--tf", repr(TF_RATIO * T) + "s"]
        rc, out, err = run(self.exe, cmd)
        if rc != 0:
            self.fail("%s: theory exit %d: %s" % (name, rc, err.strip()), cmd)
            return
        doc = json.loads(out)
        ref, max_abs = self.reference(A, B, C, J, T, mech)
        got = float(doc["theory"]["exact"]["max_abs_root"])
        self.checked += 1
        if abs(got - float(max_abs)) > 1e-9 * float(max_abs):
            self.fail("%s T=%g %s: max|z| %.15g, reference %s" % (name, T, mech, got, mp.nstr(max_abs, 15)), cmd)
        if "modes" not in doc:
            return  # a linear loop file: theory lists the principal root only
        for row in doc["modes"]:
            s = complex(row["continuous"]["sigma"], row["continuous"]["omega"])
            k = min(range(len(ref)), key=lambda i: abs(ref[i][0].s - s))
            md, s_ref, kind = ref[k]
            h = row["hybrid"]
            root = None
            if h is not None:
                # The table lists omega^ = |arg z| / T: 0 or pi/T for a real root.
                real = h["omega"] == 0 or abs(h["omega"] * T - math.pi) < 1e-9
                root = (h["sigma"], h["omega"], not real)
            s_ref = mp.mpc(mp.re(s_ref), abs(mp.im(s_ref)))
            self.compare("%s T=%g %s theory mode %d" % (name, T, mech, k + 1), md, s_ref, kind, root, cmd)


def require_checks(ck, tmp, grid):
    """require --loop on the stiff loops answers every mode (exit 0); at the unstable
    operating point it does not call the loop stable; run --mode N of a stiff loop is
    judged against that mode's reference root."""
    by = {g[0]: g for g in grid}
    for name in ("stiff-eq-1220", "stiff-lin-1e+06"):
        path = os.path.join(tmp, name + ".json")
        cmd = ["require", "--loop", path, "--json", "-", "-q"]
        rc, out, err = run(ck.exe, cmd)
        ck.checked += 1
        if rc != 0:
            ck.fail("%s: require exit %d: %s" % (name, rc, err.strip()), cmd)
            continue
        for m in json.loads(out)["modes"]:
            for a in m["mechanisms"]:
                if not a["found"] or not a["max_frame_s"] > 0:
                    ck.fail("%s: require found no frame for mode %d %s" % (name, m["number"], a["name"]), cmd)
    path = os.path.join(tmp, "vdp.json")
    cmd = ["require", "--loop", path, "--json", "-", "-q"]
    rc, out, err = run(ck.exe, cmd)
    ck.checked += 1
    if rc != 0:
        ck.fail("vdp: require exit %d: %s" % (rc, err.strip()), cmd)
    else:
        for m in json.loads(out)["modes"]:
            for a in m["mechanisms"]:
                note = a["stability_note"] or ""
                if "stable over the whole scan" in note or "continuous loop is unstable" not in note:
                    ck.fail("vdp: %s stability note %r for a loop unstable at every frame" % (a["name"], note), cmd)
    # run --mode on the stiff loop: its theory is the mode's continued root.
    name, spec, A, B, C, J, frames = by["stiff-eq-1220"]
    T = 0.008
    ref, _ = ck.reference(A, B, C, J, T, "none")
    for k in (1,):
        cmd = ["run", "--loop", os.path.join(tmp, name + ".json"), "--frame", repr(T) + "s", "--mode", str(k)]
        cmd += ["--duration", "1s", "--clock", "virtual", "--no-lcm", "--json", "-", "-q"]
        rc, out, err = run(ck.exe, cmd)
        if rc not in (0, 1):
            ck.fail("%s: run --mode %d exit %d: %s" % (name, k, rc, err.strip()), cmd)
            continue
        th = json.loads(out)["theory"]["exact"]
        p = [r for r in th["roots"] if r.get("kind") == "principal"]
        md, s_ref, kind = ref[k - 1]
        root = None if not p else (p[0]["sigma"], abs(p[0]["omega"]), kind == "complex")
        ck.compare("%s T=%g run --mode %d" % (name, T, k), md, s_ref, kind, root, cmd)


def meeting_checks(ck):
    """The built-in loop where a pair re-splits (analog updating, D = 0.6T, zeta 0.5): the
    same principal root at a = 1 and a = 1e5, the reference's (frame_map.py: at a meeting
    the slower root), and a message that says so."""
    import frame_map as fm

    aT = 1.5590360225393325
    ref = fm.figures(fm.Case(0.5, aT, "analog", d=0.6))
    for a in (1.0, 1e5):
        T = aT / a
        cmd = ["theory", "--a", repr(a), "--zeta", "0.5", "--frame", repr(T) + "s", "--dac-delay", repr(0.6 * T) + "s"]
        cmd += ["--update", "--json", "-", "-q"]
        rc, out, err = run(ck.exe, cmd)
        ck.checked += 1
        if rc != 0:
            ck.fail("meeting: theory exit %d: %s" % (rc, err.strip()), cmd)
            continue
        ex = json.loads(out)["theory"]["exact"]
        zh = ex["zeta_hat"]
        if abs(zh - float(ref["zeta_hat"])) > 1e-9 * abs(float(ref["zeta_hat"])):
            ck.fail("meeting a=%g: zeta_hat %.15g, reference %.15g" % (a, zh, float(ref["zeta_hat"])), cmd)
        if "met another root" not in (ex.get("message") or ""):
            ck.fail("meeting a=%g: no word of the meeting in %r" % (a, ex.get("message")), cmd)


def short_frame_checks(ck):
    """require on the built-in loop searches down to aT 1e-7 (where theory is valid), not
    1e-5: a bound of 1e-6 on the damping without updating is met near aT 3e-7, and the
    reference's relative damping error at the answer is the bound."""
    import frame_map as fm

    cmd = ["require", "--zeta", "0.2", "--max-error", "1e-6", "--mechanisms", "none", "--json", "-", "-q"]
    rc, out, err = run(ck.exe, cmd)
    ck.checked += 1
    if rc != 0:
        ck.fail("short frame: require exit %d: %s" % (rc, err.strip()), cmd)
        return
    m = json.loads(out)["mechanisms"][0]
    if not m["found"]:
        ck.fail("short frame: require found no frame for a bound met near aT 3e-7", cmd)
        return
    zh = float(fm.figures(fm.Case(0.2, m["max_aT"], "none"))["zeta_hat"])
    e = abs(zh - 0.2) / 0.2
    if abs(e - 1e-6) > 1e-3 * 1e-6:
        ck.fail("short frame: at the answer aT = %g the reference's damping error is %g, not the bound 1e-6" % (m["max_aT"], e), cmd)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--hybridsim", required=True)
    ap.add_argument("--tol", type=float, default=1e-9)
    ap.add_argument("--verbose", action="store_true")
    a = ap.parse_args()
    ck = Checker(a.hybridsim, a.tol, a.verbose)
    t0 = time.time()
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec, A, B, C, J, frames in loop_grid.loops():
            path = os.path.join(tmp, name + ".json")
            with open(path, "w") as f:
                json.dump(spec, f)
            ck.sweep(path, name, A, B, C, J, frames)
            for mech in MECHS:
                ck.theory(path, name, A, B, C, J, frames[-1], mech)
        require_checks(ck, tmp, loop_grid.loops())
        meeting_checks(ck)
        short_frame_checks(ck)
    print(
        "loop reference check: %d mode roots, worst error %.2e of |s| (tolerance %g), %d failures, %.1f s"
        % (ck.checked, ck.worst, a.tol, len(ck.failures), time.time() - t0)
    )
    for f in ck.failures:
        print("FAIL " + f)
    return 1 if ck.failures else 0


if __name__ == "__main__":
    sys.exit(main())
