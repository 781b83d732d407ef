"""The choice of the extension's copy at import (python/hillbatch/_simd.py)."""

import os

import pytest

import hillbatch as hb
from hillbatch import _simd

V3 = _simd.LEVELS[1][1]
V4 = _simd.LEVELS[0][1]
BOTH = ("x86-64-v4", "x86-64-v3")


def test_widest_level_the_cpu_runs():
    assert _simd.choose(BOTH, V4, "auto") == "x86-64-v4"
    assert _simd.choose(BOTH, V3, "") == "x86-64-v3"
    # AVX2 without FMA (some early VIA, emulators masking flags): baseline
    assert _simd.choose(BOTH, V3 - {"fma"}, "auto") == "baseline"
    assert _simd.choose(BOTH, frozenset(), "auto") == "baseline"


def test_only_levels_the_installation_carries():
    # a local build carries no copy under _simd/
    assert _simd.choose((), V4, "auto") == "baseline"
    assert _simd.choose(("x86-64-v3",), V4, "auto") == "x86-64-v3"


def test_forced_level():
    assert _simd.choose(BOTH, V4, "baseline") == "baseline"
    assert _simd.choose(BOTH, frozenset(), "x86-64-v3") == "x86-64-v3"
    with pytest.raises(ValueError, match="HILLBATCH_SIMD='x86-64-v9'.*baseline, x86-64-v4, x86-64-v3"):
        _simd.choose(BOTH, V4, "x86-64-v9")


def test_loaded_copy_names_its_level():
    # what the loaded extension was compiled for, read from its own cfg
    assert hb.SIMD in {"x86-64", "x86-64-v3", "x86-64-v4"} or "x86" not in hb.SIMD
    # a build's level never exceeds what this CPU runs (it imported)
    flags = _simd.cpu_flags()
    for level, needs in _simd.LEVELS:
        if hb.SIMD == level:
            assert needs <= flags, (level, sorted(needs - flags))


def _fake_wheel(path, so_bytes):
    import zipfile

    with zipfile.ZipFile(path, "w") as z:
        z.writestr("hillbatch/__init__.py", "")
        z.writestr("hillbatch/_hillbatch.abi3.so", so_bytes)
        z.writestr("hillbatch-0.1.0.dist-info/RECORD", "stale\n")


def test_wheel_merge_adds_each_copy_with_its_record(tmp_path):
    import base64, hashlib, importlib.util, pathlib, zipfile

    root = pathlib.Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("wheel_merge", root / "tools" / "wheel_merge.py")
    wm = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(wm)
    name = "hillbatch-0.1.0-cp39-abi3-linux_x86_64.whl"
    for d, body in (("base", b"baseline"), ("v3", b"three"), ("v4", b"four")):
        (tmp_path / d).mkdir()
        _fake_wheel(tmp_path / d / name, body)
    out = wm.merge(
        str(tmp_path / "base" / name),
        [("x86-64-v3", str(tmp_path / "v3" / name)), ("x86-64-v4", str(tmp_path / "v4" / name))],
        str(tmp_path / "out"),
    )
    assert out.endswith(name)
    with zipfile.ZipFile(out) as z:
        files = {n: z.read(n) for n in z.namelist()}
    assert files["hillbatch/_hillbatch.abi3.so"] == b"baseline"
    assert files["hillbatch/_simd/x86-64-v3/_hillbatch.abi3.so"] == b"three"
    assert files["hillbatch/_simd/x86-64-v4/_hillbatch.abi3.so"] == b"four"
    record = files["hillbatch-0.1.0.dist-info/RECORD"].decode().splitlines()
    rows = {r.split(",")[0]: r.split(",")[1:] for r in record}
    assert rows["hillbatch-0.1.0.dist-info/RECORD"] == ["", ""]
    for n, data in files.items():
        if n.endswith("RECORD"):
            continue
        want = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
        assert rows[n] == ["sha256=" + want, str(len(data))], n
    assert len(rows) == len(files)


def test_a_carried_copy_is_loaded_where_the_cpu_runs_it(tmp_path):
    """The package with a second copy of its extension under
    _simd/x86-64-v3/ (as in a wheel from tools/build_wheel.sh): a CPU with
    the level's flags imports that copy, HILLBATCH_SIMD=baseline the file
    beside __init__.py, and both run."""
    import pathlib, shutil, subprocess, sys

    pkg = pathlib.Path(hb.__file__).parent
    so = pathlib.Path(hb._hb.__file__)
    dst = tmp_path / "hillbatch"
    shutil.copytree(pkg, dst, ignore=shutil.ignore_patterns("__pycache__", "_simd"))
    (dst / "_simd" / "x86-64-v3").mkdir(parents=True)
    shutil.copy(so, dst / "_simd" / "x86-64-v3" / so.name)
    code = (
        "import hillbatch as hb; "
        "r = hb.run({'model': 'martins1998', 'muscles': 4, 'protocol': {'duration': 0.05, 'dt': 0.001,"
        " 'length': {'kind': 'constant', 'value': 0.1},"
        " 'excitation': {'kind': 'pulse', 'low': 0.0, 'high': 1.0, 't_on': 0.01, 't_off': 0.04}}},"
        " backend='cpu-f64'); "
        "print(hb._hb.__file__); print(float(r.summaries['peak_force'][0]))"
    )
    runs = {}
    for forced in ("auto", "baseline"):
        env = dict(os.environ, PYTHONPATH=str(tmp_path), HILLBATCH_SIMD=forced)
        p = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        runs[forced] = p.stdout.split()
    v3 = _simd.LEVELS[1][1] <= _simd.cpu_flags()
    where = "_simd/x86-64-v3/" if v3 else "hillbatch/_hillbatch"
    assert where in runs["auto"][0], runs
    assert "_simd" not in runs["baseline"][0], runs
    # the same compiled code either way: the same peak force
    assert runs["auto"][1] == runs["baseline"][1]
