#!/usr/bin/env bash
# Real-GPU figures of hillbatch in one short call (issue 15), for a machine
# with an NVIDIA GPU and no network:
#   1. `nvidia-smi -L`, the commit and the CPU;
#   2. for every model: hillbatch bench --model M --muscles N --steps S --json
#      (cpu-f64, cpu-f32, gpu);
#   3. hillbatch bench --sweep --model mujoco --out OUTDIR/sweep_gpu.png;
#   4. BENCHMARKS.md-ready markdown rows (model | cpu-f64 | cpu-f32 | gpu,
#      muscle-steps/s) naming the card, the CPU and the commit.
# Each call runs under `timeout`, all of them within a total budget.
#
# It runs a prebuilt binary (target/release/hillbatch, or HILLBATCH_BIN):
# build it where the crates are (`cargo build --release`) and carry it along
# (stripped it is about 15 MB: `strip -o target/release/hillbatch.stripped
# target/release/hillbatch`, then HILLBATCH_BIN=target/release/hillbatch.stripped;
# the unstripped binary with debug = 1 is far larger).
# Without one it tries `cargo build --release --offline` and says so. The
# binary is built for x86-64-v3 (.cargo/config.toml): on a CPU without
# AVX2/FMA it stops with an error naming the features (or, before AVX, dies
# of SIGILL, which this script reports).
#
# Usage: tools/gpu_bench.sh [OUTDIR]   (default: $OUT, else ./gpu_bench_out)
# Environment (defaults in brackets):
#   HILLBATCH_BENCH_N       muscles per model [100000]
#   HILLBATCH_BENCH_STEPS   1 ms steps [1000]
#   HILLBATCH_BENCH_SIZES   sweep sizes [100,1000,10000,100000,1000000]
#   HILLBATCH_BENCH_MODELS  space-separated model ids [every model]
#   HILLBATCH_BENCH_CALL_S  timeout of one call, s [60] (a model that runs over
#                           it is measured once more at N/100, and its row says so)
#   HILLBATCH_BENCH_TOTAL_S budget of all calls, s [480]
#   HILLBATCH_BIN           the binary [target/release/hillbatch]
#   HILLBATCH_COMMIT        the commit to name [git rev-parse --short HEAD, else unknown]
# Locally on llvmpipe, small:  HILLBATCH_BENCH_N=2000 HILLBATCH_BENCH_STEPS=50 \
#   HILLBATCH_BENCH_SIZES=100,1000 tools/gpu_bench.sh /tmp/gb
set -u
cd "$(dirname "$0")/.."

outdir=${1:-${OUT:-./gpu_bench_out}}
mkdir -p "$outdir"
N=${HILLBATCH_BENCH_N:-100000}
STEPS=${HILLBATCH_BENCH_STEPS:-1000}
SIZES=${HILLBATCH_BENCH_SIZES:-100,1000,10000,100000,1000000}
CALL_S=${HILLBATCH_BENCH_CALL_S:-60}
TOTAL_S=${HILLBATCH_BENCH_TOTAL_S:-480}
BIN=${HILLBATCH_BIN:-target/release/hillbatch}
t_start=$SECONDS

if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
    export XDG_RUNTIME_DIR=/tmp/xdg-${USER:-user}
    mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
fi

echo "== gpu_bench: N=$N steps=$STEPS sweep sizes $SIZES, $CALL_S s per call, $TOTAL_S s in all; output in $outdir"
if [ -x "$BIN" ]; then
    echo "binary: $BIN (prebuilt, $(date -u -r "$BIN" '+%Y-%m-%d %H:%M UTC' 2>/dev/null || echo 'date unknown'))"
elif command -v cargo >/dev/null 2>&1; then
    echo "binary: no prebuilt $BIN; trying cargo build --release --offline (needs the crates here)"
    if ! timeout "$TOTAL_S" cargo build --release --offline --bin hillbatch; then
        echo "error: no prebuilt $BIN and cargo build --release --offline failed: build it where the crates are and carry target/release/hillbatch"
        exit 1
    fi
    BIN=target/release/hillbatch
else
    echo "error: no prebuilt $BIN and no cargo: build it (cargo build --release) and carry target/release/hillbatch"
    exit 1
fi

card=$(nvidia-smi -L 2>/dev/null)
if [ -n "$card" ]; then
    echo "nvidia-smi -L:"
    echo "$card"
    card=$(echo "$card" | head -n 1 | sed -e 's/^GPU [0-9]*: //' -e 's/ (UUID.*//')
else
    echo "nvidia-smi -L: not available (no NVIDIA driver?); the card is the adapter bench reports"
    card=""
fi
if [ -z "${HILLBATCH_COMMIT:-}" ]; then
    HILLBATCH_COMMIT=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
fi
export HILLBATCH_COMMIT
echo "commit: $HILLBATCH_COMMIT"
cpu=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo 2>/dev/null | head -n 1)
echo "cpu: ${cpu:-unknown} ($(nproc 2>/dev/null || echo '?') threads)"
"$BIN" info 2>&1 | sed 's/^/  /'

MODELS=${HILLBATCH_BENCH_MODELS:-$("$BIN" bench --help | sed -n 's/^Models: //p' | tr -d ',')}
if [ -z "$MODELS" ]; then
    echo "error: no model list from $BIN bench --help"
    exit 1
fi

# runs "$@" under the per-call timeout and what is left of the budget;
# returns 124 at once when the budget is spent
budgeted() {
    local left=$((TOTAL_S - (SECONDS - t_start)))
    if [ "$left" -lt 5 ]; then
        return 124
    fi
    local t=$CALL_S
    [ "$left" -lt "$t" ] && t=$left
    timeout -k 5 "$t" "$@"
}

# the value of a JSON key in one line of bench --json (keys in any order)
field() {
    echo "$1" | grep -o "\"$2\":\"[^\"]*\"\|\"$2\":[^,}]*" | head -n 1 | sed -e "s/^\"$2\"://" -e 's/^"//' -e 's/"$//'
}

# muscle-steps/s as 2.25e6
sci() {
    printf '%.2e' "$1" | sed -e 's/e+0*\([0-9]\)/e\1/' -e 's/e-0*\([0-9]\)/e-\1/'
}

# bench_model M N: one bench call; sets rc and the rate array
declare -A rate=()
bench_model() {
    local m=$1 n=$2 line b
    echo "== $m: bench --muscles $n --steps $STEPS --json"
    budgeted "$BIN" bench --model "$m" --muscles "$n" --steps "$STEPS" --json \
        >"$outdir/bench_$m.jsonl" 2>"$outdir/bench_$m.err"
    rc=$?
    cat "$outdir/bench_$m.jsonl"
    rate=()
    while IFS= read -r line; do
        [ -z "$line" ] && continue
        b=$(field "$line" backend)
        rate[$b]=$(sci "$(field "$line" muscle_steps_per_s)")
        [ "$b" = gpu ] && adapter=$(field "$line" device)
    done <"$outdir/bench_$m.jsonl"
}

rows=()
adapter=""
for m in $MODELS; do
    bench_model "$m" "$N"
    why=""
    # a model too slow for N in one call (millard2012's CPU paths) is
    # measured once more at N/100, and its row says so
    if [ "$rc" -eq 124 ] || [ "$rc" -eq 137 ]; then
        small=$((N / 100))
        [ "$small" -lt 1 ] && small=1
        echo "   $m: timed out at N = $N ($CALL_S s); once more at N = $small"
        bench_model "$m" "$small"
        why="N = $small: N = $N took over $CALL_S s"
    fi
    case $rc in
        0) ;;
        124|137) why="${why:+$why; }timed out" ;;
        132) why="${why:+$why; }SIGILL: the binary's instruction set (x86-64-v3) is not this CPU's" ;;
        *) why="${why:+$why; }failed (rc $rc): $(tail -n 1 "$outdir/bench_$m.err")" ;;
    esac
    [ -n "$why" ] && echo "   $m: $why"
    row="| $m${why:+ ($why)} | ${rate[cpu-f64]:-—} | ${rate[cpu-f32]:-—} | ${rate[gpu]:-—} |"
    rows+=("$row")
done

echo "== sweep: bench --sweep --model mujoco --sizes $SIZES --steps $STEPS --out $outdir/sweep_gpu.png"
budgeted "$BIN" bench --sweep --model mujoco --sizes "$SIZES" --steps "$STEPS" --max-seconds 10 \
    --out "$outdir/sweep_gpu.png" >"$outdir/sweep_gpu.txt" 2>"$outdir/sweep_gpu.err"
rc=$?
cat "$outdir/sweep_gpu.txt"
[ "$rc" -ne 0 ] && echo "   sweep: rc $rc: $(tail -n 2 "$outdir/sweep_gpu.err")"

echo
echo "== BENCHMARKS.md rows"
{
    if [ -n "$card" ]; then
        gpu_name="$card${adapter:+ (wgpu adapter: $adapter)}"
    else
        gpu_name="${adapter:-unknown}"
    fi
    echo "GPU: $gpu_name; CPU: ${cpu:-unknown}, $(nproc 2>/dev/null || echo '?') threads; commit $HILLBATCH_COMMIT;"
    echo "\`hillbatch bench --model M --muscles $N --steps $STEPS --json\` (W1, W-mujoco for mujoco, W-lifemod-pid for lifemod-pid), muscle-steps/s:"
    echo
    echo "| model | cpu-f64 | cpu-f32 | gpu |"
    echo "|---|---|---|---|"
    printf '%s\n' "${rows[@]}"
} | tee "$outdir/benchmarks_rows.md"
echo
echo "== done in $((SECONDS - t_start)) s; files in $outdir"
