"""Shared fixtures: the repository root and the command-line binary the
Python results are compared against."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "python" / "examples"))

os.environ.setdefault("XDG_RUNTIME_DIR", f"/tmp/hillbatch-xdg-{os.getuid()}")
Path(os.environ["XDG_RUNTIME_DIR"]).mkdir(mode=0o700, exist_ok=True)


def _cli() -> Path:
    env = os.environ.get("HILLBATCH_CLI")
    if env:
        return Path(env)
    for prof in ("debug", "release"):
        p = ROOT / "target" / prof / "hillbatch"
        if p.exists():
            return p
    # not built yet (pytest run on its own): build it
    cargo = shutil.which("cargo")
    assert cargo, "the hillbatch CLI is not built and cargo is not on PATH"
    subprocess.run([cargo, "build", "--bin", "hillbatch"], cwd=ROOT, check=True)
    return ROOT / "target" / "debug" / "hillbatch"


@pytest.fixture(scope="session")
def cli() -> Path:
    return _cli()


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT
