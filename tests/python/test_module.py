"""The Python module against the command line: the same flags give the same --json
document (to the bit: one code path), run's frames are the --csv file's columns, errors
are the CLI's messages, and keyword arguments map to flags as docs/python.md says.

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


# ---- kwargs -> flags ----

def test_flags_map_as_documented():
    assert hybridsim.flags_to_args(frame="1.6ms", update=True, loop="f.json") == [
        "--frame", "1.6ms", "--update", "--loop", "f.json"]
    assert hybridsim.flags_to_args(max_error="1%", tf_ratio=0.5, no_measure=True) == [
        "--max-error", "1%", "--tf-ratio", "0.5", "--no-measure"]
    assert hybridsim.flags_to_args(update=False, noise=None, aT=0.1) == ["--aT", "0.1"]
    assert hybridsim.flags_to_args(zeta=[0.1, 0.25], aT=(1e-3, 0.3), frame=["2ms", "5ms"]) == [
        "--zeta", "0.1,0.25", "--aT", "0.001,0.3", "--frame", "2ms,5ms"]
    assert hybridsim.flags_to_args(adc_bits=12, seed=np.int64(7), loop=pathlib.Path("a/b.json")) == [
        "--adc-bits", "12", "--seed", "7", "--loop", "a/b.json"]
    with pytest.raises(ValueError, match="zeta"):
        hybridsim.flags_to_args(zeta=[0.1, True])


@pytest.mark.parametrize("x", [0.1, 1 / 3, 2 * math.pi * 1.6e-3, 1e-300, 123456789.123456789, np.float64(0.7)])
def test_floats_reach_the_cli_exactly(x):
    (text,) = hybridsim.flags_to_args(a=x)[1:]
    assert float(text) == x


# ---- the same document as the CLI ----

THEORY_CASES = [
    {},
    {"aT": 0.1},
    {"aT": 0.1, "update": True},
    {"frame": "10ms", "update": True, "derivative": "filtered", "tf": "0.8ms"},
    {"freq": "2Hz", "zeta": 0.5, "frame": "5ms", "no_sample_hold": True, "conversion_time": "100us"},
    {"loop": str(EXAMPLES / "soft-spring.json"), "op": "x=1", "frame": "20ms"},
]


@pytest.mark.parametrize("flags", THEORY_CASES, ids=lambda f: " ".join(hybridsim.flags_to_args(**f)) or "defaults")
def test_theory_is_the_cli_json(flags):
    expected, code, _ = cli_json("theory", *hybridsim.flags_to_args(**flags))
    assert code == 0
    assert hybridsim.theory(**flags) == expected


def test_flags_change_the_answer():
    # Not a constant document: the mapping reaches the command.
    plain, updated = hybridsim.theory(aT=0.1), hybridsim.theory(aT=0.1, update=True)
    assert plain["config"]["update"] is False and updated["config"]["update"] is True
    assert plain["theory"]["exact"]["freq_ratio"] != updated["theory"]["exact"]["freq_ratio"]
    assert hybridsim.theory(aT=0.1, update=False) == plain


RUN_CASES = [
    {"duration": "2s"},
    {"frame": "1.6ms", "update": True, "duration": "3s"},
    {"aT": 0.1, "integrator": "exact", "adc_bits": 10, "noise": 0.001, "seed": 3},
    {"loop": str(EXAMPLES / "two-modes.json"), "mode": 2, "measure_channel": "x2", "duration": "4s"},
]


@pytest.mark.parametrize("flags", RUN_CASES, ids=lambda f: " ".join(hybridsim.flags_to_args(**f)))
def test_run_is_the_cli_json_on_the_virtual_clock(flags):
    expected, code, _ = cli_json("run", "--clock", "virtual", *hybridsim.flags_to_args(**flags))
    assert code == 0
    got = hybridsim.run(**flags)
    assert got["config"]["clock"] == "virtual"
    assert got["lcm"] == {"enabled": False}
    frames = got.pop("frames")
    assert without_wall_clock(got) == without_wall_clock(expected)
    assert len(frames["frame"]) == expected["run"]["frames"]


def test_run_frames_are_the_csv_columns(tmp_path):
    flags = {"frame": "4ms", "update": True, "duration": "1.5s", "adc_bits": 8}
    path = tmp_path / "frames.csv"
    p = subprocess.run([CLI, "run", "--clock", "virtual", *hybridsim.flags_to_args(**flags), "--csv", str(path), "-q"])
    assert p.returncode == 0
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    frames = hybridsim.run(**flags)["frames"]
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
    assert r["frames"]["x"].tolist() == hybridsim.read_frames(path)["x"].tolist()


def test_require_is_the_cli_json():
    for flags in ({"freq": "1Hz", "zeta": 0.2, "max_error": "1%"},
                  {"freq": "1Hz", "zeta": 0.2, "max_error": 0.01, "damping_error": "absolute"},
                  {"loop": str(EXAMPLES / "two-modes.json"), "max_error": "2%", "mode": "all"}):
        expected, code, _ = cli_json("require", *hybridsim.flags_to_args(**flags))
        assert code == 0
        assert hybridsim.require(**flags) == expected


def test_sweep_is_the_cli_json():
    flags = {"zeta": [0.1, 0.2, 0.5], "aT": [0.01, 0.1], "no_measure": True}
    expected, code, _ = cli_json("sweep", "--zeta", "0.1,0.2,0.5", "--aT", "0.01,0.1", "--no-measure")
    assert code == 0
    got = hybridsim.sweep(**flags)
    assert got == expected
    measured = {"zeta": 0.2, "aT": [0.05, 0.1], "mechanisms": "none,analog", "threads": 1}
    expected, code, _ = cli_json("sweep", *hybridsim.flags_to_args(**measured))
    assert code == 0
    assert hybridsim.sweep(**measured) == expected


# ---- errors: the CLI's message ----

@pytest.mark.parametrize("command,flags", [
    ("theory", {"frame": "abc"}),
    ("theory", {"zeta": -1}),
    ("theory", {"no_such_flag": 1}),
    ("theory", {"noise": 0.01}),
    ("run", {"loop": "/nonexistent/loop.json"}),
    ("run", {"measure_channel": "nope"}),
    ("require", {"max_error": "150%"}),
    ("sweep", {"zeta": "0.5:0.1:0.1"}),
])
def test_bad_input_raises_value_error_with_the_cli_message(command, flags):
    args = [command, *hybridsim.flags_to_args(**flags)]
    if command == "run":
        args[1:1] = ["--clock", "virtual"]
    code, message = cli_error(*args)
    assert code == 2 and message
    with pytest.raises(ValueError) as e:
        getattr(hybridsim, command)(**flags)
    assert not isinstance(e.value, hybridsim.RunError)
    assert str(e.value) == message


def test_a_failed_run_raises_run_error_with_what_it_wrote():
    flags = {"aT": 0.6, "duration": "20s"}  # beyond the stability limit without updating
    code, message = cli_error("run", "--clock", "virtual", *hybridsim.flags_to_args(**flags))
    assert code == 1 and message
    with pytest.raises(hybridsim.RunError) as e:
        hybridsim.run(**flags)
    assert isinstance(e.value, ValueError)
    assert str(e.value) == message
    result = e.value.result
    assert result["measured"]["divergent"] is True
    assert len(result["frames"]["x"]) > 0


def test_stdout_outputs_are_refused():
    with pytest.raises(ValueError, match="json"):
        hybridsim.theory(json="-")
    with pytest.raises(ValueError, match="csv"):
        hybridsim.run(csv="-")


def test_quiet_false_prints_the_cli_text(capsys):
    hybridsim.theory(aT=0.1, quiet=False)
    p = subprocess.run([CLI, "theory", "--aT", "0.1"], capture_output=True, text=True)
    assert capsys.readouterr().out == p.stdout
    hybridsim.theory(aT=0.1)
    assert capsys.readouterr().out == ""


def test_cli_warnings_become_python_warnings():
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        msg = hybridsim._report("run", 0, "", "hybridsim: warning: something odd\nother text\n", True)
    assert [str(x.message) for x in w] == ["something odd"]
    assert w[0].category is hybridsim.HybridsimWarning
    assert msg  # no error line: a generic message for a non-zero exit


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
