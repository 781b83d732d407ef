#!/bin/bash
# Monte Carlo study as a Slurm job array: 16 shards of one population, then
# a dependent job merges them into exactly the statistics of one run.
#
#   sbatch examples/slurm_montecarlo.sh            # submits the array and the merge
#
# Each array task runs shard $SLURM_ARRAY_TASK_ID of $SHARDS (0-based) and
# writes its results, state.bin included, to $OUT/shard_<k>; the merge job
# reads every $OUT/shard_*/state.bin and writes the merged study to $OUT/merged.
# Every shard draws its muscles from the same (seed, index) streams and sets
# its histogram edges from the same pilot muscles, so the split does not
# change a single sample and the merged quantiles equal one run's.
#SBATCH --job-name=hillbatch-mc
#SBATCH --array=0-15
#SBATCH --cpus-per-task=8
#SBATCH --mem=8G
#SBATCH --time=02:00:00
#SBATCH --output=mc_%A_%a.log
set -euo pipefail

SPEC=${SPEC:-examples/gastrocnemius_mc.toml}
SAMPLES=${SAMPLES:-10000000}
SEED=${SEED:-2024}
SHARDS=${SHARDS:-16}                 # keep equal to the --array size
BACKEND=${BACKEND:-auto}             # gpu on GPU nodes (add #SBATCH --gres=gpu:1)
OUT=${OUT:-mc_results}
HILLBATCH=${HILLBATCH:-hillbatch}    # or target/release/hillbatch

if [[ -z "${SLURM_ARRAY_TASK_ID:-}" ]]; then
    echo "not inside a job array: submit with sbatch" >&2
    exit 1
fi

K=$SLURM_ARRAY_TASK_ID
"$HILLBATCH" montecarlo "$SPEC" --samples "$SAMPLES" --seed "$SEED" \
    --backend "$BACKEND" --shard "$K/$SHARDS" --out "$OUT/shard_$K"

# task 0 submits the merge, to run once the whole array is done
if [[ "$K" == "0" ]]; then
    sbatch --dependency=afterok:"$SLURM_ARRAY_JOB_ID" --job-name=hillbatch-mc-merge \
        --output=mc_%j_merge.log \
        --wrap="$HILLBATCH merge $OUT/shard_*/state.bin --out $OUT/merged"
fi
