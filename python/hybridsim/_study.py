"""Studies of many cases: `study` runs a list of theory/run/require/sweep calls on this
machine's cores or on a dask.distributed cluster (one case a task, each loop sent once per
worker), in the cases' order; `require_map` and `monte_carlo` are studies built from a grid
of operating values and from noise seeds. docs/studies.md."""

import difflib
import inspect
import json
import os
import uuid
from concurrent.futures import ThreadPoolExecutor

__all__ = ["study", "COMMANDS"]

COMMANDS = ("theory", "run", "require", "sweep")

# Per-case keywords a study refuses: their effect would be on the worker's machine (files,
# real time), not in the results it returns.
_NOT_IN_A_STUDY = {
    "csv": "a study's results come back as objects: write files from them (Run.frames, to_dict())",
    "json": "a study's results come back as objects: write files from them (to_dict())",
    "clock": "a study runs on the virtual clock (a real-time run needs a machine of its own)",
    "quiet": "a study returns objects, not the text report",
}
# The loop's own keywords: with a loop file or dict they make the Loop (once), not the case.
_INPUT_KEYS = ("input", "amplitude", "input_freq")


def _functions():
    from . import require, run, sweep, theory

    return {"theory": theory, "run": run, "require": require, "sweep": sweep}


def _input_error(message):
    from . import InputError

    return InputError(message)


class _Failure:
    """A case's InputError or RunError, sent back as data (an exception's attributes do not
    survive pickling): the caller raises it, naming the case."""

    __slots__ = ("index", "command", "kind", "message", "result")

    def __init__(self, index, command, kind, message, result):
        self.index, self.command, self.kind, self.message, self.result = index, command, kind, message, result

    def __reduce__(self):
        return _Failure, (self.index, self.command, self.kind, self.message, self.result)

    def exception(self):
        from . import InputError, RunError

        # A TypeError or ValueError of a keyword's value (tf_ratio="x") is bad input too.
        kind = {"InputError": InputError, "RunError": RunError, "TypeError": InputError,
                "ValueError": InputError}.get(self.kind, RuntimeError)
        prefix = "" if self.kind in ("InputError", "RunError") else f"{self.kind}: "
        e = kind(f"cases[{self.index}] ({self.command}): {prefix}{self.message}")
        e.result = self.result
        e.case = self.index
        return e


def _run_case(index, command, loop, kwargs):
    """One case, where it runs (a thread here, or a dask worker)."""
    from . import InputError, RunError

    try:
        return _functions()[command](loop, **kwargs)
    except (InputError, RunError) as e:
        return _Failure(index, command, type(e).__name__, str(e), getattr(e, "result", None))
    except Exception as e:  # any other: still named by its case, wherever it ran
        return _Failure(index, command, type(e).__name__, str(e), None)


def _loop_task(loop):
    # The loop arrives unpickled (rebuilt from its texts, hybridsim/_portable.py) and stays
    # in the worker's memory for every case that needs it.
    return loop


def _check_keywords(i, command, kwargs):
    from . import _IGNORED_BY_THEORY

    fn = _functions()[command]
    params = [n for n, p in inspect.signature(fn).parameters.items()
              if p.kind is not inspect.Parameter.VAR_KEYWORD and n != "loop"]
    for key in kwargs:
        if key in _NOT_IN_A_STUDY:
            raise _input_error(f"cases[{i}] ({command}): {key}: {_NOT_IN_A_STUDY[key]}")
        if key in params:
            continue
        if command == "theory" and key in _IGNORED_BY_THEORY:
            raise _input_error(f"cases[{i}] ({command}): {key}: not used by theory (the prediction is the "
                               f"linear loop's); give it to run")
        near = difflib.get_close_matches(key, params, n=1)
        hint = f" (did you mean '{near[0]}'?)" if near else ""
        raise _input_error(f"cases[{i}] ({command}): unknown keyword '{key}'{hint}")


def _prepare(cases):
    """[(command, Loop or None, kwargs)] for `cases`, checked: each loop read once."""
    from . import InputError, Loop

    if isinstance(cases, dict) or not hasattr(cases, "__iter__"):
        raise _input_error("cases: expected a list of dicts, each with a \"command\"")
    loops = {}
    out = []
    for i, case in enumerate(cases):
        if not isinstance(case, dict):
            raise _input_error(f"cases[{i}]: expected a dict with a \"command\", got {type(case).__name__}")
        command = case.get("command")
        if command is None:
            raise _input_error(f"cases[{i}]: no \"command\" (one of {', '.join(COMMANDS)})")
        if command not in COMMANDS:
            raise _input_error(f"cases[{i}]: command '{command}' is not one of {', '.join(COMMANDS)}")
        kwargs = {k: v for k, v in case.items() if k not in ("command", "loop")}
        _check_keywords(i, command, kwargs)
        loop = case.get("loop")
        if loop is not None and not isinstance(loop, Loop):
            inputs = {k: kwargs.pop(k) for k in _INPUT_KEYS if k in kwargs}
            if isinstance(loop, dict):
                key = ("dict", json.dumps(loop, sort_keys=True, default=str), json.dumps(inputs, default=str))
            elif isinstance(loop, (str, os.PathLike)):
                key = ("file", os.fspath(loop), json.dumps(inputs, default=str))
            else:
                raise _input_error(f"cases[{i}]: loop: expected a Loop, a loop file's path or a dict, "
                                   f"got {type(loop).__name__}")
            if key not in loops:
                try:
                    loops[key] = (Loop.from_dict(loop, **inputs) if isinstance(loop, dict)
                                  else Loop.from_file(loop, **inputs))
                except InputError as e:
                    raise _input_error(f"cases[{i}]: loop: {e}") from None
            loop = loops[key]
        out.append((command, loop, kwargs))
    return out


def _outcome(r, errors):
    if isinstance(r, _Failure):
        e = r.exception()
        if errors == "raise":
            raise e
        return e
    return r


def _on_threads(prepared, errors):
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        futures = [pool.submit(_run_case, i, c, lp, kw) for i, (c, lp, kw) in enumerate(prepared)]
        try:
            # In the cases' order: the first failing case is raised, the ones not begun cancelled.
            return [_outcome(f.result(), errors) for f in futures]
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def _on_cluster(prepared, client, errors):
    tag = uuid.uuid4().hex[:12]
    loop_futures = {}
    for command, loop, kwargs in prepared:
        if loop is not None and id(loop) not in loop_futures:
            loop_futures[id(loop)] = client.submit(_loop_task, loop, key=f"hybridsim-loop-{tag}-{len(loop_futures)}")
    n = len(prepared)
    # One message for all the cases; each carries its settings and its loop's key only.
    futures = client.map(_run_case, range(n), [c for c, _, _ in prepared],
                         [loop_futures[id(lp)] if lp is not None else None for _, lp, _ in prepared],
                         [kw for _, _, kw in prepared], key=[f"hybridsim-case-{tag}-{i}" for i in range(n)])
    results = []
    try:
        # The results gathered in order, a sixteenth of the study at a time: a failing case
        # is raised once its part is in (the rest cancelled), and the client asks the
        # scheduler 16 times, not once a case (which costs a 2-core machine a third of its
        # throughput). dask computes a lost worker's cases again elsewhere; each result is
        # taken once, in its case's place.
        step = max(1, -(-n // 16))
        for k in range(0, n, step):
            results += [_outcome(r, errors) for r in client.gather(futures[k:k + step])]
        return results
    finally:
        client.cancel(futures + list(loop_futures.values()))


def study(cases, client=None, *, errors="raise"):
    """Runs many cases of theory, run, require and sweep, on this machine's cores or on a
    dask.distributed cluster, and returns their results in the cases' order.

    Parameters
    ----------
    cases : list of dict
        Each a ``"command"`` (``"theory"``, ``"run"``, ``"require"`` or ``"sweep"``) and that
        function's keyword arguments; ``"loop"`` a Loop, a loop file's path or a dict (each
        distinct one read once, here). Keywords that would act on the worker's machine
        (``csv``, ``json``, ``clock``) are refused.
    client : dask.distributed.Client or str, optional
        None: threads on this machine's cores (the engine releases the GIL). A Client (of a
        LocalCluster or a scheduler): one task a case, each loop sent once per worker (its
        texts and tables travel with it: the workers need no files). A string is a scheduler
        address (``"tcp://HOST:8786"``), connected to for this study.
    errors : {"raise", "keep"}
        A case's InputError or RunError: raise the first in the cases' order (naming the
        case: ``cases[3] (run): ...``; ``e.case`` is its index, a RunError's ``e.result`` its
        result) and cancel the cases not begun, or keep each in the results in its case's
        place.

    Returns
    -------
    list
        Theory, Run, Requirement or Sweep objects (or, with errors="keep", the exceptions).

    Raises
    ------
    InputError
        A case is not a dict, has no or an unknown command, an unknown or refused keyword,
        or a loop that cannot be read (before any case runs); or a case's own bad input.
    RunError
        A case's run failed or diverged.
    """
    if errors not in ("raise", "keep"):
        raise _input_error(f"errors: '{errors}' is not one of raise, keep")
    prepared = _prepare(cases)
    if not prepared:
        return []
    if client is None:
        return _on_threads(prepared, errors)
    if isinstance(client, str):
        from distributed import Client

        with Client(client) as c:
            return _on_cluster(prepared, c, errors)
    if not hasattr(client, "submit") or not hasattr(client, "gather"):
        raise _input_error(f"client: expected a dask.distributed.Client or a scheduler address, got "
                           f"{type(client).__name__}")
    return _on_cluster(prepared, client, errors)
