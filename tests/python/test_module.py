"""The Python module against the command line: the same settings give the same --json
document (the library's pipeline behind both), run's frames are the --csv file's columns,
errors are the CLI's messages (the flag named by its keyword), the results are objects
with attributes, numpy goes in and out, and the engine runs without the GIL.

ctest runs this with PYTHONPATH at the build tree's package and HYBRIDSIM_CLI the
executable (tests/CMakeLists.txt)."""
import csv
import io
import json
import math
import os
import pathlib
import subprocess
import warnings

import numpy as np
import pytest

import hybridsim

CLI = os.environ.get("HYBRIDSIM_CLI", "hybridsim")
SOURCE = pathlib.Path(os.environ.get("HYBRIDSIM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
EXAMPLES = SOURCE / "docs" / "examples"

# Wall-clock figures differ between any two runs.
WALL_CLOCK = {("run", "wall_s"), ("run", "frames_per_s")}


def cli_json(*args):
    """The executable's --json document, exit code and stderr."""
    p = subprocess.run([CLI, *args, "--json", "-", "--quiet"], capture_output=True, text=True)
    return (json.loads(p.stdout) if p.stdout.strip() else None), p.returncode, p.stderr


def without_wall_clock(d):
    d = json.loads(json.dumps(d))  # a deep copy (and no numpy arrays in it)
    for section, key in WALL_CLOCK:
        d.get(section, {}).pop(key, None)
    return d


def cli_error(*args):
    p = subprocess.run([CLI, *args], capture_output=True, text=True)
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("hybridsim: error: ")]
    return p.returncode, "; ".join(ln[len("hybridsim: error: "):] for ln in lines)


def to_args(**flags):
    """The command line for `flags` (this test's own mapping, the reference's input)."""
    args = []
    for key, value in flags.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            args.append(flag)
        elif value is False or value is None:
            continue
        elif isinstance(value, (list, tuple)):
            args += [flag, ",".join(repr(v) if isinstance(v, float) else str(v) for v in value)]
        elif isinstance(value, float):
            args += [flag, repr(value)]
        else:
            args += [flag, str(value)]
    return args


# ---- the same document as the CLI ----

THEORY_CASES = [
    {},
    {"aT": 0.1},
    {"aT": 0.1, "update": True},
    {"frame": "10ms", "update": True, "derivative": "filtered", "tf": "0.8ms"},
    {"freq": "2Hz", "zeta": 0.5, "frame": "5ms", "no_sample_hold": True, "conversion_time": "100us"},
    {"loop": str(EXAMPLES / "soft-spring.json"), "op": "x=1", "frame": "20ms"},
    {"loop": str(EXAMPLES / "f16-pitch.json"), "frame": "10ms", "update": True},
    {"loop": str(EXAMPLES / "paper-40ms.json")},
]


@pytest.mark.parametrize("flags", THEORY_CASES, ids=lambda f: " ".join(to_args(**f)) or "defaults")
def test_theory_is_the_cli_json(flags):
    expected, code, _ = cli_json("theory", *to_args(**flags))
    assert code == 0
    t = hybridsim.theory(**flags)
    assert isinstance(t, hybridsim.Theory)
    assert t == expected
    assert t.to_dict() == expected
    exact = expected["theory"]["exact"]
    assert t.freq_ratio == exact["freq_ratio"] and t.zeta_hat == exact["zeta_hat"]
    assert t.max_abs_root == exact["max_abs_root"] and t.stable == (exact["stability"] == "stable")
    assert t.roots.dtype == complex and len(t.roots) == len(exact["roots"])
    np.testing.assert_allclose(np.abs(t.roots), [r["abs"] for r in exact["roots"]], rtol=1e-15, atol=0)


def test_settings_change_the_answer_and_a_loop_files_own_apply():
    plain, updated = hybridsim.theory(aT=0.1), hybridsim.theory(aT=0.1, update=True)
    assert plain["config"]["update"] is False and updated["config"]["update"] is True
    assert plain.freq_ratio != updated.freq_ratio
    assert hybridsim.theory(aT=0.1, update=False) == plain
    # paper-40ms.json says "timing": {"frame": "40ms"}: the library applies it, a keyword overrides it.
    loop = hybridsim.Loop.from_file(EXAMPLES / "paper-40ms.json")
    assert hybridsim.theory(loop)["config"]["frame_s"] == 0.04
    assert hybridsim.theory(loop, frame=0.01)["config"]["frame_s"] == 0.01
    assert hybridsim.theory(loop, frame="10ms") == hybridsim.theory(loop, frame=0.01)


def test_theory_lists_the_modes_run_and_require_number():
    t = hybridsim.theory(EXAMPLES / "two-modes.json", frame="5ms")
    assert [m.number for m in t.modes] == [1, 2]
    assert all(m.kind == "pair" for m in t.modes)
    # Each mode is a pair of the continuous loop's roots, slowest first.
    for m in t.modes:
        assert min(abs(m.s - r) for r in t.ideal_roots) < 1e-9 * abs(m.s)
        assert m.a == pytest.approx(abs(m.s), rel=1e-15)
    assert t.modes[0].a < t.modes[1].a
    r = hybridsim.run(EXAMPLES / "two-modes.json", mode=2, channel="x2", duration="4s")
    assert r["measured_from"]["mode"]["number"] == 2


def test_loops_from_a_dict_with_numpy_arrays_equal_the_file():
    with open(EXAMPLES / "two-modes.json") as f:
        d = json.load(f)
    if "A" in d:
        d["A"] = np.array(d["A"])  # matrices and tables may be numpy arrays
    a = hybridsim.theory(hybridsim.Loop.from_dict(d, base_dir=EXAMPLES), frame="5ms")
    b = hybridsim.theory(EXAMPLES / "two-modes.json", frame="5ms")
    assert a == b
    with pytest.raises(ValueError):
        hybridsim.Loop.from_dict({"name": "x"})


RUN_CASES = [
    {"duration": "2s"},
    {"frame": "1.6ms", "update": True, "duration": "3s"},
    {"aT": 0.1, "integrator": "exact", "adc_bits": 10, "noise": 0.001, "seed": 3},
    {"loop": str(EXAMPLES / "two-modes.json"), "mode": 2, "measure_channel": "x2", "duration": "4s"},
    {"loop": str(EXAMPLES / "f16-pitch.json"), "frame": "10ms", "duration": "3s"},
]


@pytest.mark.parametrize("flags", RUN_CASES, ids=lambda f: " ".join(to_args(**f)))
def test_run_is_the_cli_json_on_the_virtual_clock(flags):
    expected, code, _ = cli_json("run", "--clock", "virtual", "--no-lcm", *to_args(**flags))
    assert code == 0
    got = hybridsim.run(**flags)
    assert isinstance(got, hybridsim.Run)
    assert got["config"]["clock"] == "virtual"
    assert got["lcm"] == {"enabled": False}
    assert without_wall_clock(got.to_dict()) == without_wall_clock(expected)
    assert len(got.frames["frame"]) == expected["run"]["frames"]
    assert got.measured.zeta_hat == expected["measured"]["zeta_hat"]
    assert got.theory.zeta_hat == expected["theory"]["exact"]["zeta_hat"]
    assert got.ok


def test_run_frames_are_the_csv_columns(tmp_path):
    flags = {"frame": "4ms", "update": True, "duration": "1.5s", "adc_bits": 8}
    path = tmp_path / "frames.csv"
    p = subprocess.run([CLI, "run", "--clock", "virtual", "--no-lcm", *to_args(**flags), "--csv", str(path), "-q"])
    assert p.returncode == 0
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    frames = hybridsim.run(**flags).frames
    assert list(frames) == header
    for k, name in enumerate(header):
        column = frames[name]
        assert isinstance(column, np.ndarray) and column.shape == (len(body),)
        expected = [int(r[k]) if name == "frame" else float(r[k]) for r in body]
        assert column.tolist() == expected, name
    assert frames["frame"].dtype == np.int64
    np.testing.assert_array_equal(frames["frame"], np.arange(len(body)))
    np.testing.assert_allclose(frames["t"], frames["frame"] * 4e-3, rtol=1e-12, atol=0)


def test_run_keeps_a_csv_the_caller_names(tmp_path):
    path = tmp_path / "mine.csv"
    r = hybridsim.run(duration="0.5s", csv=path)
    assert path.exists()
    assert r.frames["x"].tolist() == hybridsim.read_frames(path)["x"].tolist()
    assert r["outputs"]["csv"]["rows"] == len(r.frames["x"])
    assert hybridsim.run(duration="0.5s", frames=False).frames is None


def test_run_never_writes_over_what_the_loop_reads(tmp_path):
    import shutil

    for name in ("soft-spring.json", "soft-spring-table.csv"):
        if (EXAMPLES / name).exists():
            shutil.copy(EXAMPLES / name, tmp_path / name)
    loop = tmp_path / "soft-spring.json"
    tables = [t for t in tmp_path.iterdir() if t.suffix == ".csv"]
    assert tables, "soft-spring.json names a CSV table"
    before = tables[0].read_bytes()
    with pytest.raises(hybridsim.InputError, match="^csv: .* is also the input loop's table"):
        hybridsim.run(loop, duration="1s", csv=tables[0])
    with pytest.raises(hybridsim.InputError, match="^csv: .* is also the input loop"):
        hybridsim.run(loop, duration="1s", csv=loop)
    assert tables[0].read_bytes() == before


def test_require_is_the_cli_json():
    for flags in ({"freq": "1Hz", "zeta": 0.2, "max_error": "1%"},
                  {"freq": "1Hz", "zeta": 0.2, "max_error": 0.01, "damping_error": "absolute"},
                  {"loop": str(EXAMPLES / "two-modes.json"), "max_error": "2%", "mode": "all"},
                  {"loop": str(EXAMPLES / "f16-pitch.json"), "max_error": "5%", "mechanisms": "none,analog"}):
        expected, code, _ = cli_json("require", *to_args(**flags))
        assert code == 0
        r = hybridsim.require(**flags)
        assert r == expected
        assert len(r.rows) >= 2 and all("max_frame_s" in row for row in r.rows)


def test_sweep_is_the_cli_json_and_takes_numpy_arrays():
    flags = {"zeta": [0.1, 0.2, 0.5], "aT": [0.01, 0.1], "no_measure": True}
    expected, code, _ = cli_json("sweep", "--zeta", "0.1,0.2,0.5", "--aT", "0.01,0.1", "--no-measure")
    assert code == 0
    assert hybridsim.sweep(**flags) == expected
    assert hybridsim.sweep(zeta=np.array([0.1, 0.2, 0.5]), aT=np.array([0.01, 0.1]), measure=False) == expected
    measured = {"zeta": 0.2, "aT": [0.05, 0.1], "mechanisms": "none,analog", "threads": 1}
    expected, code, _ = cli_json("sweep", *to_args(**measured))
    assert code == 0
    assert hybridsim.sweep(**measured) == expected
    loop = {"loop": str(EXAMPLES / "two-modes.json"), "frame": "1ms:20ms:x2"}
    expected, code, _ = cli_json("sweep", *to_args(**loop))
    assert code == 0
    s = hybridsim.sweep(**loop)
    assert s == expected
    assert s == hybridsim.sweep(loop["loop"], frame=np.array([1e-3, 2e-3, 4e-3, 8e-3, 16e-3]))
    assert len(s.rows) == len(expected["points"])


# ---- errors: the CLI's message, the flag named by its keyword ----

@pytest.mark.parametrize("command,flags", [
    ("theory", {"frame": "abc"}),
    ("theory", {"zeta": -1}),
    ("theory", {"noise": 0.01}),
    ("theory", {"tf": "1ms"}),
    ("run", {"loop": "/nonexistent/loop.json"}),
    ("run", {"measure_channel": "nope"}),
    ("run", {"dac_delay": "5ms"}),
    ("require", {"max_error": "150%"}),
    ("sweep", {"zeta": "0.5:0.1:0.1"}),
])
def test_bad_input_raises_input_error_with_the_cli_message(command, flags):
    args = [command, *to_args(**flags)]
    if command == "run":
        args[1:1] = ["--clock", "virtual"]
    code, message = cli_error(*args)
    assert code == 2 and message
    with pytest.raises(hybridsim.InputError) as e:
        getattr(hybridsim, command)(**flags)
    assert isinstance(e.value, ValueError)
    assert not isinstance(e.value, hybridsim.RunError)
    # The same sentence; the flag is named as the keyword that gave it.
    for key in flags:
        flag = "--" + key.replace("_", "-")
        message = message.replace(flag + ":", key + ":").replace(flag + " (", key + " (")
    names = {"measure_channel": "channel", "measure-channel": "channel", "max_error": "max_error"}
    got = str(e.value)
    for old, new in names.items():
        message = message.replace(old + ":", new + ":")
    assert got == message or got.split(":", 1)[1] == message.split(":", 1)[1], (got, message)


def test_bad_types_name_the_keyword():
    with pytest.raises(hybridsim.InputError, match="^frame: expected seconds"):
        hybridsim.theory(frame=[1, 2])
    with pytest.raises(hybridsim.InputError, match="^update: expected True or False"):
        hybridsim.theory(update="yes")
    with pytest.raises(hybridsim.InputError, match="^derivative: 'fast' is not one of"):
        hybridsim.theory(update=True, derivative="fast")
    with pytest.raises(hybridsim.InputError, match="^adc_bits: must be 0 to 64"):
        hybridsim.run(adc_bits=65)
    with pytest.raises(hybridsim.InputError, match="^seed: must be 0 to 2"):
        hybridsim.run(seed=2**64)
    with pytest.raises(hybridsim.InputError, match="^freq: not with a loop file"):
        hybridsim.theory(EXAMPLES / "two-modes.json", freq="1Hz")
    with pytest.raises(TypeError):
        hybridsim.theory(no_such_setting=1)
    with pytest.raises(hybridsim.InputError, match="^quiet"):
        hybridsim.theory(quiet=False)
    # numpy scalars are numbers
    assert hybridsim.theory(aT=np.float64(0.1)) == hybridsim.theory(aT=0.1)


def test_the_docs_reviews_findings_stay_fixed():
    # A run's theory has its roots (from the document's re/im), as theory() has.
    r = hybridsim.run(duration="1s")
    np.testing.assert_array_equal(r.theory.roots, hybridsim.theory().roots)
    # A string without a unit is not seconds by accident ("1.6" meant as ms would diverge).
    with pytest.raises(hybridsim.InputError, match="^frame: '1.6' has no unit"):
        hybridsim.theory(frame="1.6")
    assert hybridsim.theory(frame=1.6e-3) == hybridsim.theory(frame="1.6ms")
    # update=False over a file that details its updating turns it off with its details.
    t = hybridsim.theory(EXAMPLES / "paper-40ms.json", update=False)
    assert t["config"]["update"] is False
    # What Python does not offer is refused with the reason, not a bare TypeError.
    with pytest.raises(hybridsim.InputError, match="^plot: not offered from Python"):
        hybridsim.run(plot="x.png")
    with pytest.raises(hybridsim.InputError, match="^lcm_url"):
        hybridsim.run(lcm_url="memq://")
    # The exceptions are the package's, by name.
    assert hybridsim.InputError.__module__ == "hybridsim" and hybridsim.RunError.__module__ == "hybridsim"
    assert isinstance(r.measured, hybridsim.Measured)


def test_a_failed_run_raises_run_error_with_what_it_wrote():
    flags = {"aT": 0.6, "duration": "20s"}  # beyond the stability limit without updating
    code, message = cli_error("run", "--clock", "virtual", "--no-lcm", *to_args(**flags))
    assert code == 1 and message
    with pytest.raises(hybridsim.RunError) as e:
        hybridsim.run(**flags)
    assert isinstance(e.value, ValueError) and isinstance(e.value, RuntimeError)
    assert str(e.value) == message
    result = e.value.result
    assert isinstance(result, hybridsim.Run)
    assert result.measured.divergent is True
    assert len(result.frames["x"]) > 0


def test_stdout_outputs_are_refused():
    with pytest.raises(ValueError, match="json"):
        hybridsim.theory(json="-")
    with pytest.raises(ValueError, match="csv"):
        hybridsim.run(csv="-")


def test_the_engine_runs_without_the_gil():
    # While a run works in another thread, this thread goes on running Python: the run
    # released the GIL (held, this loop could not turn while the run is alive). The
    # speed-up of two threads is a benchmark's (tests/bench/bench_python.py), not a test's.
    import threading

    done = threading.Event()
    worker = threading.Thread(target=lambda: (hybridsim.run(frame="0.1ms", duration="60s", integrator="exact",
                                                            frames=False), done.set()))
    worker.start()
    turns = 0
    while worker.is_alive() and not done.is_set():
        turns += 1
    worker.join()
    assert done.is_set()
    assert turns > 1000, turns


def test_ctrl_c_stops_a_run_at_a_frame_boundary(tmp_path):
    # A run of ~10^9 frames is stopped by SIGINT (Ctrl-C) as any Python code is: a
    # KeyboardInterrupt, soon, with the CSV it was writing closed (whole rows only).
    import signal
    import sys
    import time

    csv_path = tmp_path / "frames.csv"
    script = ("import sys, hybridsim\nprint('started', flush=True)\n"
              f"hybridsim.run(frame='0.01ms', duration='10000s', integrator='exact', frames=False, csv={str(csv_path)!r})\n")
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         env=dict(os.environ))
    assert p.stdout.readline().strip() == "started"
    time.sleep(0.5)
    t0 = time.perf_counter()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert time.perf_counter() - t0 < 10
    assert p.returncode != 0 and "KeyboardInterrupt" in err, err
    lines = csv_path.read_text().splitlines() if csv_path.exists() else []
    assert len(lines) > 1 and lines[0].startswith("frame,t,")
    assert all(ln.count(",") == lines[0].count(",") for ln in lines[1:])


def test_names_and_help():
    for name in hybridsim.__all__:
        assert hasattr(hybridsim, name), name
    for fn in (hybridsim.theory, hybridsim.run, hybridsim.require, hybridsim.sweep):
        doc = fn.__doc__
        assert "Parameters" in doc and "Returns" in doc
        for p in ("loop",):
            assert p in doc


def test_cli_entry_returns_code_and_text():
    code, out, err = hybridsim.cli("theory", "--aT", "0.1")
    p = subprocess.run([CLI, "theory", "--aT", "0.1"], capture_output=True, text=True)
    assert (code, out, err) == (p.returncode, p.stdout, p.stderr)
    code, out, err = hybridsim.cli("theory", "--frame", "abc")
    p = subprocess.run([CLI, "theory", "--frame", "abc"], capture_output=True, text=True)
    assert (code, err) == (2, p.stderr)


def test_version_is_the_executables():
    p = subprocess.run([CLI, "--version"], capture_output=True, text=True)
    assert p.stdout.strip() == "hybridsim " + hybridsim.__version__


def test_frame_rate_example_meets_the_bound_it_asks_for():
    script = SOURCE / "examples" / "python" / "frame_rate.py"
    p = subprocess.run([os.sys.executable, str(script), "--freq", "2Hz", "--zeta", "0.3", "--max-error", "2%"],
                       capture_output=True, text=True, env=dict(os.environ))
    assert p.returncode == 0, p.stderr
    rows = [ln.split() for ln in p.stdout.splitlines() if ln.startswith(("  none ", "  analog "))]
    assert [r[0] for r in rows] == ["none", "analog"]
    for r in rows:
        # "NAME freq error F, damping error D (bound B; theory TF, TD); N frames"
        f, d, b = float(r[3].rstrip(",")), float(r[6]), float(r[8].rstrip(";"))
        tf, td = float(r[10].rstrip(",")), float(r[11].rstrip(");"))
        assert b == 0.02
        assert max(f, d) <= b * (1 + 1e-3)  # at the largest frame one error sits on the bound
        assert abs(f - tf) < 1e-4 and abs(d - td) < 1e-4  # measured as the theory predicts
