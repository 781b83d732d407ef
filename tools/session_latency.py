"""Session latency (issue 25, item 6): the median wall time of one
`Session.evaluate` call (timed inside the extension, no Python in the loop)
for martins1998 and millard2012, at B = 1 and B = 1024, without and with
gradients, on cpu-f64 and gpu. Workload: 200 steps of 1 ms (the model's
default integrator and substeps), a sine stretch of 3 % about the
reference length under an excitation pulse on [0.05 s, 0.15 s), SSE against
0.8 x the default muscle's force; varied: the force and length parameters.
A gradient the backend has not is printed as "-".

    python tools/session_latency.py [--budget SECONDS] [--steps N]
"""

from __future__ import annotations

import argparse
import os
import statistics

import numpy as np

os.environ.setdefault("XDG_RUNTIME_DIR", f"/tmp/hillbatch-xdg-{os.getuid()}")
os.makedirs(os.environ["XDG_RUNTIME_DIR"], mode=0o700, exist_ok=True)

import hillbatch as hb  # noqa: E402


def spec(model: str, steps: int) -> dict:
    return {
        "model": model,
        "protocol": {
            "duration": steps * 1e-3,
            "dt": 1e-3,
            "length": {"kind": "sine", "offset": 1.0, "amplitude": 0.03, "frequency": 2.0, "relative": True},
            "excitation": {"kind": "pulse", "low": 0.0, "high": 1.0, "t_on": 0.05, "t_off": 0.15},
        },
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--budget", type=float, default=2.0, help="seconds per cell")
    ap.add_argument("--steps", type=int, default=200)
    a = ap.parse_args()
    fmt = lambda t: "-" if t is None else (f"{t * 1e6:.0f} µs" if t < 1e-2 else f"{t * 1e3:.1f} ms")  # noqa: E731
    print("| model | B | backend | evaluate | evaluate with gradient |")
    print("|---|---|---|---|---|")
    for model in ["martins1998", "millard2012"]:
        info = hb.model_info(model)
        names = [info["force_param"], info["length_param"]]
        d = {p["name"]: p["default"] for p in info["params"]}
        s0 = spec(model, a.steps)
        s0["protocol"]["record"] = {"channels": ["force"], "every": 1}
        y = 0.8 * hb.run({**s0, "muscles": 1}, backend="cpu-f64").trajectories["force"][:, 0]
        for b in (1, 1024):
            x = np.array([d[n] for n in names])[None, :] * np.linspace(0.95, 1.05, b)[:, None]
            flat = x.reshape(-1).tolist()
            for backend in ("cpu-f64", "gpu"):
                s = hb.Session(spec(model, a.steps), names, batch=b, target=y, backend=backend)
                cells = []
                for grad in (False, True):
                    if grad and not s.has_gradient:
                        cells.append(None)
                        continue
                    one = s._s._rust_seconds_per_call(flat, 1, grad)  # warm up, and a first size
                    reps = max(3, min(200, int(a.budget / max(one, 1e-6))))
                    cells.append(statistics.median(s._s._rust_seconds_per_call(flat, 1, grad) for _ in range(reps)))
                print(f"| {model} | {b} | {s.backend} | {fmt(cells[0])} | {fmt(cells[1])} |", flush=True)


if __name__ == "__main__":
    main()
