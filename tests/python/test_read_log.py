"""read_log and analyze against `hybridsim analyze`: the frames are the --csv file's
columns to the bit, the analysis is the --json document, a damaged log is read with its
problems listed, bad input raises the CLI's message. And the generated Python message
types (hybridsim.lcmtypes): regenerating them gives the checked-in files, and decoding a
log's events with them (the event format read here, independently of the library) gives
read_log's values.

ctest runs this with PYTHONPATH at the build tree's package and HYBRIDSIM_CLI the
executable (tests/CMakeLists.txt)."""
import filecmp
import json
import math
import os
import pathlib
import shutil
import struct
import subprocess
import sys

import numpy as np
import pytest

import hybridsim
from hybridsim import _log, lcmtypes
from hybridsim._log import Analysis, Log, analyze, read_log

CLI = os.environ.get("HYBRIDSIM_CLI", "hybridsim")
SOURCE = pathlib.Path(os.environ.get("HYBRIDSIM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
EXAMPLES = SOURCE / "docs" / "examples"
INTEGER_COLUMNS = {"frame", "seq", "wall_time_ns", "overrun"}


def record(path, *flags):
    """A run recorded with --lcm-url file://PATH (virtual clock: no network)."""
    p = subprocess.run([CLI, "run", "--clock", "virtual", "--lcm-url", f"file://{path}", "--quiet", *flags],
                       capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return path


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("logs")
    # One function named "dac": the CSV header has "dac" twice (the function, the DAC).
    loop = json.loads((EXAMPLES / "two-modes.json").read_text())
    loop["name"], loop["functions"] = "dac-named", loop["functions"][:1]
    loop["functions"][0]["table"]["name"] = "dac"
    (d / "dac-named.json").write_text(json.dumps(loop))
    return {
        "dac_named": record(d / "dac-named.lcmlog", "--loop", str(d / "dac-named.json"), "--duration", "0.5s"),
        # The paper's loop: frame_batch_t messages (batches of 100 in virtual runs).
        "batch": record(d / "batch.lcmlog", "--duration", "4s"),
        # One frame_t per message, every 3rd frame published.
        "single": record(d / "single.lcmlog", "--duration", "2s", "--lcm-batch", "1", "--publish-every", "3"),
        # Two channels, six functions (dac_<F> columns), filtered or not.
        "f16": record(d / "f16.lcmlog", "--loop", str(EXAMPLES / "f16-pitch.json"), "--duration", "1s",
                      "--lcm-batch", "7", "--csv", str(d / "f16-run.csv")),
        # Unnamed functions (F0, F1; dac_F0, dac_F1), another channel prefix.
        "two_modes": record(d / "two-modes.lcmlog", "--loop", str(EXAMPLES / "two-modes.json"), "--duration",
                            "1s", "--lcm-channel", "OTHER"),
    }


CHANNELS = {"two_modes": "OTHER"}


def cli_analyze(log, *flags):
    return subprocess.run([CLI, "analyze", str(log), "--quiet", *flags], capture_output=True, text=True)


def cli_csv(log, tmp_path, channel="HYBRIDSIM"):
    """`hybridsim analyze LOG --csv`: column names, and each column parsed exactly (the
    integers as int64, the others as float64 from their shortest round-trip text)."""
    out = tmp_path / (pathlib.Path(log).name + ".csv")
    p = cli_analyze(log, "--csv", str(out), "--lcm-channel", channel)
    assert p.returncode in (0, 1), p.stderr
    with open(out, encoding="utf-8") as f:
        names = f.readline().rstrip("\n").split(",")
    text = np.loadtxt(out, delimiter=",", skiprows=1, dtype=str, ndmin=2).reshape(-1, len(names))
    return names, [text[:, k].astype(np.int64 if n in INTEGER_COLUMNS else np.float64)
                   for k, n in enumerate(names)]


def cli_json(log, channel="HYBRIDSIM"):
    p = cli_analyze(log, "--json", "-", "--lcm-channel", channel)
    assert p.returncode in (0, 1), p.stderr
    return json.loads(p.stdout), p.returncode


def cli_error(*args):
    p = subprocess.run([CLI, *args], capture_output=True, text=True)
    lines = [ln for ln in p.stderr.splitlines() if ln.startswith("hybridsim: error: ")]
    assert p.returncode == 2 and len(lines) == 1, p.stderr
    return lines[0][len("hybridsim: error: "):]


def same_bits(a, b):
    """Equal arrays of one dtype, to the bit (floats: NaN where the other has NaN)."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if a.dtype.kind == "f":
        nan = np.isnan(a)
        return bool(np.array_equal(nan, np.isnan(b)) and np.array_equal(a[~nan].view(np.uint64),
                                                                         b[~nan].view(np.uint64)))
    return bool(np.array_equal(a, b))


def assert_frames_equal_csv(log, names, csv):
    """The frames are the CSV's columns, by position (a repeated name is a key with .1)."""
    assert log.columns == names
    keys = list(log.frames)
    assert len(keys) == len(names) == len(csv)
    for key, n, column in zip(keys, names, csv):
        assert key == n or (key.startswith(n + ".") and n in keys[:keys.index(key)]), (key, n)
        got = log.frames[key]
        if n == "overrun":
            assert got.dtype == np.bool_
            assert same_bits(got.astype(np.int64), column), key
        elif n in INTEGER_COLUMNS:
            assert got.dtype == np.int64, key
            assert same_bits(got, column), key
        else:
            assert got.dtype == np.float64, key
            assert same_bits(got, column), key


# ---- read_log == analyze --csv, analyze == analyze --json ----

@pytest.mark.parametrize("name", ["batch", "single", "f16", "two_modes", "dac_named"])
def test_frames_are_the_csv_columns_to_the_bit(logs, tmp_path, name):
    channel = CHANNELS.get(name, "HYBRIDSIM")
    names, csv = cli_csv(logs[name], tmp_path, channel)
    log = read_log(logs[name], channel=channel)
    assert isinstance(log, Log)
    assert len(log.frames["frame"]) == log.frame_count > 0
    assert_frames_equal_csv(log, names, csv)
    assert log.problems == [] and log.complete and log.missing == 0 and log.gaps == []


@pytest.mark.parametrize("name", ["batch", "single", "f16", "two_modes", "dac_named"])
def test_analyze_is_the_json_document(logs, name):
    channel = CHANNELS.get(name, "HYBRIDSIM")
    expected, code = cli_json(logs[name], channel)
    assert code == 0
    a = analyze(logs[name], channel=channel)
    assert isinstance(a, Analysis)
    assert a.to_dict() == expected
    assert a.complete
    assert a.log.frames == read_log(logs[name], channel=channel).frame_count


def test_a_repeated_column_name_gets_a_suffix(logs):
    log = read_log(logs["dac_named"])
    assert log.columns.count("dac") == 2 and "dac.1" in log.frames and "dac.1" not in log.columns
    k = list(log.frames).index("dac.1")
    assert list(log.frames)[k - 1] == "dac"  # the function's value, then the DAC's
    try:
        df = log.to_pandas()
    except ImportError:
        return  # no pandas: test_to_pandas says so
    assert list(df.columns) == list(log.frames)
    assert same_bits(df["dac.1"].to_numpy(), log.frames["dac.1"])


def test_the_run_csv_columns_come_first(logs):
    """`run --csv`, written by the live run, is the log's first columns (f16: two channels,
    six functions: the one column order of frame_layout.hpp)."""
    run_csv = pathlib.Path(logs["f16"]).with_name("f16-run.csv")
    with open(run_csv, encoding="utf-8") as f:
        names = f.readline().rstrip("\n").split(",")
    text = np.loadtxt(run_csv, delimiter=",", skiprows=1, dtype=str, ndmin=2)
    log = read_log(logs["f16"])
    assert log.columns[:len(names)] == names and len(log.columns) == len(names) + 5
    for k, n in enumerate(names):
        assert same_bits(log.frames[n], text[:, k].astype(log.frames[n].dtype)), n


def test_log_facts(logs):
    log = read_log(logs["batch"])
    doc = analyze(logs["batch"]).to_dict()
    # The facts are the analysis document's log section (its frame count as frame_count).
    facts = dict(doc["log"])
    facts["frame_count"] = facts.pop("frames")
    for k, v in facts.items():
        assert log[k] == v, k
    assert log.path == str(logs["batch"]) and log.bytes == os.path.getsize(logs["batch"])
    assert log.channel == "HYBRIDSIM" and log.clock == "virtual"
    assert log.first_run.status == "start" and log.last_run.status == "end" and log.last_run.completed
    assert log.run == json.loads(log.first_run.config_json) == doc["config"]
    assert log.run.channels and log.summary["run"]["frames"] == log.last_run.frames_done
    assert log.frames["frame"][0] == 0 and np.all(np.diff(log.frames["seq"]) == 1)
    # Records and plain copies.
    d = log.to_dict()
    assert isinstance(d["frames"]["t"], np.ndarray) and d["frames"]["t"] is not log.frames["t"]
    assert "frames" in repr(log) and "complete" in repr(log)


def test_analysis_attributes(logs):
    a = analyze(logs["batch"])
    assert a.measured.ok and a.measured["zeta_hat"] == a.to_dict()["measured"]["zeta_hat"]
    assert a.theory is not None and a.live_measured is not None
    assert a.agreement.zeta_hat is not None and a.agreement.zeta_hat < 1e-9
    assert a.timing is None  # a virtual run has no timing
    assert a.measured_segment.whole_run and a.run.status == "end" and a.config.channels


def test_publish_every_and_the_run_message(logs):
    log = read_log(logs["single"])
    assert log.last_run.publish_every == 3 and log.last_run.batch == 1
    assert np.all(np.diff(log.frames["frame"]) == 3)


# ---- damage ----

def damaged_copies(log, tmp_path):
    data = pathlib.Path(log).read_bytes()
    cut = tmp_path / "cut.lcmlog"
    cut.write_bytes(data[: len(data) * 3 // 5])
    garbage = tmp_path / "garbage.lcmlog"
    garbage.write_bytes(data[: len(data) * 3 // 5] + b"\x00not an event\xff" * 40 + data[len(data) * 4 // 5:])
    return cut, garbage


@pytest.mark.parametrize("name", ["batch", "single"])
def test_a_damaged_log_is_read_with_its_problems(logs, tmp_path, name):
    whole = read_log(logs[name])
    for path in damaged_copies(logs[name], tmp_path):
        log = read_log(path)  # no exception
        assert log.problems, path
        assert not log.complete
        assert all({"offset", "event", "what"} <= set(p) for p in log.problems)
        assert 0 < log.frame_count < whole.frame_count
        names, csv = cli_csv(path, tmp_path)
        assert_frames_equal_csv(log, names, csv)
        expected, code = cli_json(path)
        assert code == 1
        a = analyze(path)
        assert a.to_dict() == expected and not a.complete
    # Cut then garbage then the end: the end message is there, frames are missing.
    log = read_log(tmp_path / "garbage.lcmlog")
    assert log.end_message and log.missing > 0 and log.gaps


def test_garbage_after_a_whole_log_is_a_problem_of_a_complete_log(logs, tmp_path):
    path = tmp_path / "tail.lcmlog"
    path.write_bytes(pathlib.Path(logs["batch"]).read_bytes() + b"trailing bytes")
    log = read_log(path)
    assert log.complete and len(log.problems) == 1 and "garbage" in log.problems[0]["what"]


def test_invalid_utf8_in_a_run_message_is_replaced(logs, tmp_path):
    """A damaged string that still decodes: the analysis is written (U+FFFD for the bad
    bytes) as by analyze --json, and read_log decodes it as lcmtypes does."""
    path = tmp_path / "utf8.lcmlog"
    field = b"\x00\x00\x00\x08virtual\x00"  # run_t.clock: length (NUL included), text, NUL
    data = pathlib.Path(logs["batch"]).read_bytes()
    assert data.count(field) >= 2
    path.write_bytes(data.replace(field, b"\x00\x00\x00\x08virtu\xff\xfe\x00"))
    expected, code = cli_json(path)
    a = analyze(path)
    assert a.to_dict() == expected and "\ufffd" in a.run.clock
    log = read_log(path)
    _, runs = decoded_frames(path, "HYBRIDSIM")
    assert log.last_run.clock == runs[-1].clock == "virtu\ufffd\ufffd" and log.clock is None


def test_frames_without_a_run_message(logs, tmp_path):
    """Frames alone (the run messages left out): the columns take the fallback names, no
    configuration, not complete, not measured; the same as the CLI's."""
    path = tmp_path / "frames-only.lcmlog"
    write_events(path, [e for e in events(logs["batch"]) if not e[2].endswith("_RUN")])
    log = read_log(path)
    assert log.first_run is None and log.last_run is None and log.run is None and log.clock is None
    assert not log.complete and log.problems == [] and log.frame_count == read_log(logs["batch"]).frame_count
    assert log.columns[:4] == ["frame", "t", "x0", "x1"] and "ch0_raw" in log.columns and "F0" in log.columns
    names, csv = cli_csv(path, tmp_path)
    assert_frames_equal_csv(log, names, csv)
    expected, code = cli_json(path)
    assert code == 1
    a = analyze(path)
    assert a.to_dict() == expected and a.measured is None and "no hybridsim run message" in a.measured_note


# ---- errors: the CLI's messages ----

def test_not_a_log_missing_file_no_messages_raise_input_error(logs, tmp_path):
    text = tmp_path / "notes.txt"
    text.write_text("hello, not a log\n")
    empty = tmp_path / "empty.lcmlog"
    empty.write_bytes(b"")
    cases = [((text,), ("analyze", str(text))),
             ((tmp_path / "missing.lcmlog",), ("analyze", str(tmp_path / "missing.lcmlog"))),
             ((tmp_path,), ("analyze", str(tmp_path))),
             ((empty,), ("analyze", str(empty))),
             ((logs["batch"], "NOPE"), ("analyze", str(logs["batch"]), "--lcm-channel", "NOPE"))]
    for args, cli_args in cases:
        message = cli_error(*cli_args)
        for fn in (read_log, analyze):
            with pytest.raises(ValueError) as e:
                fn(*args)
            assert type(e.value).__name__ == "InputError"
            assert str(e.value) == message, (fn.__name__, args)


def test_paths_str_bytes_pathlike(logs):
    p = pathlib.Path(logs["batch"])
    by_str = read_log(str(p))
    for path in (p, os.fsencode(p)):
        log = read_log(path)
        assert log.path == str(p)
        assert list(log.frames) == list(by_str.frames)
        for n in log.frames:
            assert same_bits(log.frames[n], by_str.frames[n])
        assert analyze(path).to_dict() == analyze(str(p)).to_dict()
    with pytest.raises(TypeError):
        read_log(12)
    with pytest.raises(TypeError):
        read_log(p, channel=None)


def test_to_pandas(logs):
    pandas = pytest.importorskip("pandas")
    log = read_log(logs["f16"])
    df = log.to_pandas()
    assert isinstance(df, pandas.DataFrame)
    assert list(df.columns) == log.columns and len(df) == log.frame_count
    assert df["wall_time_ns"].dtype == np.int64 and df["overrun"].dtype == np.bool_
    assert same_bits(df["alpha_raw"].to_numpy(), log.frames["alpha_raw"])


def test_the_package_exports_them():
    for name in ("read_log", "analyze", "Log", "Analysis"):
        assert getattr(hybridsim, name) is getattr(_log, name), name
        assert name in hybridsim.__all__, name


# ---- the generated message types ----

SYNC = 0xEDA1DA01


def events(path):
    """The LCM log's events, read here from the format (lcm's eventlog.c): each is the
    sync word 0xEDA1DA01, int64 event number, int64 timestamp (us), int32 channel length,
    int32 data length, the channel, the data; big-endian."""
    data = pathlib.Path(path).read_bytes()
    o = 0
    out = []
    while o < len(data):
        sync, number, timestamp, clen, dlen = struct.unpack_from(">IqqII", data, o)
        assert sync == SYNC, f"byte {o}"
        o += 28
        channel = data[o:o + clen].decode()
        o += clen
        out.append((number, timestamp, channel, data[o:o + dlen]))
        o += dlen
    return out


def write_events(path, evs):
    with open(path, "wb") as f:
        for number, timestamp, channel, data in evs:
            c = channel.encode()
            f.write(struct.pack(">IqqII", SYNC, number, timestamp, len(c), len(data)) + c + data)


def decoded_frames(path, prefix):
    """{seq: the CSV row of the frame, as decoded by lcmtypes} and the run messages."""
    rows, runs = {}, []
    for _, _, channel, data in events(path):
        if channel == prefix + "_FRAME":
            m = lcmtypes.frame_t.decode(data)
            batch = [(m.seq, m.frame, m.t, m.wall_time_ns, m.wake_latency_us, m.compute_us, m.overrun,
                      m.state, m.raw, m.adc, m.updated, m.function_value, m.dac)]
        elif channel == prefix + "_FRAMES":
            m = lcmtypes.frame_batch_t.decode(data)
            assert m.count == len(m.seq)
            batch = [(m.seq[i], m.frame[i], m.t[i], m.wall_time_ns[i], m.wake_latency_us[i], m.compute_us[i],
                      m.overrun[i], m.state[i], m.raw[i], m.adc[i], m.updated[i], m.function_value[i], m.dac[i])
                     for i in range(m.count)]
        elif channel == prefix + "_RUN":
            runs.append(lcmtypes.run_t.decode(data))
            continue
        else:
            continue
        for seq, frame, t, wall, wake, comp, overrun, state, raw, adc, upd, fn, dac in batch:
            per_channel = [v for k in range(len(raw)) for v in (raw[k], adc[k], upd[k])]
            rows[seq] = [frame, t, *state, *per_channel, *fn, *dac, seq, wall, wake, comp, int(overrun)]
    return rows, runs


def same_value(a, b):
    if isinstance(a, float) and isinstance(b, float):
        return struct.pack(">d", a) == struct.pack(">d", b) or (math.isnan(a) and math.isnan(b))
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("name", ["batch", "single", "f16", "two_modes", "dac_named"])
def test_lcmtypes_decode_the_log_as_read_log_reads_it(logs, name):
    prefix = CHANNELS.get(name, "HYBRIDSIM")
    log = read_log(logs[name], channel=prefix)
    rows, runs = decoded_frames(logs[name], prefix)
    assert "lcm" not in sys.modules  # struct alone
    assert sorted(rows) == log.frames["seq"].tolist()
    for k, key in enumerate(log.frames):
        expected = np.array([rows[s][k] for s in sorted(rows)], dtype=log.frames[key].dtype)
        assert same_bits(log.frames[key], expected), key
    # Every field of the run messages.
    assert len(runs) == log.run_messages
    for got, m in ((log.first_run, runs[0]), (log.last_run, runs[-1])):
        assert set(got) == set(lcmtypes.run_t.__slots__)
        for field in lcmtypes.run_t.__slots__:
            assert same_value(got[field], getattr(m, field)), field


def test_lcmtypes_regenerate_to_the_checked_in_files(tmp_path):
    if not shutil.which("lcm-gen"):
        pytest.skip("lcm-gen not installed (Debian liblcm-bin): the generated types are not checked")
    from hybridsim.lcmtypes import _generated

    version = subprocess.run(["lcm-gen", "--version"], capture_output=True, text=True).stdout.split()[-1]
    if version != _generated.LCM_GEN_VERSION:
        pytest.skip(f"the checked-in types are lcm-gen {_generated.LCM_GEN_VERSION}'s, this is lcm-gen "
                    f"{version}: run tools/gen-python-lcm to regenerate them")
    out = tmp_path / "lcmtypes"
    p = subprocess.run([str(SOURCE / "tools" / "gen-python-lcm"), str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    checked_in = SOURCE / "python" / "hybridsim" / "lcmtypes"
    names = sorted(f.name for f in checked_in.glob("*.py"))
    assert sorted(f.name for f in out.glob("*.py")) == names
    assert [f"lcm/{pathlib.Path(f).name}" for f in sorted((SOURCE / "lcm").glob("*.lcm"))] == _generated.SOURCES
    match, mismatch, errors = filecmp.cmpfiles(checked_in, out, names, shallow=False)
    assert not mismatch and not errors, f"differ from lcm-gen's: {mismatch + errors} (run tools/gen-python-lcm)"
    # And the package the tests import is those files (the build copies them).
    built = pathlib.Path(lcmtypes.__file__).parent
    match, mismatch, errors = filecmp.cmpfiles(checked_in, built, names, shallow=False)
    assert not mismatch and not errors, f"{built}: {mismatch + errors} not the checked-in files"
