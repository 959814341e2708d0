"""Studies on this machine's threads (hybridsim.study, require_map, monte_carlo; the dask
cluster's tests are test_study_cluster.py): the same figures as the plain functions called
one by one, a grid point's requirement as the loop edited by hand gives it, the Monte Carlo
spread as the runs seed by seed give it, loops that travel without their files, and bad
cases named by their index and key."""
import copy
import json
import math
import os
import pathlib
import pickle
import subprocess
import sys

import numpy as np
import pytest

import hybridsim

SOURCE = pathlib.Path(os.environ.get("HYBRIDSIM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
F16 = SOURCE / "docs" / "examples" / "f16-pitch.json"
TWO = SOURCE / "docs" / "examples" / "two-modes.json"

from study_results import doc  # noqa: E402  (tests/python is on sys.path under pytest)


def f16_at(**parameters):
    """The F-16 loop file's document with its parameters edited by hand (not Loop.held)."""
    d = json.loads(F16.read_text())
    d["parameters"].update(parameters)
    return hybridsim.Loop.from_dict(d, base_dir=F16.parent)


CASES = [
    {"command": "theory", "aT": 0.1, "update": True},
    {"command": "theory", "loop": str(F16), "frame": "10ms", "update": True},
    {"command": "run", "frame": "1.6ms", "update": True, "noise": 1e-3, "seed": 7},
    {"command": "run", "loop": str(TWO), "frame": "1ms", "mode": 2, "channel": "x2", "duration": 2},
    {"command": "require", "loop": str(TWO), "max_error": "1%"},
    {"command": "sweep", "zeta": [0.1, 0.3], "aT": 0.1, "measure": False},
    {"command": "theory", "loop": str(F16), "frame": "10ms", "hold": {"V": 650}},
]


def plain(case):
    kw = {k: v for k, v in case.items() if k != "command"}
    return getattr(hybridsim, case["command"])(kw.pop("loop", None), **kw)


def test_study_on_threads_gives_the_plain_calls_results_in_order():
    got = hybridsim.study(CASES)
    assert [type(r).__name__ for r in got] == ["Theory", "Theory", "Run", "Run", "Requirement", "Sweep", "Theory"]
    for case, r in zip(CASES, got):
        assert doc(r) == doc(plain(case)), case
    run = got[2]
    assert (run.frames["x"] == plain(CASES[2]).frames["x"]).all()


def test_a_held_parameter_is_the_loop_file_edited_by_hand():
    by_hand = hybridsim.theory(f16_at(V=650), frame="10ms")
    held = hybridsim.theory(str(F16), frame="10ms", hold={"V": 650})
    assert held.operating_point.parameters.V == 650
    assert held.freq_ratio == by_hand.freq_ratio and held.zeta_hat == by_hand.zeta_hat
    assert held.operating_point.to_dict() == by_hand.operating_point.to_dict()
    assert hybridsim.Loop.from_file(F16).held(V=650).parameters["V"] == 650


def test_require_map_rows_are_require_at_each_point_trimmed_by_hand():
    V, rho = [450, 650], [0.002377, 0.0018]
    m = hybridsim.require_map(str(F16), op={"V": V, "rho": rho}, mode=2, mechanisms=["none", "analog"])
    rows = m.to_pandas()
    assert len(rows) == 4 * 2 and list(rows["error"].isna()) == [True] * 8
    assert [(r.V, r.rho) for r in m.rows[::2]] == [(v, r) for v in V for r in rho]  # the first name slowest
    for v in V:
        for r in rho:
            ref = hybridsim.require(f16_at(V=v, rho=r), mode=2, mechanisms="none,analog").rows
            got = [row for row in m.rows if row.V == v and row.rho == r]
            assert [g.mechanism for g in got] == [x.mechanism for x in ref]
            for g, x in zip(got, ref):
                assert g.max_frame_s == x.max_frame_s and g.frames_per_s == x.frames_per_s
                assert g.limited_by == x.limited_by
                assert g.stability_limit_frame_s == x.stability_limit_frame_s
    d = m.to_dict()
    assert d["op"] == {"V": V, "rho": rho} and len(d["rows"]) == 8
    # Faster flight: a stiffer short period, so more frames per second without updating.
    need = m.requirement("none", mode=2)
    assert need[(650, 0.002377)] > need[(450, 0.002377)]


def test_require_map_point_that_cannot_be_trimmed_is_a_row_that_says_why():
    m = hybridsim.require_map(str(F16), op={"V": [500, 150]}, mode=2, mechanisms="none")
    ok, bad = m.rows
    assert ok.error is None and ok.frames_per_s > 0
    # names the file, then what the trim found
    assert bad.V == 150 and bad.error.startswith(str(F16)) and ": trim: Newton found no step" in bad.error
    with pytest.raises(hybridsim.InputError) as e:
        hybridsim.require(f16_at(V=150), mode=2, mechanisms="none")
    # the same message as the loop edited by hand gives, each naming its own origin
    assert bad.error.split(": trim: ", 1)[1] == str(e.value).split(": trim: ", 1)[1]
    assert [f.V for f in m.failures] == [150]
    assert math.isnan(m.to_pandas().loc[1, "max_frame_s"])


def test_require_map_bad_input():
    with pytest.raises(hybridsim.InputError, match=r"op: 'Vt' is not a state or parameter of the loop"):
        hybridsim.require_map(str(F16), op={"Vt": [500]})
    with pytest.raises(hybridsim.InputError, match="needs a loop with equations"):
        hybridsim.require_map(str(TWO), op={"x1": [0]})
    with pytest.raises(TypeError, match="max_eror"):
        hybridsim.require_map(str(F16), op={"V": [500]}, max_eror="1%")
    with pytest.raises(hybridsim.InputError, match=r"op\[V\]: no values"):
        hybridsim.require_map(str(F16), op={"V": []})


def test_monte_carlo_is_the_runs_seed_by_seed_against_the_theory():
    kw = dict(frame="1.6ms", update=True, noise=2e-3, adc_bits=12, duration=5)
    mc = hybridsim.monte_carlo(seeds=6, **kw)
    assert mc.seeds == [1, 2, 3, 4, 5, 6] and not mc.failures
    for s, z, f in zip(mc.seeds, mc.zeta_hat, mc.freq_ratio):
        r = hybridsim.run(seed=s, frames=False, **kw)
        assert (z, f) == (r.measured.zeta_hat, r.measured.freq_ratio)
    t = hybridsim.theory(frame="1.6ms", update=True)
    assert mc.theory.zeta_hat == t.zeta_hat and mc.theory.freq_ratio == t.freq_ratio
    s = mc.summary()
    assert s["zeta_hat"]["mean"] == pytest.approx(float(np.mean(mc.zeta_hat)), rel=1e-15)
    assert s["zeta_hat"]["std"] == pytest.approx(float(np.std(mc.zeta_hat, ddof=1)), rel=1e-12)
    assert len(set(mc.zeta_hat)) == 6  # the seeds differ
    assert list(mc.to_pandas()["seed"]) == mc.seeds


def test_monte_carlo_bad_input():
    with pytest.raises(hybridsim.InputError, match="noise: monte_carlo needs ADC noise"):
        hybridsim.monte_carlo(seeds=3, frame="1.6ms")
    with pytest.raises(hybridsim.InputError, match="seeds: a seed is given twice"):
        hybridsim.monte_carlo(seeds=[1, 1], noise=1e-3)
    with pytest.raises(hybridsim.InputError, match="seed: give seeds"):
        hybridsim.monte_carlo(seeds=3, seed=4, noise=1e-3)


def test_bad_cases_are_named_by_index_and_key_before_any_runs():
    with pytest.raises(hybridsim.InputError, match=r"^cases\[1\]: command 'thoery' is not one of theory, run"):
        hybridsim.study([{"command": "theory"}, {"command": "thoery"}])
    with pytest.raises(hybridsim.InputError, match=r"^cases\[0\]: no \"command\""):
        hybridsim.study([{"aT": 0.1}])
    with pytest.raises(hybridsim.InputError,
                       match=r"^cases\[2\] \(run\): unknown keyword 'fram' \(did you mean 'frame'\?\)"):
        hybridsim.study([{"command": "run"}, {"command": "theory"}, {"command": "run", "fram": "2ms"}])
    with pytest.raises(hybridsim.InputError, match=r"^cases\[0\] \(theory\): noise: not used by theory"):
        hybridsim.study([{"command": "theory", "noise": 0.1}])
    with pytest.raises(hybridsim.InputError, match=r"^cases\[0\] \(run\): csv: a study's results come back"):
        hybridsim.study([{"command": "run", "csv": "x.csv"}])
    with pytest.raises(hybridsim.InputError, match=r"^cases\[1\]: expected a dict"):
        hybridsim.study([{"command": "run"}, "run"])
    with pytest.raises(hybridsim.InputError, match=r"^cases\[0\]: loop: .*no-such-loop.json"):
        hybridsim.study([{"command": "theory", "loop": "no-such-loop.json"}])
    with pytest.raises(hybridsim.InputError, match="errors: 'ignore' is not one of raise, keep"):
        hybridsim.study([], errors="ignore")
    with pytest.raises(hybridsim.InputError, match="client: expected a dask.distributed.Client"):
        hybridsim.study([{"command": "theory"}], client=4)


def test_a_case_that_fails_is_raised_naming_it_or_kept_in_its_place():
    cases = [{"command": "theory", "aT": 0.1}, {"command": "run", "frame": "abc"}, {"command": "run", "aT": 0.6}]
    with pytest.raises(hybridsim.InputError, match=r"^cases\[1\] \(run\): frame: 'abc' is not a number"):
        hybridsim.study(cases[:2])
    with pytest.raises(hybridsim.RunError, match=r"^cases\[0\] \(run\): diverged at frame 55") as e:
        hybridsim.study(cases[2:])
    assert e.value.case == 0 and e.value.result.measured.divergent
    with pytest.raises(hybridsim.InputError,
                       match=r"^cases\[0\] \(require\): ValueError: could not convert string to float: 'x'"):
        hybridsim.study([{"command": "require", "tf_ratio": "x"}])
    kept = hybridsim.study(cases, errors="keep")
    assert isinstance(kept[0], hybridsim.Theory)
    assert isinstance(kept[1], hybridsim.InputError) and kept[1].case == 1
    assert isinstance(kept[2], hybridsim.RunError) and len(kept[2].result.frames["t"]) == 56


def test_loops_pickle_to_the_same_loop():
    with open(SOURCE / "docs" / "examples" / "two-modes.json") as f:
        d = json.load(f)
    d["timing"] = {"frame": "2ms"}
    loops = [hybridsim.Loop.from_file(F16), hybridsim.Loop.from_dict(d), hybridsim.Loop.builtin(zeta=0.3),
             hybridsim.Loop.builtin(table=SOURCE / "docs" / "examples" / "soft-spring-table.csv"),
             hybridsim.Loop.from_file(F16).held(V=600, rho=0.002)]
    for lp in loops:
        again = pickle.loads(pickle.dumps(lp))
        assert repr(again) == repr(lp)
        assert doc(hybridsim.theory(again)) == doc(hybridsim.theory(lp)), lp
        assert again.digest() == lp.digest()


def test_a_pickled_loop_needs_no_files_where_it_is_made(tmp_path):
    """What a remote worker gets: the texts and tables, not paths; made in a directory where
    the loop's files are not."""
    data = pickle.dumps(hybridsim.Loop.from_file(F16).held(V=700))
    script = ("import pickle, sys, json, hybridsim; lp = pickle.loads(sys.stdin.buffer.read()); "
              "print(json.dumps(hybridsim.theory(lp, frame='10ms').to_dict()))")
    p = subprocess.run([sys.executable, "-c", script], input=data, capture_output=True, cwd=tmp_path,
                       env={**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}, check=True)
    assert json.loads(p.stdout) == doc(hybridsim.theory(f16_at(V=700), frame="10ms"))


def test_results_pickle_whole():
    r = hybridsim.run(frame="1.6ms", noise=1e-3)
    again = pickle.loads(pickle.dumps(r))
    assert type(again) is hybridsim.Run and again.to_dict() == r.to_dict()
    assert (again.frames["x"] == r.frames["x"]).all()
    t = pickle.loads(pickle.dumps(hybridsim.theory(aT=0.1)))
    assert (t.roots == hybridsim.theory(aT=0.1).roots).all()


def test_pictures(tmp_path):
    pytest.importorskip("matplotlib")
    m = hybridsim.require_map(str(F16), op={"V": [450, 650], "rho": [0.002377, 0.0018]}, mode=2,
                              mechanisms="none,analog,digital")
    fig = m.plot(tmp_path / "map.png")
    heat = [ax for ax in fig.axes if ax.images]
    assert [ax.get_title() for ax in heat] == ["none", "analog", "digital"]  # a panel per mechanism
    shown = heat[0].images[0].get_array()
    need = m.requirement("none")
    assert shown[1, 0] == need[(450, 0.0018)] and shown[0, 1] == need[(650, 0.002377)]
    assert (tmp_path / "map.png").stat().st_size > 0
    line = hybridsim.require_map(str(F16), op={"V": [450, 650]}, mode=2, mechanisms="none").plot()
    assert list(line.axes[0].lines[0].get_ydata()) == list(m.requirement("none", mode=2).values())[::2]
    mc = hybridsim.monte_carlo(seeds=4, frame="1.6ms", noise=2e-3, duration=3)
    fig = mc.plot(tmp_path / "mc.svg", bins=5)
    zeta_panel = fig.axes[0]
    assert zeta_panel.lines[0].get_xdata()[0] == mc.theory.zeta_hat  # the theory marked
    assert sum(p.get_height() for p in zeta_panel.patches) == 4
