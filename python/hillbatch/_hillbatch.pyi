"""Type stubs of the compiled module ``hillbatch._hillbatch`` (PyO3).

Call the documented wrappers in :mod:`hillbatch` instead; these are their
building blocks. Units are SI (m, s, N)."""

from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
__simd__: str

def json_to_toml(json: str) -> str:
    """A spec dict (as JSON text) as TOML text with the same keys."""

def run(spec: str, is_path: bool, backend: str = "auto") -> Dict[str, Any]:
    """Runs a spec; the dict has the fields of :class:`hillbatch.RunResult`."""

def models() -> List[str]:
    """The model ids."""

def model_info(id: str) -> Dict[str, Any]:
    """A model's parameters (units, defaults, ranges), states, channels, curves, presets."""

def curve(
    model: str, name: str, x: Sequence[float], params: Optional[Sequence[Tuple[str, float]]] = None
) -> npt.NDArray[np.float64]:
    """A model's normalised curve at the points x."""

def import_osim(path: str) -> Dict[str, Any]:
    """The muscles of an OpenSim model file."""

class _Session:
    """The compiled session behind :class:`hillbatch.Session`."""

    def __init__(
        self,
        spec: str,
        is_path: bool,
        vary: List[str],
        batch: int,
        objective: str,
        target: Optional[List[float]] = None,
        weights: Optional[List[float]] = None,
        window: Optional[Tuple[float, float]] = None,
        backend: str = "auto",
    ) -> None: ...
    @property
    def batch(self) -> int: ...
    @property
    def vary(self) -> List[str]: ...
    @property
    def backend(self) -> str: ...
    @property
    def samples(self) -> int: ...
    @property
    def dt(self) -> float: ...
    @property
    def gradient_unavailable(self) -> Optional[str]: ...
    def evaluate(
        self, candidates: npt.NDArray[np.float64], gradient: bool = False
    ) -> Union[
        npt.NDArray[np.float64], Tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]]
    ]: ...
    def set_target(self, target: List[float]) -> None: ...
    def _rust_seconds_per_call(
        self, candidates: List[float], reps: int, gradient: bool = False
    ) -> float: ...

def montecarlo_state(
    study: str,
    is_path: bool,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    shard: Optional[Tuple[int, int]] = None,
    chunk: Optional[int] = None,
    backend: str = "auto",
) -> bytes:
    """Runs a study (or one shard); returns the mergeable state (``state.bin`` bytes)."""

def merge_states(states: List[bytes]) -> bytes:
    """Merges shard states (``state.bin`` bytes)."""

def montecarlo_report(state: bytes) -> Dict[str, Any]:
    """The statistics of a state as numpy arrays."""
