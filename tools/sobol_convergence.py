"""Convergence of the mean peak force with N for random, Latin hypercube and
scrambled Sobol' sampling (issue 27), on W1 with martins1998.

    .venv/bin/python tools/sobol_convergence.py [--backend cpu-f32] [--reps 5] [--out docs/convergence_w1]

The study is examples/sobol_w1.toml without its [montecarlo.sobol] table:
martins1998, four parameters uniform within ±20 % (W1's spread), held at L0,
excitation 1 on [0.1, 0.3) s, 1 ms steps. The run is cut at 0.4 s
(`--duration`): the force peaks before 0.4 s, and the script checks this on
the reference population (the peak of a 1 s run equals the 0.4 s peak
exactly for the first 4096 muscles).

The reference mean comes from 2^22 scrambled Sobol' points (seed 999). For
each design and N = 2^7 … 2^20, the error is the root mean square, over
`--reps` seeds, of (mean peak force − reference) / reference. The fitted
slope is that of log10(error) against log10(N), by least squares. Writes
<out>.png and <out>.txt (the table), and prints the table.
"""

from __future__ import annotations

import argparse
import re
import sys
import time
from pathlib import Path

import numpy as np

import hillbatch as hb

ROOT = Path(__file__).resolve().parents[1]


def study(design: str, duration: float) -> str:
    text = (ROOT / "examples" / "sobol_w1.toml").read_text()
    # drop [montecarlo.sobol] and its keys: a plain study of the design
    text = re.sub(r"(?ms)^\[montecarlo\.sobol\]$.*?(?=^\[)", "", text)
    text = text.replace('sampling = "sobol"', f'sampling = "{design}"')
    text = text.replace("duration = 1.0", f"duration = {duration}")
    # no trajectories needed: the peak force is a summary
    text = text.replace('channels = ["force"]', "channels = []")
    return text


def mean_peak(design: str, n: int, seed: int, backend: str, duration: float) -> float:
    r = hb.montecarlo(study(design, duration), samples=n, seed=seed, backend=backend)
    assert r.n_ok == n, f"{design} N={n}: {r.n_ok} ok"
    return float(r.summaries["peak_force"]["mean"][0])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--backend", default="cpu-f32")
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--duration", type=float, default=0.4)
    ap.add_argument("--max-log2", type=int, default=20)
    ap.add_argument("--out", default=str(ROOT / "docs" / "convergence_w1"))
    a = ap.parse_args()
    t0 = time.time()

    # the cut at --duration keeps every peak: compare with the 1 s run
    short = hb.montecarlo(study("sobol", a.duration), samples=4096, seed=999, backend=a.backend)
    full = hb.montecarlo(study("sobol", 1.0), samples=4096, seed=999, backend=a.backend)
    ps, pf = short.summaries["peak_force"], full.summaries["peak_force"]
    assert ps["max"][0] == pf["max"][0] and ps["mean"][0] == pf["mean"][0], (ps, pf)

    ref = mean_peak("sobol", 1 << 22, 999, a.backend, a.duration)
    print(f"reference mean peak force (2^22 Sobol' points): {ref:.9f} N  [{time.time() - t0:.0f} s]", flush=True)
    ns = [1 << k for k in range(7, a.max_log2 + 1, 1)]
    designs = ["random", "latin-hypercube", "sobol"]
    err = {d: [] for d in designs}
    for d in designs:
        for n in ns:
            e = [(mean_peak(d, n, 1 + s, a.backend, a.duration) - ref) / ref for s in range(a.reps)]
            err[d].append(float(np.sqrt(np.mean(np.square(e)))))
            print(f"{d:16s} N={n:8d} rms rel error {err[d][-1]:.3e}  [{time.time() - t0:.0f} s]", flush=True)
    slopes = {d: float(np.polyfit(np.log10(ns), np.log10(err[d]), 1)[0]) for d in designs}

    lines = [
        f"W1 (martins1998, 4 parameters uniform ±20 %, {a.duration} s), backend {a.backend}, "
        f"{a.reps} seeds per point, reference 2^22 Sobol' points = {ref:.9f} N",
        "| N | " + " | ".join(designs) + " |",
        "|---|" + "---|" * len(designs),
    ]
    for k, n in enumerate(ns):
        lines.append(f"| {n} | " + " | ".join(f"{err[d][k]:.2e}" for d in designs) + " |")
    lines.append("| fitted slope | " + " | ".join(f"{slopes[d]:.2f}" for d in designs) + " |")
    table = "\n".join(lines)
    print(table)
    Path(a.out + ".txt").write_text(table + "\n")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.5))
    for d, mk in zip(designs, "osd"):
        ax.loglog(ns, err[d], mk + "-", label=f"{d} (slope {slopes[d]:.2f})")
    ax.loglog(ns, err["random"][0] * (np.array(ns) / ns[0]) ** -0.5, "k:", lw=1, label="N^-1/2")
    ax.loglog(ns, err["sobol"][0] * (np.array(ns) / ns[0]) ** -1.0, "k--", lw=1, label="N^-1")
    ax.set_xlabel("N (muscles)")
    ax.set_ylabel("rms relative error of the mean peak force")
    ax.set_title(f"W1, martins1998: error of the mean peak force ({a.reps} seeds)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out + ".png", dpi=110)
    print(f"wrote {a.out}.png and {a.out}.txt [{time.time() - t0:.0f} s]")


if __name__ == "__main__":
    sys.exit(main())
