#!/usr/bin/env python3
"""The Python module's overheads, each measured side by side with its reference in one run:

1. theory(aT=0.1, update=True) from Python against the same library calls from C++
   (bench_study's BM_TheoryDocument, run from here): the difference per call.
2. run() of 1e6 exact frames returning them as numpy arrays against the same run writing
   them to a CSV file instead (csv=..., frames=False): the ratio.
3. Two Python threads each doing one run against one thread doing one: the ratio (the
   engine releases the GIL; 2 on one core, 1 on two).

Usage (the build tree's module and benchmark):
  PYTHONPATH=build/release/python python3 tests/bench/bench_python.py [--bench-study build/release/tests/bench/bench_study]
"""
import argparse
import json
import os
import subprocess
import tempfile
import threading
import time

import hybridsim


def best(fn, repeat=5):
    out = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return min(out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bench-study", default=os.path.join("build", "release", "tests", "bench", "bench_study"))
    ap.add_argument("--frames", type=int, default=1_000_000)
    a = ap.parse_args()

    # 1. theory: Python call vs C++ call
    n = 2000
    hybridsim.theory(aT=0.1, update=True)
    def calls():
        for _ in range(n):
            hybridsim.theory(aT=0.1, update=True)  # each result dropped, as a loop over cases does

    py_us = best(calls) / n * 1e6
    p = subprocess.run([a.bench_study, "--benchmark_filter=BM_TheoryDocument", "--benchmark_format=json",
                        "--benchmark_repetitions=5", "--benchmark_report_aggregates_only=true"],
                       capture_output=True, text=True, check=True)
    runs = json.loads(p.stdout)["benchmarks"]
    cpp_us = min(b["real_time"] for b in runs if b.get("aggregate_name") in ("mean", "median", "min"))
    print(f"theory(aT=0.1, update=True): Python {py_us:.1f} us/call, C++ {cpp_us:.1f} us/call, "
          f"overhead {py_us - cpp_us:.1f} us")

    # 2. run of 1e6 exact frames: frames in memory vs CSV
    T = 1e-3
    kw = dict(frame=T, duration=a.frames * T + T / 2, integrator="exact")
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "frames.csv")
        mem = best(lambda: hybridsim.run(**kw), repeat=3)
        csv = best(lambda: hybridsim.run(**kw, frames=False, csv=path), repeat=3)
        none = best(lambda: hybridsim.run(**kw, frames=False), repeat=3)
    print(f"run of {a.frames} exact frames: frames as numpy {mem:.3f} s, to CSV {csv:.3f} s "
          f"(ratio {mem / csv:.2f}), neither {none:.3f} s")

    # 3. two threads vs one
    kw = dict(frame="0.1ms", duration="2000s", integrator="exact", frames=False)
    one = best(lambda: hybridsim.run(**kw), repeat=3)

    def two():
        ts = [threading.Thread(target=hybridsim.run, kwargs=kw) for _ in range(2)]
        for t in ts:
            t.start()
        for t in ts:
            t.join()

    both = best(two, repeat=3)
    print(f"runs of 2e7 frames: one thread {one:.3f} s, two threads at once {both:.3f} s "
          f"(ratio {both / one:.2f}; {os.cpu_count()} cores)")


if __name__ == "__main__":
    main()
