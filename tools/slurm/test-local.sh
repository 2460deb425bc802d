#!/usr/bin/env bash
# The Slurm path of a sweep, run for real on a one-node Slurm started on this machine.
#
#   tools/slurm/test-local.sh          (as root on Debian; installs slurm-wlm and munge)
#
# It installs Debian's slurm-wlm and munge if missing, writes a one-node slurm.conf for this
# machine (its CPUs and memory) into a private folder, starts its own munged, slurmctld and slurmd
# there (other ports, sockets and state than a system Slurm), and stops exactly those processes
# when it ends, also on failure. Then it runs the README's own sbatch lines (read from README.md,
# which must agree with docs/sweep.md) and checks, byte for byte, every file of the merged sweep
# against `armhand sweep` on one machine:
#   1. a 4-task array sweep and its dependent merge;
#   2. the same with one task requeued while it runs (it resumes from its journal);
#   3. the same with one task cancelled while it runs: the merge must end (not hang) and refuse,
#      then docs/sweep.md's recovery (resubmit that task alone, then the merge) must give the bytes.
# It skips, saying why, only where Slurm cannot be installed (not root, no apt-get).
#
# Environment: ARMHAND (default: target/release/armhand, built if missing), SAMPLES (2400: with
# the error-controlled default integrator a task of 600 samples runs long enough to be requeued
# or cancelled mid-run),
# KEEP=1 keeps the work folder.
set -euo pipefail

REPO=$(cd "$(dirname "$0")/../.." && pwd)
SAMPLES=${SAMPLES:-2400}
SHARDS=4
START=$SECONDS

say() { echo "slurm-test: $*"; }
die() {
    say "FAIL: $*"
    exit 1
}

# --- Slurm and munge -------------------------------------------------------------------------
need=()
for b in slurmctld slurmd sbatch munged; do
    command -v "$b" >/dev/null || need+=("$b")
done
if [ ${#need[@]} -gt 0 ]; then
    if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
        say "SKIPPED: Slurm is not installed (${need[*]} missing) and cannot be installed here" \
            "(needs root and apt-get: apt-get install slurm-wlm munge)"
        exit 0
    fi
    say "installing slurm-wlm and munge (apt-get)"
    export DEBIAN_FRONTEND=noninteractive
    if ! { apt-get install -y -q slurm-wlm munge >/dev/null ||
        { apt-get update -q >/dev/null && apt-get install -y -q slurm-wlm munge >/dev/null; }; }; then
        say "SKIPPED: apt-get could not install slurm-wlm and munge"
        exit 0
    fi
fi
[ "$(id -u)" = 0 ] || {
    say "SKIPPED: slurmd must run as root to start jobs (run as root)"
    exit 0
}

# --- the binary ------------------------------------------------------------------------------
if [ -z "${ARMHAND:-}" ]; then
    ARMHAND=$REPO/target/release/armhand
    (cd "$REPO" && cargo build --release --locked -q -p armhand-cli)
fi
[ -x "$ARMHAND" ] || die "no armhand binary at $ARMHAND"
export ARMHAND

# --- a private one-node Slurm ----------------------------------------------------------------
W=$(mktemp -d /tmp/armhand-slurm.XXXXXX)
chmod 700 "$W"
mkdir -p "$W/munge" "$W/state" "$W/spool" "$W/log" "$W/submit"
pids=()
cleanup() {
    local rc=$?
    trap - EXIT INT TERM
    if [ -n "${SLURM_CONF:-}" ] && [ -n "${jobs_submitted:-}" ]; then
        scancel --quiet --user="$(id -un)" 2>/dev/null || true
    fi
    # Stop exactly the daemons this script started, newest first, then wait for each.
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        kill "${pids[i]}" 2>/dev/null || true
    done
    for p in "${pids[@]}"; do
        for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$p" 2>/dev/null || true
    done
    if [ "$rc" != 0 ]; then
        say "logs in $W/log:"
        tail -n 20 "$W"/log/* "$W"/submit/*.log 2>/dev/null || true
    fi
    if [ "${KEEP:-0}" = 1 ] || [ "$rc" != 0 ]; then
        say "work folder kept: $W"
    else
        rm -rf "$W"
    fi
    say "stopped munged, slurmctld and slurmd; $((SECONDS - START)) s in all"
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

host=$(hostname -s)
cpus=$(nproc)
mem_mb=$(awk '/^MemTotal:/ { print int($2 / 1024 * 0.9) }' /proc/meminfo)
port=$((20000 + RANDOM % 20000))

dd if=/dev/urandom of="$W/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$W/munge/munge.key"
cat >"$W/slurm.conf" <<EOF
# One-node Slurm of tools/slurm/test-local.sh: this machine, $cpus CPUs, $mem_mb MB.
ClusterName=armhandtest
SlurmctldHost=$host
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$W/munge/munge.socket
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool/%n
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/log/slurmctld.log
SlurmdLogFile=$W/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
SchedulerType=sched/backfill
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=3600
JobRequeue=1
KillWait=5
NodeName=$host CPUs=$cpus RealMemory=$mem_mb State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF=$W/slurm.conf

munged -F --force --socket="$W/munge/munge.socket" --key-file="$W/munge/munge.key" \
    --pid-file="$W/munge/munged.pid" --seed-file="$W/munge/munged.seed" \
    --log-file="$W/log/munged.log" >/dev/null 2>&1 &
pids+=($!)
for _ in $(seq 50); do [ -S "$W/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$W/munge/munge.socket" ] || die "munged did not start"
slurmctld -D -i -f "$SLURM_CONF" >>"$W/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" >>"$W/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
    st=$(sinfo -h -n "$host" -o %t 2>/dev/null || true)
    [ "$st" = idle ] && break
    sleep 0.2
done
[ "$st" = idle ] || die "the node did not come up (state '${st:-none}')"
say "one-node Slurm up: $host, $cpus CPUs, $mem_mb MB, $(sinfo -V) (work folder $W)"

# --- the README's commands -------------------------------------------------------------------
readme_line() {
    local l
    l=$(grep -m1 -E "^$1" "$REPO/README.md") || die "README.md has no line starting '$1'"
    grep -qxF "$l" "$REPO/docs/sweep.md" || die "docs/sweep.md lacks the README's line: $l"
    printf '%s\n' "${l%%#*}"
}
array_line=$(readme_line 'jid=\$\(sbatch ')
merge_line=$(readme_line 'sbatch --dependency=afterany:')
say "README: $array_line"
say "README: $merge_line"
cd "$W/submit"
ln -s "$REPO/tools" tools
jobs_submitted=1

# Waits until job $1 (and every task of it) has left the queue.
wait_gone() {
    local t0=$SECONDS
    while [ -n "$(squeue -h -j "$1" -o %i 2>/dev/null)" ]; do
        [ $((SECONDS - t0)) -lt 400 ] || die "job $1 still queued after 400 s: $(squeue -j "$1")"
        sleep 0.5
    done
}
job_state() { scontrol -o show job "$1" | grep -o 'JobState=[A-Z_]*' | head -1 | cut -d= -f2; }
# Runs the README's array line and merge line (the merge's job id in $mid).
submit() {
    eval "$array_line"
    mid=$(eval "${merge_line/sbatch /sbatch --parsable }")
    say "array job $jid, merge job $mid"
}
# Waits until shard $1's journal holds at least $2 rows (the task is running mid-sweep).
wait_rows() {
    local j t0=$SECONDS
    j=$(printf '%s/shard-%04d/journal.csv' "$OUT" "$1")
    until [ -f "$j" ] && [ "$(wc -l <"$j")" -gt "$2" ]; do
        [ $((SECONDS - t0)) -lt 300 ] || die "shard $1 never reached $2 rows"
        sleep 0.1
    done
}
same_bytes() {
    diff -r "$W/one" "$1" >/dev/null || die "$1 differs from the one-machine sweep: $(diff -rq "$W/one" "$1")"
    say "$2: every file of $1 equals the one-machine sweep ($(ls "$1" | tr '\n' ' '))"
}

export SAMPLES SEED=0 SHARDS
unset SCENARIO METHOD
"$ARMHAND" sweep --samples "$SAMPLES" --seed 0 --out "$W/one" --quiet
say "one-machine sweep of $SAMPLES samples: $(ls "$W/one" | tr '\n' ' ')"

# 1. The plain path.
export OUT=$W/plain
submit
wait_gone "$mid"
[ "$(job_state "$mid")" = COMPLETED ] || die "merge job $mid ended $(job_state "$mid")"
same_bytes "$OUT/merged" "array + merge"

# 2. One task requeued mid-run resumes from its journal.
export OUT=$W/requeue
submit
wait_rows 2 200
scontrol requeue "${jid}_2"
say "requeued task ${jid}_2 after $(wc -l <"$OUT/shard-0002/journal.csv") journal lines"
# A requeued job waits for its begin time; let it start at once.
sleep 1
scontrol update JobId="${jid}_2" StartTime=now 2>/dev/null || true
wait_gone "$mid"
[ "$(job_state "$mid")" = COMPLETED ] || die "merge job $mid ended $(job_state "$mid")"
starts=$(grep -c -- "task 2/$SHARDS: .*--resume" "armhand-sweep-${jid}_2.log" || true)
[ "$starts" -ge 2 ] || die "task 2 did not run twice (log: $(cat "armhand-sweep-${jid}_2.log"))"
same_bytes "$OUT/merged" "requeue"

# 3. One task cancelled mid-run: the merge ends and refuses; the documented recovery.
export OUT=$W/cancel
submit
wait_rows 3 200
scancel "${jid}_3"
say "cancelled task ${jid}_3"
wait_gone "$mid"
[ "$(job_state "$mid")" = FAILED ] || die "merge job $mid after a cancellation ended $(job_state "$mid"), not FAILED"
grep -qE "shard 3/$SHARDS|shard-0003: this shard is unfinished" "armhand-merge-$mid.log" ||
    die "the merge's log does not name shard 3: $(cat "armhand-merge-$mid.log")"
[ ! -e "$OUT/merged" ] || die "the refused merge wrote $OUT/merged"
say "merge after the cancellation: $(grep -m1 'error' "armhand-merge-$mid.log")"
recover=$(sed -n '/^### When a task fails/,/^### /p' "$REPO/docs/sweep.md" |
    grep -m1 -E '^jid=\$\(sbatch --parsable --array=\$K ') || die "docs/sweep.md: no recovery line"
say "docs/sweep.md: $recover"
K=3
eval "$recover"
mid=$(eval "${merge_line/sbatch /sbatch --parsable }")
wait_gone "$mid"
[ "$(job_state "$mid")" = COMPLETED ] || die "merge job $mid ended $(job_state "$mid")"
same_bytes "$OUT/merged" "cancel + recovery"

say "PASSED in $((SECONDS - START)) s"
