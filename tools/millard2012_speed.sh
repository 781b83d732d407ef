#!/bin/sh
# millard2012's speed before and after a change, in one sitting (issue 26).
#
#   tools/millard2012_speed.sh BEFORE_BIN AFTER_BIN [BEFORE_STEPS]
#
# 1. `hillbatch bench --model millard2012 --muscles 100000 --json` of both
#    binaries on cpu-f64, cpu-f32 and gpu: AFTER at the issue's 1000 steps,
#    BEFORE at BEFORE_STEPS (default 50: its 1000-step run takes about an
#    hour; a bench rate does not depend on the step count beyond the
#    first steps' set-up). One JSON line per backend, as bench prints them.
# 2. Shared against distinct curves, AFTER only: `hillbatch run` of 20 000
#    muscles on cpu-f64, one thread (RAYON_NUM_THREADS=1), the per-core
#    protocol of tools/opensim_per_core.py, all muscles at the defaults (one
#    curve set) and then with `[spread] fraction = 0.2` (every parameter
#    spread, so every muscle has curves of its own); the rate `run` prints.
set -eu
before=$1
after=$2
before_steps=${3:-50}
echo "machine: $(uname -m), $(nproc) cores; $(date -u +%Y-%m-%dT%H:%M:%SZ)"
for b in cpu-f64 cpu-f32 gpu; do
    echo "before ($before, $before_steps steps) $b:"
    "$before" bench --model millard2012 --muscles 100000 --steps "$before_steps" \
        --backends "$b" --json | grep '^{'
    echo "after ($after, 1000 steps) $b:"
    "$after" bench --model millard2012 --muscles 100000 --steps 1000 \
        --backends "$b" --json | grep '^{'
done
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
spec() {
    cat <<EOF
model = "millard2012"
muscles = 20000
[params]
F_max = 1000.0
l_opt = 0.1
l_slack = 0.2
[protocol]
duration = 0.1
dt = 0.001
integrator = "rk4"
[protocol.length]
kind = "constant"
value = 0.30
[protocol.excitation]
kind = "pulse"
low = 0.1
high = 1.0
t_on = 0.02
t_off = 0.07
EOF
}
spec > "$dir/shared.toml"
{ printf 'seed = 42\n'; spec; printf '[spread]\nfraction = 0.2\n'; } > "$dir/distinct.toml"
for c in shared distinct; do
    printf '%s curves, cpu-f64, 1 thread: ' "$c"
    RAYON_NUM_THREADS=1 "$after" run "$dir/$c.toml" --backend cpu-f64 2>/dev/null \
        | grep -o '([0-9.e+-]* muscle-steps/s)'
done
