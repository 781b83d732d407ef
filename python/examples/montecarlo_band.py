"""A Monte Carlo study from Python: examples/gastrocnemius_mc.toml (martins1998
twitches with uncertain F0 and L0), its summary statistics as a pandas table,
the sensitivity coefficients, and a matplotlib band plot of the force
(5-95 % band and median over time).

    python python/examples/montecarlo_band.py [--samples N] [--backend auto] [--out band.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

import hillbatch as hb  # noqa: E402

STUDY = Path(__file__).resolve().parents[2] / "examples" / "gastrocnemius_mc.toml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=20000)
    ap.add_argument("--backend", default="auto")
    ap.add_argument("--out", default="mc_band.png")
    a = ap.parse_args()

    res = hb.montecarlo(STUDY, samples=a.samples, backend=a.backend)
    print(res)
    with pd.option_context("display.width", 120, "display.max_columns", 20):
        print(res.to_pandas())
        sens = pd.DataFrame(res.src, index=list(res.summaries), columns=res.params)
        print("standardised regression coefficients:")
        print(sens)

    force = res.channel_to_pandas("force")
    lo, mid, hi = (force[f"q{lv:g}"] for lv in res.levels[[0, len(res.levels) // 2, -1]])
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.fill_between(force.index, lo, hi, alpha=0.3, label=f"{res.levels[0]:.0%}-{res.levels[-1]:.0%}")
    ax.plot(force.index, mid, label="median")
    ax.plot(force.index, force["mean"], "--", label="mean")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.set_title(f"{res.model}: {res.n_done} muscles ({res.backend})")
    ax.legend()
    fig.tight_layout()
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
