#!/usr/bin/env python3
"""What frame rate does my loop need, with and without rate updating?

A notebook-style walk through the hybridsim Python module (docs/python.md):
  1. ask the theory for the largest frame that keeps both errors within the bound,
  2. run the emulator at that frame and measure the errors from its own samples,
  3. optionally, draw the errors against frames per radian (matplotlib).

    PYTHONPATH=build/release/python python3 examples/python/frame_rate.py [--freq 1Hz] [--zeta 0.2]
        [--max-error 1%] [--plot errors.png]
"""
import argparse

import hybridsim

ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--freq", default="1Hz")
ap.add_argument("--zeta", type=float, default=0.2)
ap.add_argument("--max-error", default="1%")
ap.add_argument("--plot", help="also draw the errors against frames per radian to this file")
o = ap.parse_args()

# %% 1. The requirement, from the exact theory: one row per updating mechanism.
need = hybridsim.require(freq=o.freq, zeta=o.zeta, max_error=o.max_error, mechanisms=["none", "analog"])
bound = need.bound.max_error
print(f"loop: {o.freq}, zeta {o.zeta}; bound {bound:.3g} on the frequency error and the "
      f"{need.bound.damping_error} damping error")
print(f"{'':24}{'max frame':>12}{'frames/rad':>12}{'limited by':>12}")
chosen = {}
for m in need.rows:
    label = "without updating" if m.mechanism == "none" else "with updating (analog)"
    print(f"{label:24}{m.max_frame_s * 1e3:>9.4f} ms{m.frames_per_radian:>12.1f}{m.limited_by:>12}")
    chosen[m.mechanism] = m

# %% 2. The proof: run the loop at each frame and measure (virtual clock, exact integrator).
print("\nmeasured at that frame (the emulator's own samples, fitted):")
for name, m in chosen.items():
    # The frame in seconds, as a float: exactly the double the search found.
    r = hybridsim.run(freq=o.freq, zeta=o.zeta, frame=m.max_frame_s, update=(name == "analog"),
                      integrator="exact", duration="20s")
    freq_err = abs(r.measured.freq_ratio - 1)
    damp_err = abs(r.measured.zeta_hat - o.zeta)
    if need.bound.damping_error == "relative":
        damp_err /= o.zeta
    print(f"  {name:8} freq error {freq_err:.5f}, damping error {damp_err:.5f} "
          f"(bound {bound:.3g}; theory {m.freq_error:.5f}, {m.damping_error:.5f}); "
          f"{len(r.frames['t'])} frames")

# %% 3. The picture: both errors against frames per radian, theory only (fast).
if o.plot:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = hybridsim.sweep(zeta=o.zeta, aT="0.001:0.3:x1.1", mechanisms=["none", "analog"], measure=False)
    fig, ax = plt.subplots(figsize=(6.4, 4.2), layout="constrained")
    for name, style in (("none", "-"), ("analog", "--")):
        pts = [p for p in s.rows if p.mechanism == name and p.exact.oscillatory]
        fpr = [p.frames_per_radian for p in pts]
        label = "no updating" if name == "none" else "updating"
        ax.loglog(fpr, [abs(p.exact.freq_ratio - 1) for p in pts], "C0" + style,
                  label=rf"$|\hat\omega/\omega - 1|$, {label}")
        ax.loglog(fpr, [abs(p.exact.zeta_hat - o.zeta) / o.zeta for p in pts], "C1" + style,
                  label=rf"$|\hat\zeta - \zeta|/\zeta$, {label}")
    ax.axhline(bound, color="0.5", lw=0.8, label=f"bound {bound:g}")
    ax.set_xlabel(r"frames per radian, $1/(aT)$")
    ax.set_ylabel("error")
    ax.set_title(rf"Errors of the hybrid loop, $\zeta = {o.zeta}$ (exact theory)")
    ax.legend(fontsize=8)
    fig.savefig(o.plot, dpi=120)
    print(f"\nfigure: {o.plot}")
