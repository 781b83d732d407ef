#!/usr/bin/env bash
# The CPU-lanes table of BENCHMARKS.md (issue 15), in one run on an idle
# machine: for every model
#   1. hillbatch bench --model M --muscles N --steps S --json
#      (the three backends: cpu-f64 and cpu-f32 lanes, gpu);
#   2. hillbatch bench --model M --muscles NS --steps S --json
#      --backends cpu-f64-scalar,cpu-f32-scalar   (the one-muscle-at-a-time
#      path beside it, at a smaller N: its rate does not depend on N once the
#      two threads have work, and at N = 1e5 it would take most of an hour);
# then prints the markdown table (rates in muscle-steps/s).
# Usage: scripts/bench_lanes.sh OUTDIR  (JSON lines in OUTDIR/*.json)
# Environment: HILLBATCH_BIN [target/debug/hillbatch], N [100000],
# NS [20000], STEPS [1000]; per-model overrides for the slowest model
# MILLARD_STEPS [50] and MILLARD_NS [2000] (at N = 1e5 and 1000 steps
# millard2012 alone takes over an hour: 1.2e5 muscle-steps/s in f64 and
# 4.6e4 on llvmpipe).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: scripts/bench_lanes.sh OUTDIR}
mkdir -p "$out"
BIN=${HILLBATCH_BIN:-target/debug/hillbatch}
N=${N:-100000}
NS=${NS:-20000}
STEPS=${STEPS:-1000}
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    export XDG_RUNTIME_DIR=/tmp/xdg-${USER:-user}
    mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
fi
models=${MODELS:-$("$BIN" models | awk '/^[a-z]/ {print $1}' | grep -v chain)}
for m in $models; do
    steps=$STEPS ns=$NS
    if [ "$m" = millard2012 ]; then steps=${MILLARD_STEPS:-50}; ns=${MILLARD_NS:-2000}; fi
    echo "== $m: N=$N steps=$steps (lanes, gpu); N=$ns (scalar)" >&2
    "$BIN" bench --model "$m" --muscles "$N" --steps "$steps" --json > "$out/$m.json"
    "$BIN" bench --model "$m" --muscles "$ns" --steps "$steps" --json \
        --backends cpu-f64-scalar,cpu-f32-scalar > "$out/$m.scalar.json"
done
python3 - "$out" $models <<'PY'
import json, sys
out, models = sys.argv[1], sys.argv[2:]
def rows(path):
    return {r["backend"]: r for r in map(json.loads, open(path)) if r.get("backend")}
print("| model | N (lanes, gpu) | steps | cpu-f64 lanes | cpu-f32 lanes | gpu (llvmpipe) | cpu-f32 / gpu | N (scalar) | cpu-f64 scalar | cpu-f32 scalar | f64 lanes / scalar | cpu-f32 max rel err | gpu max rel err |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
for m in models:
    a, s = rows(f"{out}/{m}.json"), rows(f"{out}/{m}.scalar.json")
    r = lambda d, b: d[b]["muscle_steps_per_s"]
    print(f"| {m} | {a['cpu-f64']['muscles']:.0e} | {a['cpu-f64']['steps']} | {r(a,'cpu-f64'):.3g} | {r(a,'cpu-f32'):.3g} | {r(a,'gpu'):.3g} | "
          f"{r(a,'cpu-f32')/r(a,'gpu'):.2f}× | {s['cpu-f64-scalar']['muscles']:.0e} | {r(s,'cpu-f64-scalar'):.3g} | {r(s,'cpu-f32-scalar'):.3g} | "
          f"{r(a,'cpu-f64')/r(s,'cpu-f64-scalar'):.1f}× | {a['cpu-f32']['max_rel_err_vs_f64']:.1e} | {a['gpu']['max_rel_err_vs_f64']:.1e} |")
PY
