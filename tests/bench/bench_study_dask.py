#!/usr/bin/env python3
"""hybridsim.study on dask.distributed: the throughput of a 400-case study on a LocalCluster
of 2 worker processes against 1 (one thread each), side by side in one run, and the
overhead per case (a study of cases that compute almost nothing, on 1 worker).

Each case is a run of the F-16 loop (docs/examples/f16-pitch.json) held at its own speed V
and trimmed there, 10 ms frames for 10 s of flight, frames not returned. The two cluster
sizes are timed alternately, best of --repeat, so that a change in the machine's load
falls on both.

The cluster listens on TCP: run it inside a private network namespace (the script refuses
otherwise):
  PYTHONPATH=build/release/python tools/netns-run /usr/bin/python3 tests/bench/bench_study_dask.py
"""
import argparse
import os
import pathlib
import sys
import time

import hybridsim

SOURCE = pathlib.Path(__file__).resolve().parents[2]


def private_network():
    with open("/proc/net/dev") as f:
        return [line.split(":")[0].strip() for line in f.readlines()[2:]] == ["lo"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cases", type=int, default=400)
    ap.add_argument("--duration", default="10s", help="simulated time of each case's run")
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    if not private_network():
        sys.exit("bench_study_dask: the cluster listens on TCP: run this under tools/netns-run")
    from distributed import Client, LocalCluster

    loop = hybridsim.Loop.from_file(SOURCE / "docs" / "examples" / "f16-pitch.json")
    cases = [{"command": "run", "loop": loop, "frame": "10ms", "duration": a.duration, "frames": False,
              "mode": 2, "hold": {"V": 400 + 400 * i / a.cases}} for i in range(a.cases)]
    light = [{"command": "theory", "aT": 0.1} for _ in range(a.cases)]

    t0 = time.perf_counter()
    for c in cases[:20]:
        hybridsim.run(c["loop"], **{k: v for k, v in c.items() if k not in ("command", "loop")})
    serial_case = (time.perf_counter() - t0) / 20

    clusters = {}
    for n in (1, 2):
        cl = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address="127.0.0.1:0", worker_dashboard_address="127.0.0.1:0")
        clusters[n] = (cl, Client(cl))
    try:
        for n, (_, c) in clusters.items():
            hybridsim.study(cases[:4 * n], c)  # imports and the loop's arrival, not timed
        best = {1: float("inf"), 2: float("inf")}
        light_best = float("inf")
        for _ in range(a.repeat):
            for n, (_, c) in clusters.items():
                t = time.perf_counter()
                out = hybridsim.study(cases, c)
                best[n] = min(best[n], time.perf_counter() - t)
                assert len(out) == a.cases and all(r.ok for r in out)
            t = time.perf_counter()
            hybridsim.study(light, clusters[1][1])
            light_best = min(light_best, time.perf_counter() - t)
    finally:
        for cl, c in clusters.values():
            c.close()
            cl.close()
    theory_us = 1e6 * min(_time(lambda: hybridsim.theory(aT=0.1)) for _ in range(3))
    print(f"{a.cases} cases (F-16 run held at V, 10 ms frames, {a.duration}; {os.cpu_count()} cores; "
          f"load average {os.getloadavg()[0]:.1f})")
    print(f"  one case called directly: {serial_case * 1e3:.1f} ms")
    for n in (1, 2):
        print(f"  LocalCluster, {n} worker process{'es' if n > 1 else ''}: {best[n]:.2f} s "
              f"({a.cases / best[n]:.1f} cases/s)")
    print(f"  2 workers against 1: {best[1] / best[2]:.2f}x the throughput")
    per_case = light_best / a.cases - theory_us * 1e-6
    print(f"  overhead per case (1 worker, {a.cases} theory(aT=0.1) cases of {theory_us:.0f} us each): "
          f"{per_case * 1e3:.2f} ms")


def _time(fn, n=200):
    t = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - t) / n


if __name__ == "__main__":
    main()
