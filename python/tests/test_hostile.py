"""Hostile input from Python (issue 28, item 5): a dict spec reaches the
library's validator without a lossy JSON step, so NaN and inf get the CLI's
message naming the muscle and the field; None is refused naming the key;
merge refuses a bare string; a string naming an existing file is a path."""
import math
import os

import numpy as np
import pytest

import hillbatch as hb


def spec(**params):
    return {
        "model": "martins1998",
        "muscles": 2,
        "params": params,
        "protocol": {
            "duration": 0.01,
            "dt": 0.001,
            "length": {"kind": "constant", "value": 1.0, "relative": True},
            "excitation": {"kind": "constant", "value": 0.5},
        },
    }


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, np.float64("nan")])
def test_non_finite_values_reach_the_validator(bad):
    with pytest.raises(ValueError) as e:
        hb.run(spec(F0=bad), backend="cpu-f64")
    msg = str(e.value)
    assert "F0" in msg and "muscle 0" in msg, msg


def test_non_finite_in_an_array_names_the_muscle():
    with pytest.raises(ValueError) as e:
        hb.run(spec(F0=[1000.0, float("nan")]), backend="cpu-f64")
    assert "muscle 1" in str(e.value) and "F0" in str(e.value), str(e.value)


def test_none_is_refused_naming_the_key():
    with pytest.raises(ValueError) as e:
        hb.run(spec(F0=None), backend="cpu-f64")
    assert "params.F0" in str(e.value) and "None" in str(e.value), str(e.value)


def test_a_dict_spec_runs_as_its_toml_file_does(tmp_path):
    s = spec(F0=np.array([900.0, 1100.0]), L0=0.1)
    r = hb.run(s, backend="cpu-f64")
    f = tmp_path / "spec.toml"
    f.write_text(
        'model = "martins1998"\nmuscles = 2\n[params]\nF0 = [900.0, 1100.0]\nL0 = 0.1\n'
        "[protocol]\nduration = 0.01\ndt = 0.001\n"
        '[protocol.length]\nkind = "constant"\nvalue = 1.0\nrelative = true\n'
        '[protocol.excitation]\nkind = "constant"\nvalue = 0.5\n'
    )
    r2 = hb.run(str(f), backend="cpu-f64")
    assert np.array_equal(r.summaries["peak_force"], r2.summaries["peak_force"])


def test_merge_refuses_a_bare_string(tmp_path):
    for bad in [str(tmp_path / "state.bin"), b"bytes", tmp_path]:
        with pytest.raises(TypeError) as e:
            hb.merge(bad)
        assert "list" in str(e.value), str(e.value)


def test_a_string_naming_an_existing_file_is_a_path(tmp_path):
    d = tmp_path / "a=b"
    d.mkdir()
    f = d / "spec.toml"
    f.write_text(
        'model = "martins1998"\nmuscles = 1\n[protocol]\nduration = 0.01\ndt = 0.001\n'
        '[protocol.length]\nkind = "constant"\nvalue = 1.0\nrelative = true\n'
        '[protocol.excitation]\nkind = "constant"\nvalue = 0.5\n'
    )
    assert "=" in str(f)
    r = hb.run(str(f), backend="cpu-f64")
    assert r.n == 1


def test_a_session_refuses_several_muscles():
    # a three-muscle spec silently used muscle 0 before (issue 28)
    s = spec(F0=1000.0)
    s["muscles"] = 3
    with pytest.raises(ValueError) as e:
        hb.Session(s, ["F0"], objective="peak_force", backend="cpu-f64")
    msg = str(e.value)
    assert "`muscles`" in msg and "one muscle" in msg and "3" in msg, msg
    # one muscle (or `muscles` left out) is a session
    s["muscles"] = 1
    hb.Session(s, ["F0"], objective="peak_force", backend="cpu-f64")
