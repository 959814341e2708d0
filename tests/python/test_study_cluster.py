"""hybridsim.study on a dask.distributed LocalCluster of two worker processes, on 127.0.0.1
inside a private network namespace (ctest's Python.Studies runs this file under
tools/netns-run; elsewhere it is skipped): the same figures as the plain functions called
one by one, to the bit; each loop sent once per worker; a worker killed mid-study loses and
duplicates no case; bad cases named by their index."""
import json
import os
import pathlib
import signal
import threading
import time

import pytest

import hybridsim

SOURCE = pathlib.Path(os.environ.get("HYBRIDSIM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
F16 = SOURCE / "docs" / "examples" / "f16-pitch.json"


def _interfaces():
    with open("/proc/net/dev") as f:
        return [line.split(":")[0].strip() for line in f.readlines()[2:]]


if _interfaces() != ["lo"]:
    pytest.skip("a dask cluster listens on TCP: these tests run only in a private network namespace whose one "
                "interface is the loopback (ctest runs them as Python.Studies, under tools/netns-run)",
                allow_module_level=True)

distributed = pytest.importorskip("distributed", reason="needs Debian's python3-distributed")

from study_results import doc  # noqa: E402  (tests/python is on sys.path under pytest)


def plain(case):
    kw = {k: v for k, v in case.items() if k != "command"}
    return getattr(hybridsim, case["command"])(kw.pop("loop", None), **kw)


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                       dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0",
                                       local_directory=str(tmp_path_factory.mktemp("dask")))
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def listening():
    """(address, port) of every listening TCP socket in this network namespace."""
    out = []
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        with open(table) as f:
            for line in f.readlines()[1:]:
                local, state = line.split()[1], line.split()[3]
                if state == "0A":  # LISTEN
                    addr, port = local.split(":")
                    out.append((addr, int(port, 16)))
    return out


LOOPBACK = ("0100007F", "00000000000000000000000001000000")  # 127.0.0.1, ::1 as /proc shows them


def test_the_cluster_listens_on_the_loopback_only(client):
    assert client.scheduler.address.startswith("tcp://127.0.0.1:")
    assert all(w.startswith("tcp://127.0.0.1:") for w in client.scheduler_info()["workers"])
    sockets = listening()
    assert sockets and all(addr in LOOPBACK for addr, _ in sockets), sockets


def test_study_on_the_cluster_gives_the_plain_calls_results_to_the_bit(client):
    cases = [{"command": "theory", "loop": str(F16), "frame": f"{f}ms", "update": True} for f in (5, 10, 20)]
    cases += [{"command": "run", "loop": str(F16), "frame": "10ms", "mode": 2, "duration": 3, "hold": {"V": v}}
              for v in (450, 550)]
    cases += [{"command": "run", "frame": "1.6ms", "noise": 1e-3, "seed": s, "adc_bits": 12} for s in (1, 2)]
    cases += [{"command": "require", "loop": str(F16), "mode": 2, "mechanisms": "none"},
              {"command": "sweep", "zeta": [0.1, 0.2], "aT": 0.1, "measure": False}]
    got = hybridsim.study(cases, client)
    assert len(got) == len(cases)
    for case, r in zip(cases, got):
        assert doc(r) == doc(plain(case)), case
    assert (got[3].frames["alpha"] == plain(cases[3]).frames["alpha"]).all()
    # and the same as on this machine's threads
    assert [doc(r) for r in hybridsim.study(cases)] == [doc(r) for r in got]


def test_each_loop_is_sent_once_per_worker(client):
    def rebuilds():
        import hybridsim._portable as p

        return p.REBUILDS

    before = client.run(rebuilds)
    cases = [{"command": "run", "loop": str(F16), "frame": "10ms", "duration": 1, "frames": False,
              "hold": {"V": 400 + 10 * i}} for i in range(16)]
    hybridsim.study(cases, client)
    made = {w: n - before[w] for w, n in client.run(rebuilds).items()}
    assert all(n <= 1 for n in made.values()), made  # 16 cases, at most one copy of the loop each
    assert sum(made.values()) >= 1


def test_a_worker_killed_mid_study_loses_and_duplicates_no_case(client):
    cases = [{"command": "run", "loop": str(F16), "frame": "10ms", "duration": 2, "frames": False,
              "hold": {"V": 400 + 5 * i}} for i in range(24)]
    expected = [doc(plain(c)) for c in cases]
    out = {}
    t = threading.Thread(target=lambda: out.setdefault("r", hybridsim.study(cases, client)))
    pids = client.run(os.getpid)
    t.start()
    victim = None
    deadline = time.monotonic() + 60
    while victim is None and time.monotonic() < deadline:
        busy = {w: ks for w, ks in client.processing().items() if any("hybridsim-case" in str(k) for k in ks)}
        done = sum(1 for k in client.who_has() if "hybridsim-case" in str(k))
        if busy and done >= 2:
            victim = next(iter(busy))
        else:
            time.sleep(0.05)
    assert victim is not None, "the study never had a case running"
    os.kill(pids[victim], signal.SIGKILL)
    t.join(120)
    assert not t.is_alive()
    assert [doc(r) for r in out["r"]] == expected  # every case once, in order, as computed serially
    client.wait_for_workers(2, timeout=60)  # the nanny brings the worker back
    assert pids[victim] not in client.run(os.getpid).values()


def test_bad_cases_through_the_cluster_name_the_case(client):
    with pytest.raises(hybridsim.InputError, match=r"^cases\[1\] \(run\): frame: 'abc' is not a number"):
        hybridsim.study([{"command": "theory"}, {"command": "run", "frame": "abc"}], client)
    with pytest.raises(hybridsim.InputError, match=r"^cases\[0\] \(run\): unknown keyword 'fram'"):
        hybridsim.study([{"command": "run", "fram": 0.01}], client)
    with pytest.raises(hybridsim.RunError, match=r"^cases\[0\] \(run\): diverged") as e:
        hybridsim.study([{"command": "run", "aT": 0.6}], client)
    assert e.value.result.measured.divergent


def test_require_map_and_monte_carlo_on_the_cluster_match_threads(client):
    op = {"V": [450, 150, 650]}
    on_cluster = hybridsim.require_map(str(F16), op=op, mode=2, mechanisms="none,analog", client=client)
    assert on_cluster.to_dict() == hybridsim.require_map(str(F16), op=op, mode=2, mechanisms="none,analog").to_dict()
    assert [f.V for f in on_cluster.failures] == [150]
    kw = dict(frame="1.6ms", noise=2e-3, duration=3)
    assert (hybridsim.monte_carlo(seeds=4, client=client, **kw).to_dict()
            == hybridsim.monte_carlo(seeds=4, **kw).to_dict())


def test_the_documents_cluster_examples(client, tmp_path, monkeypatch):
    import test_docs

    blocks = [(line, text) for line, text, skip in test_docs.python_blocks("docs/studies.md")
              if skip and skip.startswith("cluster:")]
    assert blocks, "docs/studies.md has no cluster example"
    for d in test_docs.LINKED:
        (tmp_path / d).symlink_to(SOURCE / d, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    for line, text in blocks:
        test_docs.run_doctest(f"docs/studies.md:{line}", text, line)
    assert (tmp_path / "studies-f16.svg").stat().st_size > 0


def test_a_scheduler_and_a_worker_started_as_the_document_says(tmp_path):
    """`dask scheduler` and `dask worker` (docs/studies.md), reached by the scheduler's address."""
    import shutil
    import subprocess
    import sys

    if shutil.which("dask") is None:
        pytest.skip("no dask command (Debian's python3-distributed installs it)")
    file = tmp_path / "scheduler.json"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    sched = subprocess.Popen(["dask", "scheduler", "--host", "127.0.0.1", "--port", "0",
                              "--dashboard-address", "127.0.0.1:0",
                                     "--scheduler-file", str(file)], env=env, cwd=tmp_path,
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    worker = None
    try:
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        time.sleep(0.2)
        address = json.loads(file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        worker = subprocess.Popen(["dask", "worker", address, "--nworkers", "1",
                                   "--nthreads", "1", "--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0"],
                                  env=env, cwd=tmp_path,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with distributed.Client(address) as c:
            c.wait_for_workers(1, timeout=60)
        cases = [{"command": "theory", "loop": str(F16), "frame": "10ms", "hold": {"V": v}} for v in (450, 750)]
        got = hybridsim.study(cases, address)
        assert [doc(r) for r in got] == [doc(plain(c)) for c in cases]
        sockets = listening()
        assert sockets and all(addr in LOOPBACK for addr, _ in sockets), sockets
    finally:
        for p in (worker, sched):
            if p is not None:
                p.terminate()
                p.wait(30)
