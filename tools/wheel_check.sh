#!/usr/bin/env bash
# Builds the Python package's release wheel (abi3, one wheel for CPython
# >= 3.9) and installs it with pip into a fresh virtual environment that has
# no Rust and no checkout on its path, then runs a spec through it
# (issue 29: a wheel built here installs elsewhere).
#
#   tools/wheel_check.sh [WORKDIR]     (default: a temporary directory)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d)}
mkdir -p "$work/wheels"
# A wheel is for other machines: built for the x86-64 baseline (SSE2), not
# for this CPU. RUSTFLAGS overrides .cargo/config.toml's `target-cpu=native`
# (which local builds keep: the lanes' width is chosen when `wide` is
# compiled, see BENCHMARKS.md "SIMD width"), and the check below finds no
# AVX-512 register in the extension.
case "$(uname -m)" in
  x86_64) export RUSTFLAGS="-C target-cpu=x86-64" ;;
esac
# the build's own environment: maturin from the repository's venv if there
# is one, else from PATH
if [ -x "$root/.venv/bin/maturin" ]; then maturin="$root/.venv/bin/maturin"; else maturin=maturin; fi
"$maturin" build --release -m "$root/python/Cargo.toml" --out "$work/wheels" >&2
wheel=$(ls "$work"/wheels/hillbatch-*.whl | head -n 1)
echo "wheel: $(basename "$wheel")"
case "$(basename "$wheel")" in
  *-cp39-abi3-*) ;;
  *) echo "not an abi3 (cp39) wheel: $wheel" >&2; exit 1 ;;
esac
if [ "$(uname -m)" = x86_64 ]; then
    so=$(mktemp -d)
    python3 -m zipfile -e "$wheel" "$so"
    # AVX-512 registers: none in a baseline build (dependencies such as
    # memchr carry AVX2 paths of their own behind run-time detection, so
    # ymm registers are counted, not refused)
    objdump -d "$so"/hillbatch/_hillbatch*.so > "$so/dis.txt"
    zmm=$(grep -cE '%zmm[0-9]' "$so/dis.txt" || true)
    ymm=$(grep -cE '%ymm[0-9]' "$so/dis.txt" || true)
    echo "instructions on AVX-512 registers: $zmm; on AVX registers (run-time dispatched paths of dependencies): $ymm"
    [ "$zmm" = 0 ] || { echo "the wheel needs AVX-512: not built for the x86-64 baseline" >&2; exit 1; }
fi
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet "$wheel"
# run from an empty directory, so that the checkout's python/ is not imported
cd "$work"
"$work/venv/bin/python" - <<'PY'
import hillbatch as hb, os
print("imported", hb.__file__)
assert "/venv/" in hb.__file__, hb.__file__
r = hb.run({
    "model": "martins1998",
    "muscles": 8,
    "protocol": {
        "duration": 0.2, "dt": 0.001,
        "length": {"kind": "constant", "value": 0.1},
        "excitation": {"kind": "pulse", "low": 0.0, "high": 1.0, "t_on": 0.05, "t_off": 0.15},
    },
}, backend="cpu-f64")
peak = r.summaries["peak_force"]
print("hb.run: 8 martins1998 muscles on cpu-f64, peak force [N]:", float(peak.min()), "to", float(peak.max()))
assert len(peak) == 8 and (peak > 500.0).all(), peak
PY
