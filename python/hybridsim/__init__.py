"""hybridsim from Python: hybrid-loop theory, runs and frame-rate requirements over the
library's own types (pybind11), with numpy in and out.

::

    import hybridsim
    t = hybridsim.theory(aT=0.1, update=True)          # the Z-transform prediction
    t.freq_ratio, t.zeta_hat, t.stable, t.roots        # attributes (roots: complex numpy array)
    r = hybridsim.run(frame="1.6ms", update=True)      # a run on the virtual clock
    r.measured.zeta_hat, r.theory.zeta_hat, r.frames["x"]
    loop = hybridsim.Loop.from_file("docs/examples/two-modes.json")
    hybridsim.require(loop, max_error="1%").to_pandas()
    hybridsim.study(cases, client)                     # many cases, on the cores or a dask cluster
    hybridsim.require_map("f16.json", op={"V": [400, 600]}).plot("map.png")

Every result keeps the document the command line writes with ``--json`` (``to_dict()``,
and mapping access: ``r["measured"]["zeta_hat"]``). Durations are float seconds or strings
with a unit (``"1.6ms"``). Bad input raises :class:`InputError` (a ``ValueError``) with the
command line's one-line message; a run that fails or diverges raises :class:`RunError`
carrying the partial result. The engine runs without the GIL, so threads run in parallel.
Details: docs/python.md.
"""

import json as _json
import os as _os
import warnings as _warnings

try:
    import numpy as _np
except ImportError as _e:  # checked at import, not after a run has finished
    raise ImportError("hybridsim needs numpy (Debian: apt install python3-numpy; in a venv made with "
                      "--system-site-packages Debian's numpy is seen)") from _e

from . import _hybridsim
from ._paths import DATA_DIR  # noqa: F401  (where the plotting tools are: build tree, prefix or wheel)
from ._results import Record, Result

__version__ = _hybridsim.__version__
__all__ = ["Loop", "theory", "run", "require", "sweep", "read_log", "analyze", "cli", "read_frames", "study",
           "require_map", "monte_carlo", "RequireMap", "MonteCarlo",
           "Theory", "Run", "Measured", "Requirement", "Sweep", "Log", "Analysis", "Record", "Result",
           "InputError", "RunError", "HybridsimWarning"]

InputError = _hybridsim.InputError
InputError.__module__ = "hybridsim"
InputError.__doc__ = "Bad input (the command line's exit code 2): a ValueError with its one-line message."


RunError = _hybridsim.RunError
RunError.__module__ = "hybridsim"
RunError.__doc__ = ("The run failed or diverged (the command line's exit code 1), or the theory could not be "
                    "computed for the loop's values: a ValueError and a RuntimeError. ``result``: what the run "
                    "produced (a Run, with its frames up to the failure), or None.")
RunError.result = None


def _run_error(message, result):
    e = RunError(message)
    e.result = result
    return e


class HybridsimWarning(UserWarning):
    """A warning about a result (e.g. an ambiguous measured mode)."""


# ---------------------------------------------------------------- the loop

_BUILTIN_KEYS = ("freq", "a", "zeta", "table", "x0", "xdot0")
_INPUT_KEYS = ("input", "amplitude", "input_freq")


class Loop:
    """A hybrid loop: the built-in one (the paper's x'' + 2 zeta a x' + a^2 x = f, its F
    tabulated) or a loop file (docs/loop-file.md), with the timing, updating, converter and
    solver settings the file gives (the functions' keyword arguments override them).

    Make one with :meth:`builtin`, :meth:`from_file` or :meth:`from_dict`; every function
    also takes a path or a dict where it takes a Loop.
    """

    __slots__ = ("_loop", "_source")

    def __init__(self, _loop, _source=None):
        self._loop = _loop
        # How to make it again elsewhere (a dask worker): see _portable.py.
        self._source = _source

    def __reduce__(self):
        from ._portable import payload, rebuild

        return rebuild, (payload(self),)

    @classmethod
    def builtin(cls, freq=None, a=None, zeta=0.2, table=None, *, x0=None, xdot0=None, input=None,
                amplitude=None, input_freq=None):
        """The paper's loop.

        Parameters
        ----------
        freq : float or str, optional
            Natural frequency in Hz, or a string with a unit ("1Hz", "6.28rad/s"). Default 1 Hz.
        a : float or str, optional
            The same in rad/s (instead of freq).
        zeta : float
            Damping ratio (default 0.2).
        table : str or os.PathLike, optional
            A function table F(x, xdot) file (CSV or JSON, docs/tables.md) instead of the exact one.
        x0, xdot0 : float, optional
            Initial values (x0 default 1 with input "initial", else 0; xdot0 default 0).
        input : {"initial", "step", "impulse", "sine"}, optional
            The forcing f(t) (default "initial": none, the response to x0).
        amplitude : float, optional
            Step height, impulse area or sine amplitude (default 1).
        input_freq : float or str, optional
            Sine frequency in Hz, or with a unit.
        """
        args = dict(freq=freq, a=a, zeta=zeta, table=table, x0=x0, xdot0=xdot0, input=input, amplitude=amplitude,
                    input_freq=input_freq)
        return cls(_hybridsim._Loop.builtin(freq, a, zeta, table, x0, xdot0, input, amplitude, input_freq),
                   ("builtin", args))

    @classmethod
    def from_file(cls, path, *, input=None, amplitude=None, input_freq=None):
        """A loop file (JSON, docs/loop-file.md); its tables are found relative to it.

        Parameters
        ----------
        path : str or os.PathLike
        input, amplitude, input_freq : optional
            The forcing, as for :meth:`builtin`.
        """
        return cls(_hybridsim._Loop.from_file(path, input, amplitude, input_freq),
                   ("file", _os.fspath(path), dict(input=input, amplitude=amplitude, input_freq=input_freq)))

    @classmethod
    def from_dict(cls, d, *, base_dir=None, input=None, amplitude=None, input_freq=None):
        """A loop from the loop-file schema as a dict (docs/loop-file.md). Matrices and
        tables may be numpy arrays; table files named in it are found in ``base_dir``
        (default the current directory).

        Parameters
        ----------
        d : dict
        base_dir : str or os.PathLike, optional
        input, amplitude, input_freq : optional
            The forcing, as for :meth:`builtin`.
        """
        if not isinstance(d, dict):
            raise InputError(f"Loop.from_dict: expected a dict, got {type(d).__name__}")
        text = _json.dumps(d, default=_jsonable, allow_nan=True)
        base = _os.fspath(base_dir) if base_dir is not None else _os.getcwd()
        return cls(_hybridsim._Loop.from_text(text, "Loop.from_dict", base, input, amplitude, input_freq),
                   ("text", text, "Loop.from_dict", base,
                    dict(input=input, amplitude=amplitude, input_freq=input_freq)))

    def held(self, values=None, **named):
        """This loop with some parameters or states of its equations held at values, for a
        trim there: a parameter takes its value, a state starts at its value, and the trim
        solves for neither (they leave its ``free`` unknowns). ``loop.held(V=600)`` is the
        F-16 trimmed at 600 ft/s. Values are numbers, or strings with an angle unit ("2deg").

        Parameters
        ----------
        values : dict, optional
            {name: value}; or give them as keywords.

        Returns
        -------
        Loop
        """
        if values is not None and not isinstance(values, dict):
            raise InputError(f"hold: expected a dict of name: value, got {type(values).__name__}")
        values = {**(values or {}), **named}
        if not values:
            raise InputError("hold: expected {name: value, ...} of the loop's parameters or states")
        return Loop(self._loop.held_at(values, "hold"), ("held", self, dict(values)))

    name = property(lambda self: self._loop.name, doc="The loop's name.")
    states = property(lambda self: list(self._loop.states), doc="The analog patch's state names.")
    channels = property(lambda self: list(self._loop.channels), doc="The ADC channels' names.")
    functions = property(lambda self: list(self._loop.functions), doc="The function tables' names.")
    has_equations = property(lambda self: self._loop.has_equations,
                             doc="The analog side is written as equations (nonlinear; trimmed and linearised).")
    parameters = property(lambda self: dict(self._loop.parameters),
                          doc="The equations' parameters, {name: value} (empty for a linear loop).")
    a = property(lambda self: self._loop.a, doc="The built-in loop's natural frequency, rad/s (NaN for a file).")
    zeta = property(lambda self: self._loop.zeta, doc="The built-in loop's damping ratio (NaN for a file).")

    def config(self, **settings):
        """The loop's ``config`` document (what ``--json`` reports of it) with ``settings``."""
        return self._loop.config(_settings(settings))

    def digest(self, **settings):
        """The loop digest both sides of a split loop compare (docs/hil.md)."""
        return self._loop.digest(_settings(settings))

    def __repr__(self):
        return f"Loop({self.name!r}, {self._loop.origin})"


def _jsonable(x):
    if isinstance(x, _np.ndarray):
        return x.tolist()
    if isinstance(x, _np.generic):
        return x.item()
    if isinstance(x, _os.PathLike):
        return _os.fspath(x)
    raise TypeError(f"{type(x).__name__} is not a number, list or string")


_DEFAULT = []


def _default_loop():
    """The built-in loop with its defaults, made once (a Loop is not changed by its use)."""
    if not _DEFAULT:
        _DEFAULT.append(Loop.builtin())
    return _DEFAULT[0]


def _loop_of(loop, described):
    """`loop` (None, a Loop, a path or a dict) with the built-in loop's keywords `described`."""
    given = {k: v for k, v in described.items() if v is not None}
    inputs = {k: given.pop(k) for k in _INPUT_KEYS if k in given}
    if loop is None:
        if not given and not inputs:
            return _default_loop()
        return Loop.builtin(**given, **inputs)
    if given:
        name = next(iter(given))
        raise InputError(f"{name}: not with a loop file: the file describes its loop "
                         f"(its natural frequencies, tables and initial values)")
    if isinstance(loop, Loop):
        if inputs:
            raise InputError(f"{next(iter(inputs))}: give the forcing when the Loop is made")
        return loop
    if isinstance(loop, dict):
        return Loop.from_dict(loop, **inputs)
    if isinstance(loop, (str, _os.PathLike)):
        return Loop.from_file(loop, **inputs)
    raise InputError(f"loop: expected a Loop, a loop file's path or a dict, got {type(loop).__name__}")


def _held(lp, hold):
    return lp if hold is None else lp.held(hold)


_IGNORED_BY_THEORY = ("adc_bits", "dac_bits", "adc_range", "dac_range", "noise", "seed", "duration", "integrator",
                      "solver", "rtol", "atol", "input", "amplitude", "input_freq", "x0", "xdot0")

def _settings(s):
    return {k: v for k, v in s.items() if v is not None}


def _refuse_outputs(json_path):
    if json_path == "-":
        raise InputError("json: '-' (stdout) is not available from Python: give a file name, or leave it out")


def _write_json(path, doc):
    if path is None:
        return
    with open(path, "w", encoding="utf-8") as f:
        _json.dump(doc, f, indent=2)
        f.write("\n")


# ---------------------------------------------------------------- results


class Theory(Result):
    """The Z-transform prediction for a loop (``theory --json``).

    Attributes
    ----------
    freq_ratio, zeta_hat : float
        The principal root in the paper's convention: omega^/(a sqrt(1-zeta^2)) and
        -sigma^/a (None when the pair has split into real roots: freq_ratio).
    a_hat_ratio, zeta_std : float
        The standard convention: |s^|/a and -sigma^/|s^|.
    max_abs_root : float
        The stability margin max|z|.
    stable : bool
        max|z| < 1 outside the marginal band.
    stability : str
        "stable", "marginal" or "unstable".
    roots : numpy.ndarray of complex
        Every nonzero root z of the loop's characteristic equation, by decreasing |z|.
    ideal_roots : numpy.ndarray of complex
        The continuous loop's roots s (T -> 0).
    modes : list of Record
        The continuous loop's modes, slowest first (number, name, kind "pair"/"real"/"neutral",
        s complex rad/s, a = |s|, freq_hz, zeta): the numbers run(mode=...) and require(mode=...)
        take.
    hybrid_modes : list of Record or None
        A loop with equations: each continuous mode beside its hybrid root, followed by
        continuation in T from T -> 0 (no hybrid figures where it has decayed below |z| = 1e-4)
        (``theory --json``'s "modes").
    operating_point : Record or None
        A loop with equations: the point it was linearised at.
    """

    __slots__ = ("_roots", "_ideal", "_modes")

    def __init__(self, doc, roots=None, ideal=None, modes=None):
        super().__init__(doc)
        object.__setattr__(self, "_roots", roots)
        object.__setattr__(self, "_ideal", ideal)
        object.__setattr__(self, "_modes", modes)

    @property
    def _exact(self):
        return self._d["theory"]["exact"]

    freq_ratio = property(lambda self: self._exact["freq_ratio"])
    zeta_hat = property(lambda self: self._exact["zeta_hat"])
    a_hat_ratio = property(lambda self: self._exact.get("a_hat_ratio"))
    zeta_std = property(lambda self: self._exact.get("zeta_std"))
    max_abs_root = property(lambda self: self._exact["max_abs_root"])
    stability = property(lambda self: self._exact["stability"])
    stable = property(lambda self: self._exact["stability"] == "stable")
    roots = property(lambda self: self._roots if self._roots is not None else _roots_of(self._exact))
    ideal_roots = property(lambda self: self._ideal)
    modes = property(lambda self: [Record(m) for m in self._modes] if self._modes is not None else None)
    hybrid_modes = property(lambda self: [Record(m) for m in self._d["modes"]] if "modes" in self._d else None)
    operating_point = property(lambda self: Record(self._d["operating_point"]) if "operating_point" in self._d
                               else None)


def _roots_of(exact):
    return _np.array([complex(r["re"], r["im"]) for r in exact.get("roots", [])], dtype=complex)


class Measured(Record):
    """The figures fitted to a run's own samples (``measured`` of ``run --json``):
    freq_ratio, zeta_hat, a_hat_ratio, zeta_std, sigma, omega, ok, oscillatory, divergent,
    ambiguous, fit_resolution, ..."""

    __slots__ = ()


class Run(Result):
    """A run and its verdict (``run --json``), with its frames.

    Attributes
    ----------
    frames : dict of numpy.ndarray
        One array per ``run --csv`` column (``frame`` int64, the others float64), from memory.
    measured : Record
        The figures fitted to the run's own samples (freq_ratio, zeta_hat, ... , ok, divergent).
    theory : Theory
        The prediction the run is judged against (its mode's, with ``mode=``).
    timing : Record or None
        A real-time run's timing report.
    ok : bool
        The run completed and did not diverge.
    """

    __slots__ = ("_frames",)

    def __init__(self, doc, frames):
        super().__init__(doc)
        object.__setattr__(self, "_frames", frames)

    frames = property(lambda self: self._frames)
    measured = property(lambda self: Measured(self._d["measured"]))
    theory = property(lambda self: Theory({"config": self._d["config"], "theory": self._d["theory"]}))
    timing = property(lambda self: Record(self._d["timing"]) if self._d.get("timing") else None)
    ok = property(lambda self: bool(self._d["run"]["completed"]) and not self._d["measured"]["divergent"])

    def __getitem__(self, key):
        # Scripts written for the dict results read r["frames"].
        if key == "frames":
            return self._frames
        return self._d[key]

    def to_pandas(self):
        """The frames as a pandas DataFrame (needs pandas)."""
        import pandas as pd

        return pd.DataFrame(self._frames)


class _Table(Result):
    """A result with rows (``rows``: list of Records; ``to_pandas()``)."""

    __slots__ = ()

    def _row_dicts(self):
        raise NotImplementedError

    @property
    def rows(self):
        return [Record(r) for r in self._row_dicts()]

    def to_pandas(self):
        """The rows as a pandas DataFrame (needs pandas: Debian python3-pandas)."""
        import pandas as pd

        return pd.json_normalize(self._row_dicts())


class Requirement(_Table):
    """The frame rate each mechanism (and, for a loop file, each mode) needs (``require
    --json``). ``rows``: one per mechanism (and mode): max_frame_s, frames_per_s (loop files),
    limited_by, stability_limit_frame_s, ..."""

    __slots__ = ()

    def _row_dicts(self):
        d = self._d
        if "modes" in d:  # a loop file: mode x mechanism
            out = []
            for m in d["modes"]:
                for mech in m["mechanisms"]:
                    row = {"mode": m["number"], "mode_name": m["name"]}
                    row.update({("mechanism" if k == "name" else k): v for k, v in mech.items()})
                    out.append(row)
            return out
        return [{("mechanism" if k == "name" else k): v for k, v in m.items()} for m in d["mechanisms"]]


class Sweep(_Table):
    """Errors over a grid (``sweep --json``): ``rows``, one per point."""

    __slots__ = ()

    def _row_dicts(self):
        return list(self._d["points"])


# ---------------------------------------------------------------- the functions


def theory(loop=None, *, frame=None, aT=None, update=None, derivative=None, tf=None, horizon=None,
           dac_delay=None, sample_hold=None, conversion_time=None, op=None, hold=None, freq=None, a=None,
           zeta=None, table=None, no_sample_hold=None, json=None, quiet=True, **not_used):
    """The Z-transform prediction for a loop (``hybridsim theory``): no run.

    Parameters
    ----------
    loop : Loop, str, os.PathLike or dict, optional
        The loop (default the built-in one, described by freq/a/zeta/table/x0/xdot0).
    frame : float or str, optional
        Frame time T: seconds, or with a unit ("1.6ms"). Default 1.6 ms (or the loop file's).
    aT : float, optional
        The frame as the dimensionless aT (built-in loop; instead of frame).
    update : bool, optional
        Rate updating: the ADC is fed v + h v'.
    derivative : {"analog", "filtered", "digital"}, optional
        Source of v' (needs update=True).
    tf : float or str, optional
        Differentiator lag T_f of derivative="filtered".
    horizon : float or str, optional
        The updating horizon h (default T/2 + DAC delay, + T_f when filtered).
    dac_delay : float or str, optional
        Sample-to-DAC delay D, 0 < D <= T (default T).
    sample_hold : bool, optional
        False: no sample-hold, channel k is sampled at nT + k conversion_time.
    conversion_time : float or str, optional
        ADC conversion time per channel.
    op : dict or str, optional
        Operating point: {"alpha": 0.03} or "alpha=2deg,q=0" (states/parameters of a loop with
        equations; channel values of a linear loop's tables).
    hold : dict, optional
        Parameters or states of a loop with equations held at these values for its trim
        ({"V": 600}: see :meth:`Loop.held`); the trim then solves for the rest.
    freq, a, zeta, table : optional
        The built-in loop (see :meth:`Loop.builtin`) when ``loop`` is None.
    no_sample_hold : bool, optional
        The command line's name for sample_hold=False.
    json : str or os.PathLike, optional
        Also write the document to this file.
    quiet : bool
        Must be True: the text report is the command line's (``hybridsim theory``).
    **not_used
        :func:`run`'s converter, forcing and integrator settings (duration, adc_bits, noise,
        integrator, x0, input, ...) are refused with the reason: the prediction is the linear
        loop's.

    Returns
    -------
    Theory

    Raises
    ------
    InputError
        Bad input, with the command line's message.
    RunError
        The loop's values defeat the theory (e.g. a table entry of 1e308).
    """
    _refuse_outputs(json)
    _quiet(quiet)
    for key in not_used:
        if key in _IGNORED_BY_THEORY:
            raise InputError(f"{key}: not used by theory (the prediction is the linear loop's, without "
                             f"quantization, noise, forcing or integrator); give it to run")
        raise TypeError(f"theory() got an unexpected keyword argument {key!r}")
    lp = _held(_loop_of(loop, dict(freq=freq, a=a, zeta=zeta, table=table)), hold)
    s = _settings(dict(frame=frame, aT=aT, dac_delay=dac_delay, update=update, derivative=derivative, tf=tf,
                       horizon=horizon, sample_hold=_sample_hold(sample_hold, no_sample_hold),
                       conversion_time=conversion_time))
    doc, roots, ideal, modes = _hybridsim._theory(lp._loop, s, op)
    _write_json(json, doc)
    return Theory(doc, roots, ideal, modes)


def run(loop=None, *, frame=None, aT=None, duration=None, update=None, derivative=None, tf=None, horizon=None,
        dac_delay=None, sample_hold=None, conversion_time=None, adc_bits=None, adc_range=None, noise=None,
        seed=None, dac_bits=None, dac_range=None, integrator=None, solver=None, rtol=None, atol=None, mode=None,
        channel=None, op=None, hold=None, clock="virtual", frames=True, csv=None, json=None, rt_priority=None, cpu=None,
        analog_cpu=None, lock_memory=None, startup_grace=None, overrun=None, freq=None, a=None, zeta=None,
        table=None, x0=None, xdot0=None, input=None, amplitude=None, input_freq=None, no_sample_hold=None,
        measure_channel=None, quiet=True, plot=None, lcm_url=None, no_lcm=None):
    """Runs a loop and judges it against its theory (``hybridsim run``).

    A loop with equations runs from its operating point (its file's trim, or a trim solve,
    or ``op``) and is compared with the theory of its linearisation there.

    Parameters
    ----------
    loop : Loop, str, os.PathLike or dict, optional
        The loop (default the built-in one).
    frame, aT, update, derivative, tf, horizon, dac_delay, sample_hold, conversion_time : optional
        As for :func:`theory`.
    duration : float or str, optional
        Simulated time (default 10 s, or the loop file's).
    adc_bits, dac_bits : int, optional
        Converter resolution (0: no quantization).
    adc_range, dac_range : float, optional
        Full scales (ADC codes cover [-R, R)).
    noise : float, optional
        RMS of Gaussian noise at the ADC input.
    seed : int, optional
        Noise seed, 0 to 2^64 - 1.
    integrator : {"cvode", "exact"}, optional
        The analog integration (exact: matrix exponential, linear patches only).
    solver : {"adams", "bdf"}, optional
        CVODE's method.
    rtol, atol : float, optional
        CVODE's tolerances.
    mode : int, optional
        The mode of the continuous loop to measure and compare (theory lists them); default
        the dominant one.
    channel : str or int, optional
        The channel whose samples are fitted: its name or index (default 0).
    op : dict or str, optional
        The operating point (as for :func:`theory`).
    hold : dict, optional
        Parameters or states of a loop with equations held at these values for its trim
        ({"V": 600}: see :meth:`Loop.held`); the trim then solves for the rest.
    clock : {"virtual", "realtime"}
        virtual: frames as fast as they compute (deterministic); realtime: at the wall clock.
    frames : bool
        Keep every frame in memory (Run.frames). False for long runs.
    csv : str or os.PathLike, optional
        Also write the frames to this CSV file (the command line's ``--csv``).
    json : str or os.PathLike, optional
        Also write the document to this file.
    rt_priority, cpu, analog_cpu, lock_memory, startup_grace, overrun : optional
        Real-time settings (clock="realtime"), as the command line's flags.
    freq, a, zeta, table, x0, xdot0, input, amplitude, input_freq : optional
        The built-in loop (see :meth:`Loop.builtin`) when ``loop`` is None.
    no_sample_hold, measure_channel : optional
        The command line's names for sample_hold=False and channel.
    plot, lcm_url, no_lcm : optional
        Not offered from Python (refused with the reason): draw from ``Run.frames`` with
        matplotlib; publish LCM telemetry with the command line (``hybridsim run --lcm-url``).
        A run from Python publishes nothing (no_lcm=True is accepted).

    Returns
    -------
    Run

    Raises
    ------
    InputError
        Bad input, with the command line's message.
    RunError
        The run failed (solver failure) or diverged; ``e.result`` is the :class:`Run`.
    """
    _refuse_outputs(json)
    _quiet(quiet)
    if plot is not None:
        raise InputError("plot: not offered from Python: draw Run.frames with matplotlib (docs/python.md), or use "
                         "hybridsim.cli(\"run\", ..., \"--plot\", FILE)")
    if lcm_url is not None or no_lcm is False:
        raise InputError("lcm_url: a run from Python publishes no LCM telemetry; publish with the command line "
                         "(hybridsim run --lcm-url URL)")
    if csv == "-":
        raise InputError("csv: '-' (stdout) is not available from Python: give a file name, or leave it out")
    if measure_channel is not None:
        if channel is not None:
            raise InputError("measure_channel: give channel or measure_channel, not both")
        channel = measure_channel
    lp = _loop_of(loop, dict(freq=freq, a=a, zeta=zeta, table=table, x0=x0, xdot0=xdot0, input=input,
                             amplitude=amplitude, input_freq=input_freq))
    lp = _held(lp, hold)
    s = _settings(dict(frame=frame, aT=aT, duration=duration, dac_delay=dac_delay, update=update,
                       derivative=derivative, tf=tf, horizon=horizon, sample_hold=_sample_hold(sample_hold,
                                                                                             no_sample_hold),
                       conversion_time=conversion_time, adc_bits=adc_bits, adc_range=adc_range, noise=noise,
                       seed=seed, dac_bits=dac_bits, dac_range=dac_range, integrator=integrator, solver=solver,
                       rtol=rtol, atol=atol))
    rt = {k: v for k, v in dict(rt_priority=rt_priority, cpu=cpu, analog_cpu=analog_cpu, lock_memory=lock_memory,
                                startup_grace=startup_grace, overrun=overrun).items() if v is not None}
    doc, cols, error = _hybridsim._run(lp._loop, s, op, mode, channel, clock, rt, bool(frames),
                                       _os.fspath(csv) if csv is not None else "")
    result = Run(doc, cols if frames else None)
    _write_json(json, doc)
    m = doc.get("measured") or {}
    if m.get("ambiguous"):
        _warnings.warn(f"measured: {m.get('message')}", HybridsimWarning, stacklevel=2)
    if error:
        raise _run_error(error, result)
    return result


def _sample_hold(sample_hold, no_sample_hold):
    if no_sample_hold is None:
        return sample_hold
    if sample_hold is not None:
        raise InputError("no_sample_hold: give sample_hold or no_sample_hold, not both")
    return not no_sample_hold


def _quiet(quiet):
    if not quiet:
        raise InputError("quiet: the text report is the command line's (hybridsim.cli(\"theory\", ...)); "
                         "from Python the results are objects")


def require(loop=None, *, max_error="1%", damping_error="relative", mechanisms=None, tf_ratio=0.5, mode=None,
            op=None, hold=None, freq=None, a=None, zeta=None, json=None, quiet=True):
    """The largest frame per updating mechanism that keeps the frequency and damping errors
    within a bound, and the stability limit (``hybridsim require``).

    Parameters
    ----------
    loop : Loop, str, os.PathLike or dict, optional
        A loop file: the answer for each mode of its continuous loop (at its operating point).
        Default the built-in loop (freq/a, zeta).
    max_error : str or float
        The bound on both errors: "1%" or 0.01.
    damping_error : {"relative", "absolute"}
        |zeta_hat - zeta| / zeta, or |zeta_hat - zeta|.
    mechanisms : str or list of str, optional
        Some of "none", "analog", "filtered", "digital" (default all).
    tf_ratio : float
        The filtered differentiator's lag as T_f / T.
    mode : int, list of int or "all", optional
        Loop files: the modes to answer for (default all).
    op : dict or str, optional
        Loop files with equations: the operating point (default the file's trim).
    hold : dict, optional
        Parameters or states of a loop with equations held at these values for its trim
        ({"V": 600}: see :meth:`Loop.held`); the trim then solves for the rest.
    freq, a, zeta : optional
        The built-in loop.
    json : str or os.PathLike, optional
        Also write the document to this file.

    Returns
    -------
    Requirement

    Raises
    ------
    InputError
    """
    _refuse_outputs(json)
    _quiet(quiet)
    lp = _held(_loop_of(loop, dict(freq=freq, a=a, zeta=zeta)), hold)
    doc = _hybridsim._require(lp._loop, max_error, damping_error, mechanisms, float(tf_ratio), op,
                              None if mode == "all" else mode)
    _write_json(json, doc)
    return Requirement(doc)


def sweep(loop=None, *, zeta=None, aT=None, frame=None, mechanisms=None, tf_ratio=0.5, mode=None, op=None, hold=None,
          measure=True, integrator="exact", threads=0, freq=None, a=None, no_measure=None, json=None, quiet=True):
    """Errors over a grid (``hybridsim sweep``): the built-in loop over zeta x aT, or a loop
    file's modes over frame times.

    Parameters
    ----------
    loop : Loop, str, os.PathLike or dict, optional
        A loop file (sweeps ``frame``), or the built-in loop (sweeps ``zeta`` x ``aT``).
    zeta, aT : float, sequence, numpy array or str, optional
        The built-in loop's grid: values, or "lo:hi:step", "lo:hi:xF" (default zeta
        0.05:0.95:0.05, aT 0.1).
    frame : float, str, sequence or numpy array
        A loop file's frame times: seconds, strings with units, or "1ms:20ms:x2".
    mechanisms : str or list of str, optional
        Some of "none", "analog", "filtered", "digital" (default all).
    tf_ratio : float
        The filtered differentiator's lag as T_f / T.
    mode : int, list of int or "all", optional
        Loop files: the modes (default all).
    op : dict or str, optional
        Loop files with equations: the operating point.
    hold : dict, optional
        Parameters or states of a loop with equations held at these values for its trim
        ({"V": 600}: see :meth:`Loop.held`); the trim then solves for the rest.
    measure : bool
        The built-in loop: also run the emulator at every point and measure it.
    integrator : {"exact", "cvode"}
        The runs' integrator.
    threads : int
        Worker threads (0: one per core).
    freq, a : optional
        The built-in loop's natural frequency (the errors do not depend on it).
    no_measure : bool, optional
        The command line's name for measure=False.
    json : str or os.PathLike, optional
        Also write the document to this file.

    Returns
    -------
    Sweep

    Raises
    ------
    InputError
    """
    _refuse_outputs(json)
    _quiet(quiet)
    if no_measure is not None:
        measure = not no_measure
    if loop is None:
        lp = Loop.builtin(freq=freq, a=a, zeta=0.2)
        if zeta is None:
            zeta = "0.05:0.95:0.05"
    else:
        lp = _loop_of(loop, dict(freq=freq, a=a))
    lp = _held(lp, hold)
    doc = _hybridsim._sweep(lp._loop, zeta, aT, frame, mechanisms, float(tf_ratio), op,
                            None if mode == "all" else mode, bool(measure), integrator, int(threads))
    _write_json(json, doc)
    return Sweep(doc)


def cli(*args):
    """Runs ``hybridsim ARGS...`` in this process: returns (exit code, stdout, stderr)."""
    import sys

    sys.stdout.flush()
    sys.stderr.flush()
    return _hybridsim.cli([_os.fspath(a) if isinstance(a, _os.PathLike) else str(a) for a in args])


def read_frames(path):
    """A ``--csv`` file as a dict of numpy arrays keyed by its column names (``frame`` as
    integers, the others as floats)."""
    with open(path, encoding="utf-8") as f:
        header = f.readline().strip()
    if not header:
        raise InputError(f"{path}: empty CSV (no header line)")
    names = header.split(",")
    data = _np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=_np.float64)
    if data.size == 0:
        data = _np.empty((0, len(names)))
    if data.shape[1] != len(names):
        raise InputError(f"{path}: {data.shape[1]} values a row for {len(names)} columns")
    frames = {name: data[:, k].copy() for k, name in enumerate(names)}
    if "frame" in frames:
        frames["frame"] = frames["frame"].astype(_np.int64)
    return frames


from ._log import Analysis, Log, analyze, read_log  # noqa: E402  (the LCM log reader)
from ._study import study  # noqa: E402  (many cases, on threads or a dask cluster)
from ._maps import MonteCarlo, RequireMap, monte_carlo, require_map  # noqa: E402
