"""The GIL is released during calls (another Python thread keeps running)
and Ctrl-C (KeyboardInterrupt) interrupts a long call."""

from __future__ import annotations

import _thread
import threading
import time

import pytest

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


def test_call_does_not_block_other_threads():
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
    assert ticks >= 50, f"only {ticks} iterations of the other thread during the call"


def test_session_call_releases_gil():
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
    assert ticks >= 50, f"only {ticks} iterations of the other thread during the call"


STUDY = """
model = "martins1998"
[params]
F0 = 1600.0
L0 = 0.05
[protocol]
duration = 0.5
dt = 0.001
[protocol.length]
kind = "constant"
value = 1.0
relative = true
[protocol.excitation]
kind = "pulse"
high = 1.0
t_on = 0.1
t_off = 0.15
[montecarlo]
samples = 10000000
seed = 1
chunk = 512
[distributions]
F0 = { dist = "normal", rel_sd = 0.1 }
"""


def test_ctrl_c_interrupts_a_long_call():
    # 10 million muscles would take hours on cpu-f64; Ctrl-C 0.5 s in must
    # stop it after the current chunk of 512 and raise KeyboardInterrupt
    timer = threading.Timer(0.5, _thread.interrupt_main)
    t0 = time.monotonic()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        hb.montecarlo(STUDY, backend="cpu-f64")
    elapsed = time.monotonic() - t0
    timer.cancel()
    # not a speed figure: the uninterrupted call would last hours
    assert elapsed < 120.0, elapsed
