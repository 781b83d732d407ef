"""Sobol' indices against SALib (1.6) on the same design and outputs.

The study (examples/sobol_w1.toml: martins1998 on W1, four uncertain
parameters) keeps every muscle in its Spearman subsample, so its own output
holds each muscle's sampled parameters and summaries; those outputs, in the
study's order, go to ``SALib.analyze.sobol.analyze``, whose S1 and ST (and
S2) must equal the study's streamed estimates to 1e-10. The matrices A, B,
A_B^(i) (and B_A^(i)) are checked to be Saltelli's as SALib expects them.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from SALib.analyze import sobol as salib_sobol

import hillbatch as hb

from conftest import ROOT

BASE = 512


def study(second_order: bool) -> str:
    text = (ROOT / "examples" / "sobol_w1.toml").read_text()
    text = text.replace("samples = 4096", f"samples = {BASE}\nsubsample = 1000000")
    return text.replace("# second_order = true", f"second_order = {str(second_order).lower()}")


@pytest.mark.parametrize("second_order", [False, True])
def test_indices_equal_salibs_on_the_same_outputs(second_order: bool) -> None:
    r = hb.montecarlo(study(second_order), backend="cpu-f64")
    assert r.sobol is not None
    d = len(r.params)
    assert d == 4
    g = 2 * d + 2 if second_order else d + 2
    assert r.samples == BASE * g
    assert r.n_ok == r.samples and r.sobol.groups_used == BASE
    # every muscle, in index order
    order = np.argsort(r.subsample_index)
    assert np.array_equal(r.subsample_index[order], np.arange(r.samples))
    vals = r.subsample[order]
    x = vals[:, :d].reshape(BASE, g, d)
    a, b = x[:, 0], x[:, -1]
    for i in range(d):
        want = a.copy()
        want[:, i] = b[:, i]
        assert np.array_equal(x[:, 1 + i], want), f"A_B^({i})"
        if second_order:
            want = b.copy()
            want[:, i] = a[:, i]
            assert np.array_equal(x[:, 1 + d + i], want), f"B_A^({i})"
    problem = {
        "num_vars": d,
        "names": r.params,
        "bounds": [[lo, hi] for lo, hi in zip(vals[:, :d].min(0), vals[:, :d].max(0))],
    }
    worst = 0.0
    for s, name in enumerate(r.sobol.summaries):
        y = vals[:, d + s]
        if np.ptp(y) == 0.0:
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            si = salib_sobol.analyze(problem, y, calc_second_order=second_order, num_resamples=20, seed=1)
        for key in ("S1", "ST"):
            got = getattr(r.sobol, key)[s]
            err = np.max(np.abs(got - si[key]))
            worst = max(worst, err)
            assert err <= 1e-10, f"{name} {key}: hillbatch {got}, SALib {si[key]}"
        if second_order:
            iu = np.triu_indices(d, 1)
            got = r.sobol.S2[s][iu]
            err = np.max(np.abs(got - si["S2"][iu]))
            worst = max(worst, err)
            assert err <= 1e-10, f"{name} S2: hillbatch {got}, SALib {si['S2'][iu]}"
        # SALib's intervals resample base samples, ours batches of them:
        # the same order of magnitude, not the same numbers
        # (a parameter without effect, e.g. L0 on an isometric muscle held
        # at its own L0, has ST = 0 and intervals of 0 in both)
        ours, theirs = r.sobol.ST_conf[s], np.asarray(si["ST_conf"])
        live = theirs > 1e-12
        ratio = ours[live] / theirs[live]
        assert np.all((ratio > 0.2) & (ratio < 5.0)), f"{name} ST_conf ratio {ratio}"
        assert np.all(ours[~live] <= 1e-12), f"{name} ST_conf {ours} where SALib's is {theirs}"
    print(f"largest |hillbatch - SALib| over S1, ST{', S2' if second_order else ''}: {worst:.2e}")


def test_sobol_results_read_as_tables() -> None:
    r = hb.montecarlo(study(False), samples=64, backend="cpu-f64")
    df = r.sobol.to_pandas()
    assert list(df.columns) == ["S1", "S1_conf", "ST", "ST_conf"]
    assert len(df) == 4 * len(r.params)
    tc = r.sobol.channel_to_pandas("force")
    assert tc.shape == (len(r.time), 4 * len(r.params))
    assert r.sobol.channels["force"]["ST"].shape == (len(r.time), len(r.params))
