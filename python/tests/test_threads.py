"""Ctrl-C (KeyboardInterrupt) interrupts a long call. (That the GIL is
released during calls is measured by python/benches/bench_threads.py: it
counts another thread's loop iterations, a timing, so it is not a test.)"""

from __future__ import annotations

import _thread
import threading

import pytest

import hillbatch as hb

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
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        hb.montecarlo(STUDY, backend="cpu-f64")
    timer.cancel()
