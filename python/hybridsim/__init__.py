"""hybridsim from Python: the command line's subcommands as functions.

Each function takes the command's flags as keyword arguments and returns what the command
writes with ``--json``, as Python dicts and lists::

    import hybridsim
    t = hybridsim.theory(aT=0.1, update=True)            # hybridsim theory --aT 0.1 --update
    r = hybridsim.run(frame="1.6ms", update=True)        # hybridsim run --clock virtual ...
    r["measured"]["freq_ratio"], r["theory"]["exact"]["freq_ratio"]
    r["frames"]["x"]                                     # numpy array, one value per frame

Keyword arguments become flags: ``max_error="1%"`` is ``--max-error 1%`` (underscores
become dashes), ``True`` a bare flag (``update=True`` is ``--update``), ``False`` or
``None`` leaves the flag out, a list or tuple is a comma list (``zeta=[0.1, 0.2]`` is
``--zeta 0.1,0.2``), and anything else its text (floats exactly, by ``repr``). The
command runs in this process, through the same code as the ``hybridsim`` executable (its
``--json`` output, written to a temporary file, is what you get back), so the results are
the CLI's to the last bit.

Differences from the command line, all for use from a program:

- ``quiet`` defaults to True (no human-readable text); ``quiet=False`` prints it.
- ``run`` uses the virtual clock unless you pass ``clock="realtime"``, and publishes no
  LCM telemetry unless you ask for it (``lcm_url=...``, or ``no_lcm=False`` for LCM's
  default URL).
- ``run`` adds ``"frames"``: a dict of numpy arrays keyed by the ``--csv`` column names.
- Bad input raises ``ValueError`` with the CLI's message (exit code 2); a run that fails
  (exit code 1: diverged, solver failure, plot not written) raises ``RunError``, a
  ``ValueError`` whose ``result`` holds what the command wrote (or None).
- The CLI's warnings become Python warnings (``HybridsimWarning``).

Details and examples: docs/python.md.
"""

import json
import numbers
import os
import sys
import tempfile
import warnings

from . import _hybridsim
from ._paths import DATA_DIR

__version__ = _hybridsim.__version__
__all__ = ["theory", "run", "require", "sweep", "cli", "flags_to_args", "read_frames", "RunError",
           "HybridsimWarning"]

_ERROR = "hybridsim: error: "
_WARNING = "hybridsim: warning: "


class RunError(ValueError, RuntimeError):
    """The command ran and failed (its exit code 1). ``result``: the JSON it wrote (for
    ``run`` with ``frames``), or None when it wrote none."""

    def __init__(self, message, result=None):
        super().__init__(message)
        self.result = result


class HybridsimWarning(UserWarning):
    """A warning the command printed (``hybridsim: warning: ...``)."""


def _text(key, value):
    if isinstance(value, bool):
        raise ValueError(f"{key}: True/False only as the whole value of a flag, not in a list")
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return float.__repr__(float(value))  # shortest text that reads back as the same float
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return str(value)


def flags_to_args(**flags):
    """The command-line arguments for ``flags`` (the mapping the functions use)."""
    args = []
    for key, value in flags.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            args.append(flag)
        elif value is False or value is None:
            continue
        elif isinstance(value, (list, tuple)):
            args += [flag, ",".join(_text(key, v) for v in value)]
        else:
            args += [flag, _text(key, value)]
    return args


def cli(*args):
    """Runs ``hybridsim ARGS...`` in this process: returns (exit code, stdout, stderr)."""
    sys.stdout.flush()
    sys.stderr.flush()
    return _hybridsim.cli([os.fspath(a) if isinstance(a, os.PathLike) else str(a) for a in args])


def read_frames(path):
    """A ``--csv`` file as a dict of numpy arrays keyed by its column names (``frame`` as
    integers, the others as floats)."""
    import numpy as np

    with open(path, encoding="utf-8") as f:
        header = f.readline().strip()
    if not header:
        raise ValueError(f"{path}: empty CSV (no header line)")
    names = header.split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64)
    if data.size == 0:
        data = np.empty((0, len(names)))
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {data.shape[1]} values a row for {len(names)} columns")
    frames = {name: data[:, k].copy() for k, name in enumerate(names)}
    if "frame" in frames:
        frames["frame"] = frames["frame"].astype(np.int64)
    return frames


def _read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except FileNotFoundError:
        return None
    return json.loads(text) if text.strip() else None


def _report(command, code, out, err, quiet):
    """Hands the command's messages to Python: its text (quiet=False), warnings; returns the
    error message."""
    if not quiet and out:
        sys.stdout.write(out)
    errors, other = [], []
    for line in err.splitlines():
        if line.startswith(_ERROR):
            errors.append(line[len(_ERROR):])
        elif line.startswith(_WARNING):
            warnings.warn(line[len(_WARNING):], HybridsimWarning, stacklevel=4)
        elif line.strip():
            other.append(line)
    if other:  # anything else the command wrote to stderr (nothing is lost)
        sys.stderr.write("\n".join(other) + "\n")
    if errors:
        return "; ".join(errors)
    return f"hybridsim {command} exited with code {code}"


def _call(command, flags, run_frames=False):
    flags = dict(flags)
    for key in ("help", "version"):
        if flags.get(key):
            raise ValueError(f"{key}: not available from Python (see docs/python.md, or run `hybridsim "
                             f"{command} --help`)")
    for key in ("json", "csv"):
        if flags.get(key) == "-":
            raise ValueError(f"{key}: '-' (stdout) is not available from Python: give a file name, or leave "
                             f"it out")
    quiet = flags.pop("quiet", True)
    with tempfile.TemporaryDirectory(prefix="hybridsim-") as tmp:
        json_path = flags.get("json") or os.path.join(tmp, "result.json")
        flags["json"] = json_path
        csv_path = None
        flags_csv_given = bool(flags.get("csv"))
        if run_frames:
            csv_path = flags.get("csv") or os.path.join(tmp, "frames.csv")
            flags["csv"] = csv_path
        args = [command] + flags_to_args(**flags) + (["--quiet"] if quiet else [])
        env_set = None
        # In-process, the executable's own look-up (beside bin/) does not apply: the
        # plotting script is the one installed with this module.
        plotters = {"sweep": ("plot-sweep", "HYBRIDSIM_PLOT_SWEEP"), "run": ("plot-run", "HYBRIDSIM_PLOT_RUN")}
        if command in plotters and flags.get("plot") and plotters[command][1] not in os.environ:
            tool = os.path.join(DATA_DIR, plotters[command][0])
            if os.path.exists(tool):
                env_set = plotters[command][1]
                os.environ[env_set] = tool
        try:
            code, out, err = cli(*args)
        finally:
            if env_set:
                del os.environ[env_set]
        message = _report(command, code, out, err, quiet)
        if code == 2:
            raise ValueError(message)
        result = _read_json(json_path)
        if result is not None and run_frames and os.path.exists(csv_path):
            result["frames"] = read_frames(csv_path)
        # The CSV behind `frames` is this module's, not the caller's: the result says what
        # the command says without one (its rows are len(frames[...])).
        if result is not None and run_frames and not flags_csv_given and "outputs" in result:
            result["outputs"]["csv"] = None
        if code != 0:
            raise RunError(message, result)
        if result is None:
            raise RunError(f"hybridsim {command} wrote no JSON", None)
        return result


def theory(**flags):
    """``hybridsim theory --json``: the Z-transform prediction (no run)."""
    return _call("theory", flags)


def run(**flags):
    """``hybridsim run --json`` (virtual clock, no LCM unless asked), plus ``"frames"``: a
    dict of numpy arrays keyed by the CSV column names."""
    flags = dict(flags)
    flags.setdefault("clock", "virtual")
    if flags["clock"] != "virtual" and "no_lcm" not in flags and "lcm_url" not in flags:
        flags["no_lcm"] = True
    return _call("run", flags, run_frames=True)


def require(**flags):
    """``hybridsim require --json``: the largest frame that meets an error bound."""
    return _call("require", flags)


def sweep(**flags):
    """``hybridsim sweep --json``: errors over zeta x aT (or a loop file's modes over frames)."""
    return _call("sweep", flags)
