#!/bin/bash
# A robustness sweep on a Slurm cluster: one array task per shard, then one merge.
#
#   export SCENARIO=my.toml SAMPLES=1000000 SEED=0 OUT=$PWD/sweep-out   # see below
#   jid=$(sbatch --parsable --array=1-64 tools/slurm/sweep.sbatch)
#   sbatch --dependency=afterok:$jid --wrap "armhand merge $OUT/shard-* --out $OUT/merged"
#
# Task K of an array 1-N runs `armhand sweep … --shard K/N` into $OUT/shard-K (K zero-padded);
# every task computes its own disjoint part of the same sweep (sample i depends only on the
# seed and i), so `armhand merge` gives exactly the files of the sweep run on one machine.
# Each task passes --resume: a task that is preempted, requeued or killed at its time limit
# continues from its journal when it runs again, and a task that already finished does
# nothing. `armhand merge` refuses shards of another sweep and names the missing ones.
#
# Settings (environment variables, exported before sbatch; Slurm passes them on):
#   ARMHAND   the armhand binary              (default: armhand on PATH)
#   SCENARIO  scenario file                   (default: none, the embedded paper scenario)
#   SAMPLES   sample count                    (default: 100000; leave empty for corners/grid)
#   SEED      base seed                       (default: 0)
#   METHOD    monte-carlo, latin-hypercube, corners, grid (default: the scenario's)
#   OUT       output folder of the shards     (default: ./sweep-out)
#
#SBATCH --job-name=armhand-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem-per-cpu=256M
#SBATCH --time=02:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=armhand-sweep-%A_%a.log

set -euo pipefail

ARMHAND=${ARMHAND:-armhand}
SAMPLES=${SAMPLES-100000}
SEED=${SEED:-0}
OUT=${OUT:-$PWD/sweep-out}

: "${SLURM_ARRAY_TASK_ID:?submit as an array job: sbatch --array=1-N $0}"
K=$SLURM_ARRAY_TASK_ID
N=${SLURM_ARRAY_TASK_COUNT:?}
if [ "${SLURM_ARRAY_TASK_MIN:-1}" != 1 ] || [ "${SLURM_ARRAY_TASK_MAX:-$N}" != "$N" ]; then
    echo "the array must be 1-N (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?})" >&2
    exit 2
fi

args=(sweep)
[ -n "${SCENARIO:-}" ] && args+=("$SCENARIO")
[ -n "$SAMPLES" ] && args+=(--samples "$SAMPLES")
[ -n "${METHOD:-}" ] && args+=(--method "$METHOD")
args+=(--seed "$SEED" --shard "$K/$N" --threads "${SLURM_CPUS_PER_TASK:-1}" --resume --quiet)
args+=(--out "$(printf '%s/shard-%04d' "$OUT" "$K")")

mkdir -p "$OUT"
echo "$(date -Is) task $K/$N: $ARMHAND ${args[*]}"
"$ARMHAND" "${args[@]}"
echo "$(date -Is) task $K/$N: done"
