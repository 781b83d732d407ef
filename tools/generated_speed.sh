#!/usr/bin/env bash
# Hand-written against generated WGSL (issue 25, item 6), in one sitting:
# `hillbatch bench` on each generated model's workload (W1; W-mujoco for
# mujoco, W-lifemod-pid for lifemod-pid), N = 1e5, on the gpu backend,
# the two shader sources alternated REPS times. Prints one line per run and
# the median muscle-steps/s of each.
#   [MODELS="m1 m2"] tools/generated_speed.sh [path/to/hillbatch] [steps] [reps]
set -euo pipefail
B=${1:-target/release/hillbatch}
STEPS=${2:-1000}
REPS=${3:-3}
MODELS=${MODELS:-"martins1998 degroote2016 linear-hill mujoco lifemod-simple lifemod-hill thelen2003 haeufle2014 lifemod-pid lsdyna-mat15"}
printf '%-16s %-12s %s\n' model shader "muscle-steps/s (runs) -> median"
for m in $MODELS; do
  hw=(); gen=()
  for ((r = 0; r < REPS; r++)); do
    hw+=("$("$B" bench --model "$m" --muscles 100000 --steps "$STEPS" --backends gpu --json 2>/dev/null | python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())["muscle_steps_per_s"])')")
    gen+=("$(HILLBATCH_WGSL=generated "$B" bench --model "$m" --muscles 100000 --steps "$STEPS" --backends gpu --json 2>/dev/null | python3 -c 'import json,sys; print(json.loads(sys.stdin.readline())["muscle_steps_per_s"])')")
  done
  python3 - "$m" "${hw[*]}" "${gen[*]}" <<'PY'
import statistics, sys
m, hw, gen = sys.argv[1], [float(x) for x in sys.argv[2].split()], [float(x) for x in sys.argv[3].split()]
mh, mg = statistics.median(hw), statistics.median(gen)
f = lambda v: " ".join(f"{x:.3e}" for x in v)
print(f"{m:<16} hand-written {f(hw)} -> {mh:.3e}")
print(f"{m:<16} generated    {f(gen)} -> {mg:.3e}  (generated/hand-written {mg / mh:.3f})")
PY
done
