"""hillbatch from Python: evaluate thousands to millions of Hill-type muscle
models at once (GPU via wgpu, f32; CPU reference in f64), numpy in and out.

Units are SI everywhere: lengths in m, times in s, forces in N, velocities
in m/s (positive when the muscle lengthens); excitation and activation lie
in [0, 1].

>>> import hillbatch as hb
>>> r = hb.run("examples/twitch.toml", backend="cpu-f64")    # doctest: +SKIP
>>> r.summaries["peak_force"].shape                          # doctest: +SKIP
(1000,)

A *spec* (for :func:`run`, :class:`Session`, :func:`montecarlo`) is any of

- a path to a TOML file (``str`` without ``=`` or a newline, or a
  :class:`os.PathLike`),
- TOML text,
- a ``dict`` with the same keys as the TOML file (nested dicts for tables,
  lists or 1-D numpy arrays for arrays).

Every long call releases the GIL while it runs (other Python threads keep
running) and Ctrl-C interrupts it with ``KeyboardInterrupt``. Bad input
raises ``ValueError`` with the same message the command line prints
(naming the muscle and the field); an unreadable file raises ``OSError``;
a GPU failure ``RuntimeError``.
"""

from __future__ import annotations

import json
import math
import re
import os
from dataclasses import dataclass, field
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ._simd import load as _load

# the widest copy of the extension this CPU runs (a wheel can carry several)
_hb, _ = _load()

__version__: str = _hb.__version__
#: The x86-64 level the loaded extension's CPU lanes were compiled for:
#: ``x86-64-v4`` (AVX-512), ``x86-64-v3`` (AVX2, FMA) or ``x86-64`` (SSE2).
SIMD: str = _hb.__simd__

SpecLike = Union[str, "os.PathLike[str]", Mapping[str, Any]]
Backend = str  # "auto" | "cpu-f64" | "cpu-f32" | "gpu"

__all__ = [
    "run",
    "RunResult",
    "models",
    "model_info",
    "curve",
    "import_osim",
    "Session",
    "montecarlo",
    "merge",
    "MonteCarloResult",
    "SobolIndices",
    "spec_source",
]


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(k: Any, where: str) -> str:
    if not isinstance(k, str):
        raise ValueError(f"spec error: `{where}`: keys must be strings, got {k!r}")
    return k if _BARE_KEY.match(k) else json.dumps(k)


def _toml_value(v: Any, where: str) -> str:
    """One value as TOML text. NaN and ±inf are written as TOML's ``nan``
    and ``inf``, so that they reach the library's validator and get its
    message naming the muscle and the field (a JSON step would refuse them
    without naming anything); ``None`` has no TOML form and is refused
    naming the key."""
    if isinstance(v, np.ndarray):
        v = v.tolist()
    elif isinstance(v, np.generic):
        v = v.item()
    if v is None:
        raise ValueError(f"spec error: `{where}`: None is not a value (give a number, string, list or table, or leave the key out)")
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, Mapping):
        items = ", ".join(
            f"{_toml_key(k, where)} = {_toml_value(x, f'{where}.{k}')}" for k, x in v.items()
        )
        return "{ " + items + " }" if items else "{}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x, f"{where}[{i}]") for i, x in enumerate(v)) + "]"
    raise ValueError(
        f"spec error: `{where}`: a value of type {type(v).__name__} is not a number, string, bool, list or dict"
    )


def _dict_to_toml(spec: Mapping) -> str:
    """A spec dict as TOML text with the same keys: each top-level key one
    line, nested tables inline."""
    return "".join(f"{_toml_key(k, k)} = {_toml_value(v, k)}\n" for k, v in spec.items())


def spec_source(spec: SpecLike) -> Tuple[str, bool]:
    """Where a spec comes from: ``(path, True)`` for a file (a path, or a
    string naming an existing file), ``(toml_text, False)`` for TOML text or
    a dict (written as TOML with the same keys, so it meets the same parser
    and the same error messages as a file; NaN and inf reach the validator)."""
    if isinstance(spec, Mapping):
        return _dict_to_toml(spec), False
    if isinstance(spec, os.PathLike):
        return os.fspath(spec), True
    if isinstance(spec, str):
        if "\n" not in spec and os.path.isfile(spec):
            return spec, True
        if "\n" in spec or "=" in spec:
            return spec, False
        return spec, True
    raise TypeError("spec must be a path, TOML text or a dict")


@dataclass
class RunResult:
    """What :func:`run` returns. Arrays are float64 unless noted; index
    ``i`` is muscle ``i`` of the spec.

    Attributes:
        model: model id.
        n: number of muscles.
        steps: time steps.
        dt: time step [s].
        backend: ``cpu-f64``, ``cpu-f32`` or ``gpu``.
        backend_reason: why that backend was chosen (``auto``).
        device: adapter or CPU name.
        seconds: wall time of the run [s].
        muscle_names: one name per muscle: from the model file ([osim],
            [mjcf]), else ``muscle_<i>`` (the CLI's ``name`` column).
        state_names: the model's public states.
        status: int32 ``(n,)``: 0 ok, 1 diverged, 2 invalid input.
        diverged_step: int64 ``(n,)``: 1-based step of divergence, -1 if none.
        clamped_steps: int64 ``(n,)``: steps whose velocity solve sat on its
            bound (the model's state was not its equilibrium there; 0 is
            the normal case; the CLI warns when any is nonzero).
        summaries: ``(n,)`` arrays by name: ``peak_force`` [N],
            ``time_of_peak`` [s], ``final_force`` [N], ``impulse`` [N s],
            ``final_<state>`` (units as ``model_info(model)["states"]``), named
            as in the command line's ``.npz``.
        params: ``(n,)`` parameter values by name [SI], after preset, spread
            and per-muscle values.
        time: ``(records,)`` record times [s] (empty without trajectories).
        trajectories: ``(records, n)`` arrays by channel name (``force``
            [N], ``activation``, ...), C-contiguous.
    """

    model: str
    n: int
    steps: int
    dt: float
    backend: str
    backend_reason: str
    device: str
    seconds: float
    muscle_names: List[str]
    state_names: List[str]
    status: np.ndarray
    diverged_step: np.ndarray
    clamped_steps: np.ndarray
    summaries: Dict[str, np.ndarray]
    params: Dict[str, np.ndarray]
    time: np.ndarray
    trajectories: Dict[str, np.ndarray] = field(default_factory=dict)

    def to_pandas(self) -> Any:
        """The per-muscle table (index: muscle name): status, divergence
        step, summaries, then parameters (prefixed ``param_``)."""
        import pandas as pd

        cols: Dict[str, Any] = {
            "status": self.status,
            "diverged_step": self.diverged_step,
            "clamped_steps": self.clamped_steps,
        }
        cols.update(self.summaries)
        cols.update({f"param_{k}": v for k, v in self.params.items()})
        return pd.DataFrame(cols, index=pd.Index(self.muscle_names, name="muscle"))

    def trajectories_to_pandas(self) -> Any:
        """Trajectories in long format: columns ``muscle, time, <channel>...``
        (muscle-major, as the command line's ``_traj.csv``)."""
        import pandas as pd

        r, n = len(self.time), self.n
        data: Dict[str, Any] = {
            "muscle": np.repeat(np.asarray(self.muscle_names, dtype=object), r),
            "time": np.tile(self.time, n),
        }
        for c, a in self.trajectories.items():
            data[c] = a.T.reshape(-1)
        return pd.DataFrame(data)


def run(spec: SpecLike, backend: Backend = "auto") -> RunResult:
    """Runs a spec (path, TOML text or dict) and returns its results as numpy
    arrays.

    Args:
        spec: the population and protocol (see the module docs and
            ``examples/*.toml``).
        backend: ``"auto"`` (a hardware GPU, else the software adapter, else
            cpu-f32), ``"cpu-f64"`` (the reference), ``"cpu-f32"`` or
            ``"gpu"``.

    A ``gunther2012-chain`` spec is not run here: it raises ``ValueError``
    naming what does run it (``hb.Session``, or the CLI's ``hillbatch run``).
    """
    src, is_path = spec_source(spec)
    d = _hb.run(src, is_path, backend)
    return RunResult(**d)


def models() -> List[str]:
    """The model ids (``martins1998``, ``thelen2003``, ...)."""
    return list(_hb.models())


def model_info(model: str) -> Dict[str, Any]:
    """A model's description: ``params`` (name, unit, default, min, max,
    nonzero, doc), ``states``, ``channels`` (name, unit, doc), ``curves``,
    ``presets``, ``drive``, ``default_substeps``, ``length_param`` (the
    reference length a ``relative`` length path scales by)."""
    return _hb.model_info(model)


def curve(
    model: str,
    name: str,
    x: Union[Sequence[float], np.ndarray],
    params: Optional[Mapping[str, float]] = None,
) -> np.ndarray:
    """One of a model's normalised curves (e.g. ``martins1998`` ``f_l``) at
    the points ``x`` (same units as ``model_info(model)["curves"]`` gives),
    with parameters ``params`` [SI] (others at their defaults). Points
    outside the curve's domain are NaN. Returns float64 of ``x``'s shape."""
    xa = np.asarray(x, dtype=np.float64)
    y = _hb.curve(model, name, xa.reshape(-1).tolist(), list((params or {}).items()))
    return y.reshape(xa.shape)


def import_osim(path: Union[str, "os.PathLike[str]"]) -> Dict[str, Any]:
    """The muscles of an OpenSim model file (.osim): ``muscles`` (name,
    class, model, line, params [SI], not_in_model, notes) and ``skipped``
    ``(name, class)`` pairs."""
    return _hb.import_osim(os.fspath(path))


class Session:
    """A persistent evaluation session: model, protocol and batch size fixed
    once, then many cheap :meth:`evaluate` calls.

    Args:
        spec: a spec of ONE muscle (path, TOML text or dict; ``muscles`` may
            be left out): its ``model``, ``preset`` and ``[params]`` give the
            fixed parameters, its ``[protocol]`` the shared protocol. A
            ``gunther2012-chain`` spec gives a session of chains: the
            objective's force is the fixed-end force ``f_fixed`` [N] at every
            output step ``dt``; gradients on ``"cpu-f64"`` (forward mode
            on the CPU through its adaptive ROS2).
        vary: the parameters each candidate gives, in column order (names
            as in :func:`model_info`); gradients are taken w.r.t. them.
        batch: candidates per call, ``B``.
        objective: ``"sse"`` (``J = sum_k w_k (F_k - y_k)^2`` [N^2] over
            the force samples at ``t_k = k dt``, ``k = 0..steps``), or a
            summary: ``"peak_force"`` [N], ``"impulse"`` [N s],
            ``"final_force"`` [N]. Default: ``"sse"`` when a target is
            given, else ``"peak_force"``.
        target: the sse target force ``y`` [N], ``steps + 1`` values.
        weights: per-sample weights ``w`` (>= 0, ``steps + 1`` values).
        window: ``(t0, t1)`` [s]: only samples in it count.
        backend: ``"auto"`` (GPU if an adapter opens, else cpu-f64),
            ``"cpu-f64"`` (gradients for every model, dual numbers),
            ``"cpu-f32"`` (no gradients) or ``"gpu"`` (gradients for
            every model, generated from its Rust, up to 16 parameters).

    A session with ``batch=1`` is a scipy objective: ``minimize(session,
    x0, jac=True)`` (``session(x)`` returns the value and the gradient).
    """

    def __init__(
        self,
        spec: SpecLike,
        vary: Sequence[str],
        *,
        batch: int = 1,
        objective: Optional[str] = None,
        target: Optional[Union[Sequence[float], np.ndarray]] = None,
        weights: Optional[Union[Sequence[float], np.ndarray]] = None,
        window: Optional[Tuple[float, float]] = None,
        backend: Backend = "auto",
    ) -> None:
        if objective is None:
            objective = "sse" if target is not None else "peak_force"
        src, is_path = spec_source(spec)
        tl = None if target is None else np.asarray(target, dtype=np.float64).reshape(-1).tolist()
        wl = None if weights is None else np.asarray(weights, dtype=np.float64).reshape(-1).tolist()
        win = None if window is None else (float(window[0]), float(window[1]))
        self._s = _hb._Session(src, is_path, list(vary), int(batch), objective, tl, wl, win, backend)
        self.objective: str = objective

    @property
    def batch(self) -> int:
        """Candidates per call, B."""
        return self._s.batch

    @property
    def vary(self) -> List[str]:
        """The varied parameters, in column order (P of them)."""
        return self._s.vary

    @property
    def backend(self) -> str:
        """``cpu-f64``, ``cpu-f32`` or ``gpu``."""
        return self._s.backend

    @property
    def samples(self) -> int:
        """Force samples per candidate (``steps + 1``): the target's length."""
        return self._s.samples

    @property
    def dt(self) -> float:
        """Time step [s] between force samples."""
        return self._s.dt

    @property
    def times(self) -> np.ndarray:
        """Times ``t_k = k dt`` [s] of the force samples."""
        return np.arange(self.samples) * self.dt

    @property
    def has_gradient(self) -> bool:
        """Whether ``evaluate(..., gradient=True)`` works here."""
        return self._s.gradient_unavailable is None

    def evaluate(
        self, params: Union[np.ndarray, Sequence[Sequence[float]]], gradient: bool = False
    ) -> Any:
        """Objective values of B candidates.

        Args:
            params: ``(B, P)`` float64 [SI], row ``j`` = candidate ``j``, column
                ``q`` = ``vary[q]`` (``(P,)`` when B = 1).
            gradient: also return the gradients.

        Returns:
            ``values`` ``(B,)``, or ``(values (B,), grads (B, P))`` with
            ``grads[j, q] = dJ_j / d vary[q]`` (objective units per parameter
            unit). A diverged candidate's value is ``+inf`` (gradient 0).
        """
        x = np.ascontiguousarray(params, dtype=np.float64)
        return self._s.evaluate(x, gradient)

    def evaluate_many(
        self, params: Union[np.ndarray, Sequence[Sequence[float]]], gradient: bool = False
    ) -> Any:
        """As :meth:`evaluate` for any number M of candidates ``(M, P)``: runs
        them in calls of B (the last one padded with copies of its last
        row). Returns ``(M,)`` values (and ``(M, P)`` gradients)."""
        x = np.ascontiguousarray(params, dtype=np.float64)
        p = len(self.vary)
        x = x.reshape(-1, p)
        m, b = x.shape[0], self.batch
        vals = np.empty(m)
        grads = np.empty((m, p)) if gradient else None
        for lo in range(0, m, b):
            chunk = x[lo : lo + b]
            k = chunk.shape[0]
            if k < b:
                chunk = np.concatenate([chunk, np.repeat(chunk[-1:], b - k, axis=0)])
            out = self._s.evaluate(np.ascontiguousarray(chunk), gradient)
            if gradient:
                vals[lo : lo + k] = out[0][:k]
                grads[lo : lo + k] = out[1][:k]  # type: ignore[index]
            else:
                vals[lo : lo + k] = out[:k]
        return (vals, grads) if gradient else vals

    def fun(self, x: Union[np.ndarray, Sequence[float]]) -> float:
        """The objective of one candidate ``x`` ``(P,)`` (batch 1): a float."""
        return float(self.evaluate_many(np.asarray(x, dtype=np.float64)[None, :])[0])

    def jac(self, x: Union[np.ndarray, Sequence[float]]) -> np.ndarray:
        """The gradient ``(P,)`` of one candidate."""
        return self(x)[1]

    def __call__(self, x: Union[np.ndarray, Sequence[float]]) -> Tuple[float, np.ndarray]:
        """Value and gradient of one candidate ``x`` ``(P,)``: the form
        ``scipy.optimize.minimize(fun, x0, jac=True)`` takes."""
        v, g = self.evaluate_many(np.asarray(x, dtype=np.float64)[None, :], gradient=True)
        return float(v[0]), g[0]

    def set_target(self, target: Union[Sequence[float], np.ndarray]) -> None:
        """Replaces the sse target (``steps + 1`` values [N])."""
        self._s.set_target(np.asarray(target, dtype=np.float64).reshape(-1).tolist())

    def __repr__(self) -> str:
        return repr(self._s)


class SobolIndices:
    """Sobol' sensitivity indices of a ``[montecarlo.sobol]`` study
    (Saltelli's design; first order by Saltelli 2010, total by Jansen 1999,
    the estimators of ``SALib.analyze.sobol``).

    Attributes:
        params: the uncertain parameters; ``summaries``: the summary names.
        S1, S1_conf, ST, ST_conf: ``(4, P)`` indices of each summary and the
            half-widths of their ``confidence`` intervals (keyed bootstrap,
            ``bootstrap`` resamples). NaN where the output does not vary.
        S2, S2_conf: ``(4, P, P)`` second-order indices (``[s, i, j]`` for
            ``i < j``, NaN elsewhere), or ``None`` without ``second_order``.
        channels: per recorded channel a dict of ``S1``, ``S1_conf``, ``ST``,
            ``ST_conf`` ``(R, P)``: the indices at every record time.
        time: ``(R,)`` record times [s].
        base: base samples N; ``groups_used``: those whose whole group of
            ``N (d + 2)`` muscles ran (a flagged or diverged muscle leaves its
            base sample out of every index).
    """

    def __init__(self, d: Dict[str, Any], params: List[str], summaries: List[str], time: np.ndarray) -> None:
        self.params = list(params)
        self.summaries = list(summaries)
        self.time = time
        self.base: int = d["base"]
        self.groups: int = d["groups"]
        self.groups_used: int = d["groups_used"]
        self.second_order: bool = d["second_order"]
        self.bootstrap: int = d["bootstrap"]
        self.confidence: float = d["confidence"]
        self.S1: np.ndarray = d["S1"]
        self.S1_conf: np.ndarray = d["S1_conf"]
        self.ST: np.ndarray = d["ST"]
        self.ST_conf: np.ndarray = d["ST_conf"]
        self.S2: Optional[np.ndarray] = d.get("S2")
        self.S2_conf: Optional[np.ndarray] = d.get("S2_conf")
        self.channels: Dict[str, Dict[str, np.ndarray]] = d["channels"]

    def to_pandas(self) -> Any:
        """One row per (summary, parameter): columns ``S1, S1_conf, ST,
        ST_conf`` (the layout of ``sobol.csv``)."""
        import pandas as pd

        rows = []
        for s, name in enumerate(self.summaries):
            for j, p in enumerate(self.params):
                rows.append(
                    {
                        "summary": name,
                        "parameter": p,
                        "S1": self.S1[s, j],
                        "S1_conf": self.S1_conf[s, j],
                        "ST": self.ST[s, j],
                        "ST_conf": self.ST_conf[s, j],
                    }
                )
        return pd.DataFrame(rows).set_index(["summary", "parameter"])

    def channel_to_pandas(self, channel: str) -> Any:
        """A channel's indices over time: index ``time`` [s], columns
        ``(index, parameter)`` with index one of ``S1, S1_conf, ST, ST_conf``."""
        import pandas as pd

        c = self.channels[channel]
        cols = {(k, p): c[k][:, j] for k in ("S1", "S1_conf", "ST", "ST_conf") for j, p in enumerate(self.params)}
        df = pd.DataFrame(cols, index=pd.Index(self.time, name="time"))
        df.columns = pd.MultiIndex.from_tuples(df.columns, names=["index", "parameter"])
        return df

    def __repr__(self) -> str:
        return f"SobolIndices(params={self.params}, base={self.base}, groups_used={self.groups_used})"


class MonteCarloResult:
    """Statistics of a Monte Carlo study (or of one shard), and its
    mergeable state.

    Attributes:
        state: the full accumulator as ``bytes``: exactly what the CLI writes
            to ``state.bin`` (binary, versioned, checksummed over its content
            and the study's identity); picklable, mergeable with
            :func:`merge`, and loadable by ``hillbatch merge`` once saved
            with :meth:`save_state`.
        model, backend: model id and the backend that ran it.
        samples: the study's N; ``n_done``: muscles gathered here (a shard's
            share); ``n_ok``, ``n_invalid``, ``n_diverged``; ``ranges``: the
            index ranges ``[lo, hi)`` gathered.
        params: sampled parameter names; ``nominal``: their nominal values.
        time: ``(R,)`` record times [s]; ``levels``: ``(Q,)`` quantile levels.
        channels: per recorded channel a dict of ``count`` (uint64), ``mean``,
            ``sd``, ``min``, ``max``, ``bin_width`` ``(R,)`` and ``quantiles``
            ``(Q, R)``.
        summaries: per summary (``peak_force`` [N], ``time_of_peak`` [s],
            ``impulse`` [N s], ``final_force`` [N]) the same dict with
            arrays of length 1 (``quantiles`` ``(Q, 1)``).
        src, spearman: ``(4, len(params))`` standardised regression and
            Spearman rank coefficients of each summary on each parameter.
        subsample_index, subsample: the muscles kept for the Spearman ranks
            (every muscle when ``[montecarlo] subsample`` >= N): ``(K,)``
            indices and ``(K, P + 4)`` values, the sampled parameters then
            the summaries.
        sobol: :class:`SobolIndices` of a ``[montecarlo.sobol]`` study, else
            ``None``. In a Sobol' study ``samples`` counts muscles, ``N (d +
            2)`` of the N base samples.
    """

    def __init__(self, state: bytes) -> None:
        self.state: bytes = bytes(state)
        d = _hb.montecarlo_report(state)
        self.model: str = d["model"]
        self.backend: str = d["backend"]
        self.samples: int = d["samples"]
        self.seed: int = d["seed"]
        self.n_done: int = d["n_done"]
        self.n_ok: int = d["n_ok"]
        self.n_invalid: int = d["n_invalid"]
        self.n_diverged: int = d["n_diverged"]
        self.ranges: List[Tuple[int, int]] = d["ranges"]
        self.params: List[str] = d["params"]
        self.nominal: np.ndarray = d["nominal"]
        self.time: np.ndarray = d["time"]
        self.levels: np.ndarray = d["levels"]
        self.channels: Dict[str, Dict[str, np.ndarray]] = d["channels"]
        self.summaries: Dict[str, Dict[str, np.ndarray]] = d["summaries"]
        self.summary_units: Dict[str, str] = dict(zip(d["summary_names"], d["summary_units"]))
        self.src: np.ndarray = d["src"]
        self.spearman: np.ndarray = d["spearman"]
        self.subsample_index: np.ndarray = d["subsample_index"]
        self.subsample: np.ndarray = d["subsample"]
        self.sobol: Optional[SobolIndices] = (
            SobolIndices(d["sobol"], self.params, list(d["summary_names"]), self.time) if "sobol" in d else None
        )

    def __reduce__(self) -> Any:
        return (MonteCarloResult, (self.state,))

    def save_state(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes :attr:`state` to ``path`` (a ``state.bin`` that ``hillbatch
        merge`` and ``hillbatch montecarlo --resume`` read)."""
        with open(path, "wb") as f:
            f.write(self.state)

    def to_pandas(self) -> Any:
        """The summary statistics: one row per summary, columns ``unit, count,
        mean, sd, min, max, q<level>...``."""
        import pandas as pd

        rows = []
        for name, s in self.summaries.items():
            row: Dict[str, Any] = {
                "summary": name,
                "unit": self.summary_units.get(name, ""),
                "count": int(s["count"][0]),
                "mean": s["mean"][0],
                "sd": s["sd"][0],
                "min": s["min"][0],
                "max": s["max"][0],
            }
            for q, lv in enumerate(self.levels):
                row[f"q{lv:g}"] = s["quantiles"][q, 0]
            rows.append(row)
        return pd.DataFrame(rows).set_index("summary")

    def channel_to_pandas(self, channel: str) -> Any:
        """One channel's statistics over time: index ``time`` [s], columns
        ``count, mean, sd, min, max, q<level>...``."""
        import pandas as pd

        s = self.channels[channel]
        cols: Dict[str, Any] = {k: s[k] for k in ("count", "mean", "sd", "min", "max")}
        for q, lv in enumerate(self.levels):
            cols[f"q{lv:g}"] = s["quantiles"][q]
        return pd.DataFrame(cols, index=pd.Index(self.time, name="time"))

    def __repr__(self) -> str:
        return (
            f"MonteCarloResult(model={self.model!r}, backend={self.backend!r}, "
            f"n_done={self.n_done} of {self.samples}, params={self.params})"
        )


def montecarlo(
    study: SpecLike,
    *,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    chunk: Optional[int] = None,
    backend: Backend = "auto",
) -> MonteCarloResult:
    """Runs a Monte Carlo study (a spec with ``[montecarlo]`` and
    ``[distributions]``, see ``examples/gastrocnemius_mc.toml``).

    Args:
        study: path, TOML text or dict.
        samples: population size N (overrides ``[montecarlo] samples``).
        seed: overrides ``[montecarlo] seed``.
        shard: ``(k, n)``: run only the k-th (0-based) of n disjoint index
            ranges; merge the shards' results with :func:`merge`.
        chunk: muscles per chunk (overrides ``[montecarlo] chunk``).
        backend: as :func:`run` (``gpu`` reduces on the device).

    Ctrl-C stops after the current chunk and raises ``KeyboardInterrupt``.
    """
    src, is_path = spec_source(study)
    sh = None if shard is None else (int(shard[0]), int(shard[1]))
    state = _hb.montecarlo_state(src, is_path, samples, seed, sh, chunk, backend)
    return MonteCarloResult(state)


def merge(
    states: Sequence[Union[bytes, MonteCarloResult, str, "os.PathLike[str]"]],
) -> MonteCarloResult:
    """Merges the results of disjoint shards (or of merged shards) of one
    study: each item a :class:`MonteCarloResult`, its ``state`` bytes, or the
    path of a ``state.bin`` the CLI wrote. Counts and histograms add exactly,
    moments merge pairwise (equal to one run's up to round-off). States of
    different studies raise ``ValueError`` naming the field that differs; a
    state whose checksum fails raises ``ValueError``."""
    if isinstance(states, (str, bytes, bytearray, memoryview, os.PathLike, MonteCarloResult)):
        raise TypeError(
            "merge takes a list of states (results, state bytes or state.bin paths), "
            f"got one {type(states).__name__}: write merge([x])"
        )
    blobs: List[bytes] = []
    for s in states:
        if isinstance(s, MonteCarloResult):
            blobs.append(s.state)
        elif isinstance(s, (bytes, bytearray, memoryview)):
            blobs.append(bytes(s))
        else:
            with open(os.fspath(s), "rb") as f:
                blobs.append(f.read())
    return MonteCarloResult(_hb.merge_states(blobs))
