"""Chooses the compiled extension for this CPU when hillbatch is imported.

The CPU lanes (``wide``'s ``f64x4``/``f32x8`` and wider) take their
instructions when the extension is compiled, so one binary cannot widen its
lanes at run time. A wheel built by ``tools/build_wheel.sh`` therefore
carries the extension more than once:

- ``hillbatch/_hillbatch.abi3.so``: the x86-64 baseline (SSE2), loads on
  every x86-64 CPU;
- ``hillbatch/_simd/<level>/_hillbatch.abi3.so``: the same code compiled for
  ``x86-64-v3`` (AVX2, FMA) and ``x86-64-v4`` (AVX-512).

:func:`load` reads the CPU's flags (``/proc/cpuinfo`` on Linux) and imports
the widest copy this CPU runs; anything else gets the baseline. A local
build (``maturin develop``, ``pip install ./python``) has only the first
file, compiled for the CPU that built it (``.cargo/config.toml``).

``HILLBATCH_SIMD=baseline`` (or a level name) forces a choice;
``hillbatch.SIMD`` says which copy was loaded.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import sys
from types import ModuleType
from typing import FrozenSet, Tuple

# the psABI's levels, as the flags Linux prints for them
_V3 = frozenset(
    {"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "abm", "movbe", "xsave"}
)
_V4 = _V3 | {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"}
# widest first
LEVELS: Tuple[Tuple[str, FrozenSet[str]], ...] = (
    ("x86-64-v4", _V4),
    ("x86-64-v3", _V3),
)
_NAME = "hillbatch._hillbatch"


def cpu_flags() -> FrozenSet[str]:
    """The CPU's feature flags as Linux names them (empty elsewhere, or
    when ``/proc/cpuinfo`` cannot be read)."""
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as f:
            for line in f:
                if line.startswith("flags"):
                    return frozenset(line.split(":", 1)[1].split())
    except OSError:
        pass
    return frozenset()


def choose(available: Tuple[str, ...], flags: FrozenSet[str], forced: str) -> str:
    """The level to load: ``forced`` when it names an available level or
    ``baseline``, else the widest available level whose flags ``flags``
    holds, else ``baseline``. Raises ``ValueError`` for a forced level
    that this installation does not carry."""
    if forced and forced != "auto":
        if forced == "baseline" or forced in available:
            return forced
        raise ValueError(
            f"HILLBATCH_SIMD={forced!r}: this installation carries "
            f"{', '.join(('baseline',) + available)} (or set it to `auto`)"
        )
    for level, needs in LEVELS:
        if level in available and needs <= flags:
            return level
    return "baseline"


def _so(level: str) -> str:
    here = os.path.join(os.path.dirname(os.path.abspath(__file__)), "_simd", level)
    try:
        names = sorted(n for n in os.listdir(here) if n.startswith("_hillbatch."))
    except OSError:
        return ""
    return os.path.join(here, names[0]) if names else ""


def load() -> Tuple[ModuleType, str]:
    """Imports the extension chosen by :func:`choose` and returns it with
    its level (``baseline`` for the file beside this one, whatever CPU a
    local build targeted)."""
    available = tuple(level for level, _ in LEVELS if _so(level))
    level = choose(available, cpu_flags(), os.environ.get("HILLBATCH_SIMD", "auto"))
    if level == "baseline":
        return importlib.import_module(_NAME), level
    # the same module name from another file: its init symbol is
    # PyInit__hillbatch in every copy
    spec = importlib.util.spec_from_file_location(_NAME, _so(level))
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[_NAME] = module
    spec.loader.exec_module(module)
    return module, level
