"""Studies built on `study`: the frame-rate requirement over a grid of operating values
(`require_map`: a trim and a require at every point) and the spread of measured damping and
frequency over noise seeds against the linear theory (`monte_carlo`). docs/studies.md."""

import itertools
import math

import numpy as np

from ._results import Result
from ._study import study

__all__ = ["require_map", "monte_carlo", "RequireMap", "MonteCarlo"]


def _input_error(message):
    from . import InputError

    return InputError(message)


def _grid(op):
    """{name: [values]} of `op` ({name: value or values}), each axis as given."""
    if not isinstance(op, dict) or not op:
        raise _input_error("op: expected {name: [values], ...} of the loop's parameters or states")
    axes = {}
    for name, values in op.items():
        if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
            values = [values]
        values = [v.item() if isinstance(v, np.generic) else v for v in values]
        if not values:
            raise _input_error(f"op[{name}]: no values")
        axes[name] = values
    return axes


_REQUIRE_SETTINGS = ("max_error", "damping_error", "tf_ratio")


def require_map(loop, op, mode=None, mechanisms=None, client=None, **settings):
    """The frame rate a loop with equations needs at every point of a grid of operating
    values: at each point the loop is held there (parameters or states, :meth:`Loop.held`),
    trimmed, linearised, and ``require`` answers for its modes and mechanisms.

    Parameters
    ----------
    loop : Loop, str, os.PathLike or dict
        A loop with equations (a loop file's path or dict, or a Loop).
    op : dict
        {name: values}: the grid is every combination, the first name varying slowest
        (``{"V": [400, 500, 600], "rho": [0.0024, 0.0018]}``).
    mode : int, list of int or "all", optional
        The modes to answer for (default all).
    mechanisms : str or list of str, optional
        Some of "none", "analog", "filtered", "digital" (default all).
    client : dask.distributed.Client or str, optional
        Where the points run (see :func:`study`); None: this machine's cores.
    **settings
        ``max_error``, ``damping_error``, ``tf_ratio``: as for :func:`require`.

    Returns
    -------
    RequireMap
        One row per point x mode x mechanism; a point whose trim (or analysis) fails is one
        row with ``error`` saying why.
    """
    from . import InputError, Loop, _loop_of

    for key in settings:
        if key not in _REQUIRE_SETTINGS:
            raise TypeError(f"require_map() got an unexpected keyword argument {key!r} "
                            f"(settings: {', '.join(_REQUIRE_SETTINGS)})")
    lp = _loop_of(loop, {}) if loop is not None else None
    if not isinstance(lp, Loop) or not lp.has_equations:
        raise _input_error("loop: require_map needs a loop with equations (a loop file's \"equations\"): "
                           "its operating values are their parameters and states")
    axes = _grid(op)
    names = list(axes)
    points = [dict(zip(names, p)) for p in itertools.product(*axes.values())]
    try:
        lp.held(points[0])  # the names and the kinds of value, checked before any work
    except InputError as e:
        raise _input_error(str(e).replace("hold:", "op:", 1)) from None
    cases = [dict(command="require", loop=lp, hold=p, mode=mode, mechanisms=mechanisms, **settings) for p in points]
    results = study(cases, client, errors="keep")
    rows = []
    for p, r in zip(points, results):
        if isinstance(r, Exception):
            message = str(r).split(": ", 1)[1] if str(r).startswith("cases[") else str(r)
            rows.append({**p, "error": message})
            continue
        for row in r._row_dicts():
            rows.append({**p, **row, "error": None})
    doc = {"loop": lp.name, "op": axes, "mode": mode, "mechanisms": mechanisms,
           "settings": dict(settings), "rows": rows}
    return RequireMap(doc)


class RequireMap(Result):
    """The requirement over a grid of operating values (:func:`require_map`).

    Attributes
    ----------
    op : dict
        The grid's axes, {name: [values]}.
    rows : list of Record
        One per point x mode x mechanism: the point's values, ``mode``, ``mechanism``,
        ``max_frame_s``, ``frames_per_s``, ``limited_by``, ``stability_limit_frame_s``, ...,
        and ``error`` (None; for a point whose trim failed, the only other fields are the
        point's values and ``error`` says why).
    failures : list of Record
        The rows of the points that failed.
    """

    __slots__ = ()

    op = property(lambda self: {k: list(v) for k, v in self._d["op"].items()})

    @property
    def rows(self):
        from . import Record

        return [Record(r) for r in self._d["rows"]]

    @property
    def failures(self):
        from . import Record

        return [Record(r) for r in self._d["rows"] if r["error"] is not None]

    def to_pandas(self):
        """The rows as a DataFrame (needs pandas): failed points have NaN figures."""
        import pandas as pd

        return pd.json_normalize(self._d["rows"])

    def requirement(self, mechanism, mode=None):
        """{point tuple: frames per second} for `mechanism`: `mode`'s, or (None) the most any
        mode needs (the loop's requirement); NaN where the point failed."""
        names = list(self._d["op"])
        out = {}
        for r in self._d["rows"]:
            key = tuple(r[n] for n in names)
            if r["error"] is not None:
                out[key] = math.nan
                continue
            if r["mechanism"] != mechanism or (mode is not None and r["mode"] != mode):
                continue
            fps = r.get("frames_per_s")
            fps = math.nan if fps is None else fps
            out[key] = fps if key not in out or math.isnan(out[key]) else max(out[key], fps)
        return out

    def plot(self, path=None, mode=None, x=None, y=None):
        """Draws the requirement (frames per second): over two operating axes a heat map, one
        panel per mechanism; over one, a line per mechanism. Failed points are marked.
        ``mode``: one mode's requirement (default the most any mode needs). Returns the
        matplotlib Figure; ``path`` also writes it (.png, .svg, .pdf). Needs matplotlib."""
        from ._plots import plot_require_map

        return plot_require_map(self, path, mode, x, y)


def monte_carlo(loop=None, seeds=20, client=None, **settings):
    """The spread of a run's measured zeta_hat and freq_ratio over noise seeds, against the
    linear theory: ``run`` once per seed with the same settings (ADC noise, and quantization
    which the noise makes vary), each measured from its own samples.

    Parameters
    ----------
    loop : Loop, str, os.PathLike or dict, optional
        The loop (default the built-in one, described by freq/zeta/... in settings).
    seeds : int or sequence of int
        N: the seeds 1..N; or the seeds themselves.
    client : dask.distributed.Client or str, optional
        Where the runs go (see :func:`study`); None: this machine's cores.
    **settings
        :func:`run`'s keywords (``noise`` is needed: without it every seed gives the same run).

    Returns
    -------
    MonteCarlo
    """
    from . import _loop_of

    if isinstance(seeds, bool) or not (isinstance(seeds, int) or hasattr(seeds, "__iter__")):
        raise _input_error(f"seeds: expected a count or a list of seeds, got {type(seeds).__name__}")
    seeds = list(range(1, seeds + 1)) if isinstance(seeds, int) else [int(s) for s in seeds]
    if len(seeds) < 2:
        raise _input_error("seeds: a spread needs at least 2 seeds")
    if len(set(seeds)) != len(seeds):
        raise _input_error("seeds: a seed is given twice (the same run twice)")
    if "seed" in settings:
        raise _input_error("seed: give seeds=..., not seed")
    described = {k: settings.pop(k) for k in ("freq", "a", "zeta", "table", "x0", "xdot0", "input", "amplitude",
                                               "input_freq") if k in settings}
    lp = _loop_of(loop, described)
    noise = lp.config(**{k: v for k, v in settings.items() if k == "noise"}).get("noise")
    if not noise:
        raise _input_error("noise: monte_carlo needs ADC noise (noise=...): without it every seed gives the same run")
    settings.setdefault("frames", False)
    cases = [dict(command="run", loop=lp, seed=s, **settings) for s in seeds]
    results = study(cases, client, errors="keep")
    rows, theory = [], None
    for s, r in zip(seeds, results):
        if isinstance(r, Exception):
            part = r.result.measured.to_dict() if getattr(r, "result", None) is not None else {}
            rows.append({"seed": s, "zeta_hat": part.get("zeta_hat"), "freq_ratio": part.get("freq_ratio"),
                         "ok": False, "error": str(r).split(": ", 1)[-1]})
            continue
        m = r.measured
        rows.append({"seed": s, "zeta_hat": m.zeta_hat, "freq_ratio": m.freq_ratio, "ok": bool(m.ok), "error": None})
        if theory is None:
            theory = {"zeta_hat": r.theory.zeta_hat, "freq_ratio": r.theory.freq_ratio,
                      "max_abs_root": r.theory.max_abs_root}
    return MonteCarlo({"loop": lp.name, "settings": {k: v for k, v in settings.items()}, "theory": theory,
                       "rows": rows})


class MonteCarlo(Result):
    """Measured zeta_hat and freq_ratio over noise seeds (:func:`monte_carlo`).

    Attributes
    ----------
    seeds : list of int
    zeta_hat, freq_ratio : numpy.ndarray
        Each seed's measured figure (NaN where its run failed).
    theory : Record
        The linear theory's zeta_hat, freq_ratio and max_abs_root (the same for every seed).
    failures : list of Record
        The seeds whose run failed or was not measured (``error`` says why).
    """

    __slots__ = ()

    seeds = property(lambda self: [r["seed"] for r in self._d["rows"]])
    zeta_hat = property(lambda self: self._column("zeta_hat"))
    freq_ratio = property(lambda self: self._column("freq_ratio"))

    @property
    def theory(self):
        from . import Record

        return Record(self._d["theory"]) if self._d["theory"] is not None else None

    @property
    def failures(self):
        from . import Record

        return [Record(r) for r in self._d["rows"] if r["error"] is not None]

    def _column(self, key):
        return np.array([math.nan if r[key] is None or r["error"] else r[key] for r in self._d["rows"]])

    def summary(self):
        """{figure: {mean, std, theory, offset_sigmas}}: the mean's distance from the theory in
        standard errors of the mean."""
        out = {}
        for key in ("zeta_hat", "freq_ratio"):
            v = self._column(key)
            v = v[~np.isnan(v)]
            mean, std = (float(v.mean()), float(v.std(ddof=1))) if len(v) > 1 else (math.nan, math.nan)
            th = self._d["theory"][key] if self._d["theory"] else math.nan
            out[key] = {"n": int(len(v)), "mean": mean, "std": std, "theory": th,
                        "offset_sigmas": (mean - th) / (std / math.sqrt(len(v))) if std > 0 else math.nan}
        return out

    def to_pandas(self):
        """One row per seed (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self._d["rows"])

    def plot(self, path=None, bins=20):
        """Histograms of the measured zeta_hat and freq_ratio with the theory marked (and the
        mean). Returns the matplotlib Figure; ``path`` also writes it. Needs matplotlib."""
        from ._plots import plot_monte_carlo

        return plot_monte_carlo(self, path, bins)
