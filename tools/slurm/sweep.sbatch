#!/bin/bash
# A robustness sweep on a Slurm cluster: one array task per shard, then one merge.
# tools/slurm/test-local.sh runs exactly these commands on a one-node Slurm (CI does).
#
#   export ARMHAND=$PWD/target/release/armhand SCENARIO=my.toml SAMPLES=1000000 SEED=0 \
#          SHARDS=64 OUT=$PWD/sweep-out
#   jid=$(sbatch --parsable --array=1-$SHARDS tools/slurm/sweep.sbatch)
#   sbatch --dependency=afterany:$jid tools/slurm/sweep.sbatch merge
#
# Task K runs `armhand sweep … --shard K/$SHARDS --resume` into $OUT/shard-K (K zero-padded to
# four digits); every task computes its own disjoint part of the same sweep (sample i depends only
# on the seed and i), so `armhand merge` gives exactly the files of the sweep run on one machine.
# --resume: a task that is preempted, requeued or killed at its time limit continues from its
# journal when it runs again, and a task that already finished does nothing. Any subset of the
# tasks can be (re)submitted, e.g. `sbatch --array=7 tools/slurm/sweep.sbatch` for shard 7/64.
#
# The merge job (`… sweep.sbatch merge`) runs after every task has ended, however it ended
# (afterany: a cancelled or failed task does not leave it pending forever), and `armhand merge`
# checks completeness itself: with a shard missing or unfinished it writes nothing, names the
# shard and exits 2 (the job fails). See docs/sweep.md, "When a task fails".
#
# Settings (environment variables, exported before sbatch; Slurm passes them on):
#   ARMHAND   the armhand binary              (default: armhand on PATH)
#   SCENARIO  scenario file                   (default: none, the embedded paper scenario)
#   SAMPLES   sample count                    (default: 100000; leave empty for corners/grid)
#   SEED      base seed                       (default: 0)
#   METHOD    monte-carlo, latin-hypercube, corners, grid (default: the scenario's)
#   SHARDS    shard count N of the sweep      (default: the array's size, the array being 1-N)
#   OUT       output folder of the shards     (default: ./sweep-out); the merge writes $OUT/merged
#
# Resources: the defaults below run on a 2-CPU node; the submitter overrides each on the sbatch
# command line (`sbatch -c 32 --mem-per-cpu=512M -t 8:00:00 …`) or, for memory and time, in the
# environment (SBATCH_MEM_PER_CPU, SBATCH_TIMELIMIT). Each task runs one thread per CPU it got.
#
#SBATCH --job-name=armhand-sweep
#SBATCH --cpus-per-task=2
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

if ! command -v "$ARMHAND" >/dev/null; then
    echo "armhand not found: '$ARMHAND' (export ARMHAND=/path/to/armhand before sbatch)" >&2
    exit 2
fi

if [ "${1:-}" = merge ]; then
    shopt -s nullglob
    shards=("$OUT"/shard-*)
    echo "$(date -Is) merge: $ARMHAND merge ${#shards[@]} shards of $OUT --out $OUT/merged"
    "$ARMHAND" merge "${shards[@]}" --out "$OUT/merged"
    echo "$(date -Is) merge: done"
    exit 0
fi

: "${SLURM_ARRAY_TASK_ID:?submit as an array job: sbatch --array=1-N $0 (or $0 merge)}"
K=$SLURM_ARRAY_TASK_ID
if [ -n "${SHARDS:-}" ]; then
    N=$SHARDS
    if ! [ "$K" -ge 1 ] 2>/dev/null || ! [ "$K" -le "$N" ] 2>/dev/null; then
        echo "array task $K is not a shard of SHARDS=$N (1..$N)" >&2
        exit 2
    fi
else
    N=${SLURM_ARRAY_TASK_COUNT:?}
    if [ "${SLURM_ARRAY_TASK_MIN:-1}" != 1 ] || [ "${SLURM_ARRAY_TASK_MAX:-$N}" != "$N" ]; then
        echo "without SHARDS the array must be 1-N (got ${SLURM_ARRAY_TASK_MIN:-?}-${SLURM_ARRAY_TASK_MAX:-?});" \
            "to (re)submit some tasks of a sweep of N shards, export SHARDS=N" >&2
        exit 2
    fi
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
