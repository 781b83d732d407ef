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
"$root/tools/build_wheel.sh" "$work/wheels"
wheel=$(ls "$work"/wheels/hillbatch-*.whl | head -n 1)
echo "wheel: $(basename "$wheel")"
case "$(basename "$wheel")" in
  *-cp39-abi3-*) ;;
  *) echo "not an abi3 (cp39) wheel: $wheel" >&2; exit 1 ;;
esac
if [ "$(uname -m)" = x86_64 ]; then
    so=$(mktemp -d)
    python3 -m zipfile -e "$wheel" "$so"
    ls "$so"/hillbatch/_hillbatch*.so "$so"/hillbatch/_simd/*/_hillbatch*.so
    # the copy every x86-64 CPU loads has no AVX-512 register (dependencies
    # such as memchr carry AVX2 paths of their own behind run-time
    # detection, so ymm registers are counted, not refused)
    objdump -d "$so"/hillbatch/_hillbatch*.so > "$so/dis.txt"
    zmm=$(grep -cE '%zmm[0-9]' "$so/dis.txt" || true)
    ymm=$(grep -cE '%ymm[0-9]' "$so/dis.txt" || true)
    echo "baseline copy: instructions on AVX-512 registers: $zmm; on AVX registers (run-time dispatched paths of dependencies): $ymm"
    [ "$zmm" = 0 ] || { echo "the wheel's baseline copy needs AVX-512" >&2; exit 1; }
    objdump -d "$so"/hillbatch/_simd/x86-64-v4/_hillbatch*.so > "$so/dis4.txt"
    echo "x86-64-v4 copy: instructions on AVX-512 registers: $(grep -cE '%zmm[0-9]' "$so/dis4.txt" || true)"
fi
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet "$wheel"
# run from an empty directory, so that the checkout's python/ is not imported
cd "$work"
for simd in auto baseline; do
HILLBATCH_SIMD=$simd "$work/venv/bin/python" - <<'PY'
import hillbatch as hb, os
print("HILLBATCH_SIMD=" + os.environ["HILLBATCH_SIMD"] + ": imported", hb.__file__, "with lanes for", hb.SIMD)
assert "/venv/" in hb.__file__, hb.__file__
want = {"baseline": "x86-64"}.get(os.environ["HILLBATCH_SIMD"])
if want is None:
    from hillbatch._simd import LEVELS, cpu_flags
    flags = cpu_flags()
    want = next((level for level, needs in LEVELS if needs <= flags), "x86-64")
assert hb.SIMD == want, (hb.SIMD, want)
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
done
