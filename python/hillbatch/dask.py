"""Monte Carlo studies across a Dask cluster.

:func:`montecarlo` cuts a study into ``shards`` disjoint index ranges (the
same ranges as ``hillbatch montecarlo --shard k/n``), submits one task per
shard to a ``distributed.Client`` (each task calls the compiled binding in
its worker, with the GIL released), gathers the shards' states and merges
them: the result equals a single-process run (identical counts and
quantiles when every shard runs on the same backend, moments to round-off).

Locally::

    from distributed import Client, LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1) as cluster, Client(cluster) as client:
        res = hillbatch.dask.montecarlo("examples/gastrocnemius_mc.toml", client, shards=8)

On an HPC cluster (Slurm), with ``dask_jobqueue``::

    from dask_jobqueue import SLURMCluster
    cluster = SLURMCluster(cores=8, memory="16GB", walltime="01:00:00")
    cluster.scale(jobs=16)
    res = hillbatch.dask.montecarlo(study, Client(cluster), shards=64)

dask[distributed] is an optional dependency (``pip install hillbatch[dask]``).
"""

from __future__ import annotations

import os
from typing import Any, Optional

from . import MonteCarloResult, SpecLike, _hb, merge, spec_source

__all__ = ["montecarlo", "run_shard"]


def run_shard(
    study_toml: str,
    k: int,
    n: int,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    chunk: Optional[int] = None,
    backend: str = "auto",
) -> str:
    """One shard ``k`` of ``n`` of a study given as TOML text; returns its
    state (``state.bin`` bytes). This is the task each worker runs."""
    return _hb.montecarlo_state(study_toml, False, samples, seed, (k, n), chunk, backend)


def montecarlo(
    study: SpecLike,
    client: Any,
    shards: int,
    *,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    chunk: Optional[int] = None,
    backend: str = "auto",
) -> MonteCarloResult:
    """Runs ``study`` (path, TOML text or dict; a path is read here, so the
    workers need not see the file) as ``shards`` tasks on ``client``'s
    cluster and returns the merged statistics (see the module docs; the
    keyword arguments are those of :func:`hillbatch.montecarlo`)."""
    if int(shards) < 1:
        raise ValueError("`shards`: must be at least 1")
    src, is_path = spec_source(study)
    if is_path:
        with open(os.fspath(src), encoding="utf-8") as f:
            src = f.read()
    futures = [
        client.submit(run_shard, src, k, int(shards), samples, seed, chunk, backend, pure=False)
        for k in range(int(shards))
    ]
    states = client.gather(futures)
    return merge(states)
