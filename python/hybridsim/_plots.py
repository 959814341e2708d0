"""The studies' pictures (matplotlib, drawn on a Figure of their own: no pyplot state, no
display needed): the requirement map and the Monte Carlo histograms."""

import math

import numpy as np

__all__ = ["plot_require_map", "plot_monte_carlo"]


def _figure(**kw):
    from matplotlib.figure import Figure

    return Figure(**kw)


def _save(fig, path):
    if path is not None:
        fig.savefig(path, bbox_inches="tight")
    return fig


def _mechanisms(rmap):
    seen = []
    for r in rmap._d["rows"]:
        m = r.get("mechanism")
        if m is not None and m not in seen:
            seen.append(m)
    return seen


def plot_require_map(rmap, path=None, mode=None, x=None, y=None):
    axes = rmap._d["op"]
    names = list(axes)
    if len(names) > 2 and (x is None or y is None):
        raise ValueError("plot: the map has more than two operating axes: name the two to draw (x=..., y=...)")
    x = x or names[0]
    y = y if y is not None else (names[1] if len(names) > 1 else None)
    for n in (x, y):
        if n is not None and n not in axes:
            raise ValueError(f"plot: '{n}' is not an axis of the map ({', '.join(names)})")
    others = [n for n in names if n not in (x, y)]
    if any(len(axes[n]) > 1 for n in others):
        raise ValueError(f"plot: the axes {', '.join(others)} have several values: one picture per value of them")
    mechs = _mechanisms(rmap)
    what = f"mode {mode}" if mode is not None else "the most any mode needs"
    xs = axes[x]
    if y is None:
        fig = _figure(figsize=(6.4, 4.2))
        ax = fig.add_subplot()
        for m in mechs:
            req = rmap.requirement(m, mode)
            ax.plot(xs, [req.get((v,), math.nan) for v in xs], marker="o", label=m)
        failed = [r[x] for r in rmap._d["rows"] if r["error"] is not None]
        if failed:
            ax.plot(failed, [ax.get_ylim()[0]] * len(failed), "kx", ms=9, label="failed (trim or analysis)")
        ax.set_xlabel(x)
        ax.set_ylabel("frames per second needed")
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(title="mechanism")
        ax.set_title(f"{rmap._d['loop']}: frame rate for the bound ({what})")
        return _save(fig, path)
    ys = axes[y]
    fig = _figure(figsize=(3.6 * len(mechs) + 1.2, 3.6))
    grids = []
    for m in mechs:
        req = rmap.requirement(m, mode)
        g = np.full((len(ys), len(xs)), math.nan)
        for key, fps in req.items():
            point = dict(zip(names, key))
            g[ys.index(point[y]), xs.index(point[x])] = fps
        grids.append(g)
    finite = np.concatenate([g[np.isfinite(g)] for g in grids]) if grids else np.array([])
    from matplotlib.colors import LogNorm

    norm = LogNorm(vmin=finite.min(), vmax=finite.max()) if finite.size and finite.min() > 0 else None
    panels = fig.subplots(1, len(mechs), squeeze=False)[0]
    im = None
    for ax, m, g in zip(panels, mechs, grids):
        im = ax.imshow(g, origin="lower", aspect="auto", norm=norm, cmap="viridis",
                       extent=None, interpolation="nearest")
        ax.set_xticks(range(len(xs)), [f"{v:g}" if isinstance(v, (int, float)) else str(v) for v in xs],
                      rotation=45)
        ax.set_yticks(range(len(ys)), [f"{v:g}" if isinstance(v, (int, float)) else str(v) for v in ys]
                      if ax is panels[0] else [])
        for (i, j) in zip(*np.where(np.isnan(g))):
            ax.text(j, i, "x", ha="center", va="center", color="red")
        ax.set_title(m)
        ax.set_xlabel(x)
    panels[0].set_ylabel(y)
    if im is not None:
        fig.colorbar(im, ax=list(panels), label="frames per second needed")
    fig.suptitle(f"{rmap._d['loop']}: frame rate for the bound ({what}; x: the trim or the analysis failed)")
    return _save(fig, path)


def plot_monte_carlo(mc, path=None, bins=20):
    fig = _figure(figsize=(9, 3.6))
    panels = fig.subplots(1, 2)
    s = mc.summary()
    for ax, key in zip(panels, ("zeta_hat", "freq_ratio")):
        v = mc._column(key)
        v = v[~np.isnan(v)]
        ax.hist(v, bins=bins, color="tab:blue", alpha=0.75, label=f"measured ({len(v)} seeds)")
        th = s[key]["theory"]
        if th is not None and not math.isnan(th):
            ax.axvline(th, color="tab:red", lw=2, label="linear theory")
        if not math.isnan(s[key]["mean"]):
            ax.axvline(s[key]["mean"], color="k", ls="--", label="mean")
        ax.set_xlabel(key)
        ax.set_ylabel("seeds")
        ax.ticklabel_format(useOffset=False, axis="x")
        ax.legend(fontsize="small")
    fig.suptitle(f"{mc._d['loop']}: measured over noise seeds against the theory")
    fig.tight_layout()
    return _save(fig, path)
