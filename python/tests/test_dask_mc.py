"""Monte Carlo from Python: shards merge to the single-process run, and the
Dask run on a LocalCluster with 2 workers equals it too."""

from __future__ import annotations

import numpy as np
import pytest

import hillbatch as hb

N = 3000


def study(root):
    return root / "examples" / "gastrocnemius_mc.toml"


def assert_same_stats(a: hb.MonteCarloResult, b: hb.MonteCarloResult) -> None:
    assert (a.n_done, a.n_ok, a.n_invalid, a.n_diverged) == (b.n_done, b.n_ok, b.n_invalid, b.n_diverged)
    for group in ("channels", "summaries"):
        ga, gb = getattr(a, group), getattr(b, group)
        assert list(ga) == list(gb)
        for name in ga:
            sa, sb = ga[name], gb[name]
            # counts and quantiles (histograms) are exact
            np.testing.assert_array_equal(sa["count"], sb["count"], err_msg=f"{group}.{name}.count")
            np.testing.assert_array_equal(sa["quantiles"], sb["quantiles"], err_msg=f"{group}.{name}.quantiles")
            np.testing.assert_array_equal(sa["min"], sb["min"], err_msg=f"{group}.{name}.min")
            np.testing.assert_array_equal(sa["max"], sb["max"], err_msg=f"{group}.{name}.max")
            # moments merge pairwise: equal to round-off
            np.testing.assert_allclose(sa["mean"], sb["mean"], rtol=1e-12, err_msg=f"{group}.{name}.mean")
            np.testing.assert_allclose(sa["sd"], sb["sd"], rtol=1e-9, atol=1e-9, err_msg=f"{group}.{name}.sd")
    np.testing.assert_allclose(a.src, b.src, rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(a.spearman, b.spearman)


@pytest.fixture(scope="module")
def single(root):
    return hb.montecarlo(study(root), samples=N, backend="cpu-f64")


def test_single_shapes(single):
    r = single
    assert r.n_done == N and r.samples == N and r.backend == "cpu-f64"
    nrec = len(r.time)
    assert nrec == 101  # 0.5 s, a record every 5 ms, t = 0 included
    q = len(r.levels)
    f = r.channels["force"]
    assert f["mean"].shape == (nrec,) and f["quantiles"].shape == (q, nrec)
    assert f["count"].dtype == np.uint64
    assert r.summaries["peak_force"]["quantiles"].shape == (q, 1)
    assert r.src.shape == (4, len(r.params)) == r.spearman.shape
    df = r.to_pandas()
    assert list(df.index) == ["peak_force", "time_of_peak", "impulse", "final_force"]
    assert r.channel_to_pandas("force").shape[0] == nrec


def test_shards_merge_to_single(root, single):
    parts = [hb.montecarlo(study(root), samples=N, shard=(k, 3), backend="cpu-f64") for k in range(3)]
    assert sum(p.n_done for p in parts) == N
    merged = hb.merge(parts)
    assert_same_stats(merged, single)
    # states (state.bin bytes) merge the same way
    assert_same_stats(hb.merge([p.state for p in parts]), single)


def test_dask_localcluster_equals_single(root, single):
    distributed = pytest.importorskip("distributed")  # in the test requirements; CI installs it
    import hillbatch.dask as hbdask

    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        res = hbdask.montecarlo(study(root), client, shards=4, samples=N, backend="cpu-f64")
    assert_same_stats(res, single)
