#!/usr/bin/env bash
# Builds the Python package's release wheel (abi3: one wheel for CPython
# >= 3.9) into OUTDIR. On x86-64 the extension is compiled three times, for
# the baseline (SSE2), x86-64-v3 (AVX2, FMA) and x86-64-v4 (AVX-512), and
# the three go into one wheel (tools/wheel_merge.py): `import hillbatch`
# loads the widest this CPU runs (python/hillbatch/_simd.py), so the wheel
# installs on any x86-64 machine and keeps the lanes of the machine it meets.
#
#   tools/build_wheel.sh OUTDIR
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=${1:?usage: tools/build_wheel.sh OUTDIR}
mkdir -p "$out"
out=$(cd "$out" && pwd)
if [ -x "$root/.venv/bin/maturin" ]; then maturin="$root/.venv/bin/maturin"; else maturin=maturin; fi
if [ -x "$root/.venv/bin/python" ]; then py="$root/.venv/bin/python"; else py=python3; fi
if [ "$(uname -m)" != x86_64 ]; then
    "$maturin" build --release -m "$root/python/Cargo.toml" --out "$out" >&2
    exit 0
fi
parts=$(mktemp -d)
for level in x86-64 x86-64-v3 x86-64-v4; do
    # RUSTFLAGS overrides .cargo/config.toml's level; one target directory
    # per level, so that each keeps its own build
    RUSTFLAGS="-C target-cpu=$level" CARGO_TARGET_DIR="$root/target/wheel-$level" \
        "$maturin" build --release -m "$root/python/Cargo.toml" --out "$parts/$level" >&2
done
"$py" "$root/tools/wheel_merge.py" "$parts"/x86-64/hillbatch-*.whl \
    "x86-64-v3=$(ls "$parts"/x86-64-v3/hillbatch-*.whl)" \
    "x86-64-v4=$(ls "$parts"/x86-64-v4/hillbatch-*.whl)" --out "$out"
rm -rf "$parts"
