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


# In CI (CI=true, as .ci/run's test.sh runs under CI) a skipped test is a
# failure: a missing dependency (jax, distributed) must not turn into a
# quiet skip. The count of skipped tests is printed at the end either way.
def _in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    skipped = terminalreporter.stats.get("skipped", [])
    passed = terminalreporter.stats.get("passed", [])
    terminalreporter.write_line(
        f"hillbatch: {len(passed)} Python tests passed, {len(skipped)} skipped"
        + (" (CI: skips are failures)" if _in_ci() else "")
    )
    for r in skipped:
        terminalreporter.write_line(f"  skipped: {r.nodeid}: {r.longrepr}")


def pytest_sessionfinish(session, exitstatus):
    tr = session.config.pluginmanager.get_plugin("terminalreporter")
    skipped = tr.stats.get("skipped", []) if tr is not None else []
    if _in_ci() and skipped and session.exitstatus == 0:
        session.exitstatus = 1
