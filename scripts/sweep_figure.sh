#!/usr/bin/env bash
# Regenerates the benchmark figure of docs/cli.md, docs/sweep_mujoco.png (and the
# table docs/sweep_mujoco.txt): a release build, then
#   hillbatch bench --sweep --model mujoco --out docs/sweep_mujoco.png
# over SIZES (default 100,1000,10000,100000,1000000) on cpu-f64, cpu-f32
# and gpu. Run it on an idle machine; extra arguments go to `bench`
# (e.g. --backends cpu-f32,gpu). HILLBATCH_BIN=path runs that binary
# instead of building target/release/hillbatch.
set -euo pipefail
cd "$(dirname "$0")/.."
SIZES=${SIZES:-100,1000,10000,100000,1000000}
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    export XDG_RUNTIME_DIR=/tmp/xdg-${USER:-user}
    mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
fi
BIN=${HILLBATCH_BIN:-}
if [ -z "$BIN" ]; then
    cargo build --release --bin hillbatch
    BIN=target/release/hillbatch
fi
mkdir -p docs
"$BIN" bench --sweep --model mujoco --sizes "$SIZES" \
    --out docs/sweep_mujoco.png "$@" | tee docs/sweep_mujoco.txt
