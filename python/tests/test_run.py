"""hb.run: equal to the CLI's output to the last bit on cpu-f64, documented
shapes and dtypes, and the CLI's error messages as ValueError."""

from __future__ import annotations

import subprocess
import tomllib
from pathlib import Path

import numpy as np
import pytest

import hillbatch as hb


def cli_npz(cli: Path, spec: Path, out: Path, backend: str = "cpu-f64") -> dict:
    subprocess.run(
        [str(cli), "run", str(spec), "--backend", backend, "--out", str(out)],
        check=True,
        capture_output=True,
    )
    with np.load(out) as z:
        return {k: z[k] for k in z.files}


def as_npz_dict(r: hb.RunResult) -> dict:
    d = dict(r.summaries)
    d["status"] = r.status
    d["diverged_step"] = r.diverged_step
    d["clamped_steps"] = r.clamped_steps
    d["names"] = np.asarray(r.muscle_names, dtype=str)
    d.update({f"param_{k}": v for k, v in r.params.items()})
    if r.trajectories:
        d["time"] = r.time
        d.update(r.trajectories)
    return d


def test_twitch_equals_cli_bitwise(cli, root, tmp_path):
    spec = root / "examples" / "twitch.toml"
    ref = cli_npz(cli, spec, tmp_path / "twitch.npz")
    text = spec.read_text()
    with open(spec, "rb") as f:
        as_dict = tomllib.load(f)
    for source in (spec, str(spec), text, as_dict):
        r = hb.run(source, backend="cpu-f64")
        got = as_npz_dict(r)
        assert sorted(got) == sorted(ref), (sorted(got), sorted(ref))
        for k, want in ref.items():
            g = got[k]
            assert g.dtype == want.dtype, (k, g.dtype, want.dtype)
            assert g.shape == want.shape, (k, g.shape, want.shape)
            gf, wf = g.reshape(-1), want.reshape(-1)
            bad = np.flatnonzero(~((gf == wf) | (np.isnan(gf) & np.isnan(wf)))) if gf.dtype.kind == "f" else np.flatnonzero(gf != wf)
            assert bad.size == 0, f"{k}[{bad[0]}]: python {gf[bad[0]]!r} cli {wf[bad[0]]!r}"
            # to the last bit: identical bytes
            assert g.tobytes() == want.tobytes(), k


def test_shapes_and_dtypes(root):
    r = hb.run(root / "examples" / "twitch.toml", backend="cpu-f64")
    n = 1000
    records = 51  # 0.5 s at 1 ms, a record every 10 steps, t = 0 included
    assert r.model == "martins1998" and r.n == n and r.steps == 500 and r.dt == 1e-3
    assert r.backend == "cpu-f64"
    assert r.muscle_names == [f"muscle_{i}" for i in range(n)]
    assert r.status.dtype == np.int32 and r.status.shape == (n,)
    assert r.diverged_step.dtype == np.int64 and r.diverged_step.shape == (n,)
    assert set(r.summaries) == {"peak_force", "time_of_peak", "final_force", "impulse", "final_a", "final_l_ce"}
    for k, v in r.summaries.items():
        assert v.dtype == np.float64 and v.shape == (n,), k
    info = hb.model_info("martins1998")
    assert list(r.params) == [p["name"] for p in info["params"]]
    for k, v in r.params.items():
        assert v.dtype == np.float64 and v.shape == (n,), k
    # the spread is ±20 % around the given F0
    assert np.all(np.abs(r.params["F0"] / 1500.0 - 1.0) <= 0.2)
    assert r.time.shape == (records,) and r.time.dtype == np.float64
    np.testing.assert_allclose(r.time, np.arange(records) * 0.01, rtol=0, atol=1e-12)
    assert set(r.trajectories) == {"force", "activation"}
    for k, v in r.trajectories.items():
        assert v.shape == (records, n) and v.dtype == np.float64 and v.flags.c_contiguous, k
    # the trajectory's maximum over records cannot exceed the peak over all steps
    assert np.all(r.trajectories["force"].max(axis=0) <= r.summaries["peak_force"])
    df = r.to_pandas()
    assert df.shape[0] == n and df.index.name == "muscle"
    assert np.array_equal(df["peak_force"].to_numpy(), r.summaries["peak_force"])
    long = r.trajectories_to_pandas()
    assert long.shape == (n * records, 4)
    assert long["force"].iloc[records + 3] == r.trajectories["force"][3, 1]


BAD_SPECS = {
    # a negative F0 for muscle 2: the message names the muscle and the field
    "negative_f0": """
model = "martins1998"
muscles = 4
[params]
F0 = [1500.0, 1500.0, -3.0, 1500.0]
[protocol]
duration = 0.1
dt = 0.001
[protocol.excitation]
kind = "constant"
value = 1.0
""",
    "unknown_param": """
model = "martins1998"
muscles = 2
[params]
F9 = 1.0
[protocol]
duration = 0.1
dt = 0.001
[protocol.excitation]
kind = "constant"
value = 1.0
""",
    "bad_dt": """
model = "thelen2003"
muscles = 2
[protocol]
duration = 0.1
dt = -0.001
[protocol.excitation]
kind = "constant"
value = 1.0
""",
    "unknown_model": """
model = "nope"
muscles = 2
[protocol]
duration = 0.1
dt = 0.001
""",
}


@pytest.mark.parametrize("name", sorted(BAD_SPECS))
def test_errors_match_cli(cli, tmp_path, name):
    text = BAD_SPECS[name]
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    p = subprocess.run([str(cli), "run", str(path), "--backend", "cpu-f64"], capture_output=True, text=True)
    assert p.returncode != 0
    stderr_lines = [ln.strip() for ln in p.stderr.splitlines()]
    as_dict = tomllib.loads(text)
    msgs = []
    for source in (path, text, as_dict):
        with pytest.raises(ValueError) as e:
            hb.run(source, backend="cpu-f64")
        msgs.append(str(e.value))
        # the CLI prints the library's message as its cause
        assert f"caused by: {e.value}" in stderr_lines or f"error: {e.value}" in stderr_lines, (
            str(e.value),
            p.stderr,
        )
    assert len(set(msgs)) == 1, msgs
    if name == "negative_f0":
        assert "muscle 2" in msgs[0] and "`F0`" in msgs[0]


def test_models_info_curve(root):
    ids = hb.models()
    assert "martins1998" in ids and "thelen2003" in ids
    info = hb.model_info("martins1998")
    f0 = next(p for p in info["params"] if p["name"] == "F0")
    assert f0["unit"] == "N" and f0["default"] == 1000.0
    with pytest.raises(ValueError, match="unknown model"):
        hb.model_info("nope")
    # martins1998 f_L = 1 - 4 (lambda - 1)^2 (docs/models.md), zero outside its support
    name = "active-force-length"
    assert name in [c["name"] for c in info["curves"]]
    x = np.linspace(0.6, 1.4, 9)
    y = hb.curve("martins1998", name, x)
    assert y.shape == x.shape
    np.testing.assert_allclose(y, np.maximum(0.0, 1.0 - 4.0 * (x - 1.0) ** 2), rtol=0, atol=1e-12)


def test_import_osim(root):
    osim = Path("/work/shared/data/osim/arm26.osim")
    if not osim.exists():
        osim = root / "examples" / "arm26.osim"
    imp = hb.import_osim(osim)
    names = [m["name"] for m in imp["muscles"]]
    assert "BIClong" in names and len(names) == 6
    m = imp["muscles"][names.index("BIClong")]
    assert m["class"] == "Thelen2003Muscle" and m["model"] == "thelen2003"
    with pytest.raises(OSError):
        hb.import_osim(root / "does-not-exist.osim")


def test_osim_names_reach_python(root):
    """Muscles taken from an .osim file carry their names, the same as the
    CLI's `name` column; the names come from the file itself."""
    import xml.etree.ElementTree as ET

    osim = root / "examples" / "arm26.osim"
    want = [e.get("name") for e in ET.parse(osim).iter("Thelen2003Muscle")]
    assert len(want) == 6
    r = hb.run(root / "examples" / "arm26.toml", backend="cpu-f64")
    assert r.muscle_names == want
    df = r.to_pandas()
    assert list(df.index) == want
