"""Bench, not a test: the GIL is released during calls, so another Python
thread keeps running while hillbatch computes. The figure is a count of
loop iterations of the other thread (about one per millisecond of the call
when the GIL is released, about one when it is held), so it depends on the
machine's speed: it lives here, not in python/tests (no test is timed).

    python python/benches/bench_threads.py
"""

from __future__ import annotations

import threading
import time

import hillbatch as hb

# about a second of cpu-f64 work: 5 000 muscles x 500 steps x 4 substeps
LONG_RUN = {
    "model": "martins1998",
    "muscles": 5000,
    "protocol": {
        "duration": 0.5,
        "dt": 1e-3,
        "length": {"kind": "constant", "value": 1.0, "relative": True},
        "excitation": {"kind": "pulse", "high": 1.0, "t_on": 0.1, "t_off": 0.2},
    },
}


def bench_call_does_not_block_other_threads():
    done = threading.Event()
    out = {}

    def worker():
        out["r"] = hb.run(LONG_RUN, backend="cpu-f64")
        done.set()

    t = threading.Thread(target=worker)
    ticks = 0
    t.start()
    # while the worker's call runs, this thread keeps executing Python code
    while not done.is_set():
        time.sleep(0.001)
        ticks += 1
    t.join()
    assert out["r"].n == 5000
    # with the GIL held for the whole call this loop would run about once;
    # released, it runs about once per millisecond of the call
    return ticks


def bench_session_call_releases_gil():
    s = hb.Session(
        {"model": "martins1998", "protocol": LONG_RUN["protocol"]}, ["F0"], batch=2000, backend="cpu-f64"
    )
    import numpy as np

    x = np.full((2000, 1), 1000.0)
    done = threading.Event()
    t = threading.Thread(target=lambda: (s.evaluate(x), done.set()))
    ticks = 0
    t.start()
    while not done.is_set():
        time.sleep(0.001)
        ticks += 1
    t.join()
    return ticks


if __name__ == "__main__":
    for f in (bench_call_does_not_block_other_threads, bench_session_call_releases_gil):
        ticks = f()
        verdict = "released" if ticks >= 50 else "HELD?"
        print(f"{f.__name__}: {ticks} iterations of the other thread during the call (GIL {verdict})")
