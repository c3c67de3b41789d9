#!/usr/bin/env bash
# Run the documented Slurm path (submit.sh -> sweep.sbatch array -> merge.sbatch)
# on a real, throwaway, single-node Slurm on this machine, and check that the
# merged outputs are byte-identical to one unsharded `naps sweep`.
#
#   sudo scripts/slurm/local-cluster.sh [--shards N] [--figure FILE.toml] [--out DIR]
#                                       [--scratch DIR] [--no-install] [--fail-shard K]
#
#   --shards N        array size (default 3)
#   --figure FILE     the sweep file, flown at its quick n (default fixtures/figures/fig4-4.toml)
#   --out DIR         outputs: DIR/shard-K, DIR/merged, DIR/unsharded, DIR/logs
#                     (default out/local-slurm; its old shard-*, merged, unsharded
#                     and logs are removed first)
#   --scratch DIR     Slurm's configuration, state, spool and daemon logs
#                     (default OUT/slurm)
#   --no-install      fail instead of installing missing packages
#   --fail-shard K    also rehearse the documented recovery: shard K fails once
#                     (an injected error), the merge job must be cancelled, then
#                     check.sh's rerun and merge commands are run as printed
#   -h, --help        this text
#
# Environment: NAPS, the naps binary (default target/release/naps; build it
# with `cargo build --release -p naps-cli`); SLURMCTLD_PORT and SLURMD_PORT
# (default 16817 and 16818, not Slurm's 6817/6818, so that a real Slurm on the
# machine is not disturbed); JOB_TIMEOUT, seconds to wait for the jobs (1800).
#
# What it does, as root, from the repository root:
#  1. installs Debian's slurm-wlm and munge with apt-get if a daemon is missing;
#  2. creates /etc/munge/munge.key with mungekey if there is none (an existing
#     key is used as it is); starts munged unless one already answers, in which
#     case that one is used and left running;
#  3. writes slurm.conf into the scratch directory -- never into /etc/slurm:
#     every Slurm command is pointed at it with SLURM_CONF and the daemons with
#     -f, so a system configuration is neither read nor changed. A slurm.conf
#     already in the scratch directory is replaced only if its first line is
#     this script's marker (so it wrote it); otherwise the script stops.
#     The node is this machine (`slurmd -C`: CPUs, sockets, cores, RealMemory),
#     SlurmctldHost=$(hostname -s), one partition, and cgroup-free plugins
#     (proctrack/linuxproc, task/none, no accounting) so it runs in a container;
#  4. starts slurmctld and slurmd (slurmd at nice 15, so the jobs it starts
#     are niced too), waits until sinfo shows the node idle;
#  5. runs `scripts/slurm/submit.sh --quick --cpus-per-task 1 SHARDS OUT FIGURE`,
#     waits for every array task and for the merge job, and requires them all
#     COMPLETED (with --fail-shard K: K FAILED, the merge CANCELLED, then the
#     rerun and the merge that check.sh prints, both COMPLETED);
#  6. runs `naps sweep FIGURE --quick --out OUT/unsharded` (nice 15) and compares
#     with scripts/slurm/same-bytes.sh (cmp of every output file);
#  7. on exit, whatever happened, stops every daemon it started (by the pid it
#     recorded) and prints a summary: Slurm and munge versions, wall time,
#     shards, PASS or FAIL. Exit 0 only on PASS.
# Run it again as often as needed: every run starts from an empty Slurm state.
set -euo pipefail

usage() { sed -n '2,/^set -euo/p' "$0" | sed '$d; s/^# \{0,1\}//'; }
SHARDS=3
FIGURE=fixtures/figures/fig4-4.toml
OUT=out/local-slurm
SCRATCH=""
INSTALL=1
FAIL_SHARD=""
while [[ $# -gt 0 ]]; do
    case "$1" in
        --shards) SHARDS=${2:?--shards N}; shift 2 ;;
        --figure) FIGURE=${2:?--figure FILE.toml}; shift 2 ;;
        --out) OUT=${2:?--out DIR}; shift 2 ;;
        --scratch) SCRATCH=${2:?--scratch DIR}; shift 2 ;;
        --no-install) INSTALL=0; shift ;;
        --fail-shard) FAIL_SHARD=${2:?--fail-shard K}; shift 2 ;;
        -h|--help) usage; exit 0 ;;
        *) echo "local-cluster: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
[[ "$SHARDS" =~ ^[1-9][0-9]*$ ]] || { echo "local-cluster: --shards must be a positive integer" >&2; exit 2; }
if [[ -n $FAIL_SHARD ]] && ! { [[ "$FAIL_SHARD" =~ ^[0-9]+$ ]] && (( FAIL_SHARD < SHARDS )); }; then
    echo "local-cluster: --fail-shard must be a shard 0..$((SHARDS - 1))" >&2; exit 2
fi

say() { echo "[local-cluster $(date -u +%T)] $*"; }
die() { echo "[local-cluster] ERROR: $*" >&2; exit 1; }

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
[[ $(id -u) == 0 ]] || die "needs root (apt-get, munged, slurmd): run it with sudo"
NAPS=${NAPS:-target/release/naps}
[[ -x "$NAPS" ]] || die "no naps binary at $NAPS: cargo build --release -p naps-cli, or set NAPS"
NAPS=$(cd "$(dirname "$NAPS")" && pwd)/$(basename "$NAPS")
[[ -f "$FIGURE" ]] || die "no sweep file $FIGURE"
NAME=$(basename "$FIGURE" .toml)
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
SCRATCH=${SCRATCH:-$OUT/slurm}
mkdir -p "$SCRATCH"
SCRATCH=$(cd "$SCRATCH" && pwd)
CTLD_PORT=${SLURMCTLD_PORT:-16817}
SLURMD_PORT=${SLURMD_PORT:-16818}
MARKER="# written by scripts/slurm/local-cluster.sh (NAPS); safe to delete"
START=$(date +%s)
RESULT=FAIL
STARTED_PIDS=()   # "name:pid" of every daemon this run started, in start order
SLURM_VERSION=? MUNGE_VERSION=?

stop_daemons() {
    local entry name pid i k
    for ((k = ${#STARTED_PIDS[@]} - 1; k >= 0; k--)); do   # last started, first stopped
        entry=${STARTED_PIDS[k]}
        name=${entry%%:*} pid=${entry#*:}
        if kill -0 "$pid" 2>/dev/null; then
            say "stopping $name (pid $pid)"
            kill "$pid" 2>/dev/null || true
            for ((i = 0; i < 50; i++)); do kill -0 "$pid" 2>/dev/null || break; sleep 0.2; done
            kill -0 "$pid" 2>/dev/null && { say "$name did not stop: SIGKILL"; kill -9 "$pid" 2>/dev/null || true; }
        fi
    done
}
summary() {
    local rc=$?
    set +e
    stop_daemons
    [[ $RESULT == PASS && $rc != 0 ]] && RESULT=FAIL
    echo
    echo "==================== local Slurm run: summary ===================="
    echo "date        $(date -u +%F' '%T' UTC')"
    echo "slurm       $SLURM_VERSION"
    echo "munge       $MUNGE_VERSION"
    echo "sweep       $FIGURE --quick, $SHARDS shards (array $ARRAY_JOB, merge $MERGE_JOB)"
    echo "jobs        ${JOB_STATES:-not run}"
    echo "identity    ${IDENTITY:-not checked}"
    echo "wall time   $(( $(date +%s) - START )) s"
    echo "outputs     $OUT (merged/, unsharded/, logs/; Slurm's files: $SCRATCH)"
    echo "result      $RESULT"
    echo "=================================================================="
    [[ $RESULT == PASS ]] || exit $(( rc == 0 ? 1 : rc ))
}
ARRAY_JOB=- MERGE_JOB=-
trap summary EXIT
trap 'exit 130' INT TERM

CONF=$SCRATCH/slurm.conf
if [[ -e $CONF ]] && [[ "$(head -1 "$CONF")" != "$MARKER" ]]; then
    die "$CONF exists and was not written by this script: choose another --scratch"
fi

# 1. packages -------------------------------------------------------------
need=()
command -v slurmctld >/dev/null || need+=(slurmctld)
command -v slurmd >/dev/null || need+=(slurmd)
command -v sbatch >/dev/null || need+=(slurm-client)
command -v munged >/dev/null || need+=(munge)
if (( ${#need[@]} > 0 )); then
    (( INSTALL )) || die "missing ${need[*]} (and --no-install)"
    say "installing slurm-wlm and munge with apt-get (missing: ${need[*]})"
    export DEBIAN_FRONTEND=noninteractive
    nice -n 15 apt-get update -q
    nice -n 15 apt-get install -y -q --no-install-recommends slurm-wlm munge
fi
SLURM_VERSION="$(slurmd -V 2>/dev/null || echo ?) (Debian $(dpkg-query -W -f='${Version}' slurmd 2>/dev/null || echo ?))"
MUNGE_VERSION="$(munged --version 2>/dev/null | head -1 || echo ?) (Debian $(dpkg-query -W -f='${Version}' munge 2>/dev/null || echo ?))"
say "using $SLURM_VERSION, $MUNGE_VERSION"

# 2. munge ------------------------------------------------------------------
KEY=/etc/munge/munge.key
if [[ ! -s $KEY ]]; then
    say "no $KEY: creating one"
    install -d -o munge -g munge -m 0700 /etc/munge
    if command -v mungekey >/dev/null; then
        mungekey --create --keyfile="$KEY"
    else
        dd if=/dev/urandom of="$KEY" bs=1 count=1024 status=none
    fi
    chown munge:munge "$KEY"
    chmod 0400 "$KEY"
fi
if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
    say "munged already running: using it (and leaving it running)"
else
    say "starting munged"
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o munge -g munge -m 0700 /var/lib/munge /var/log/munge
    rm -f /run/munge/munged.pid
    runuser -u munge -- /usr/sbin/munged
    for ((i = 0; i < 50; i++)); do [[ -s /run/munge/munged.pid ]] && break; sleep 0.1; done
    [[ -s /run/munge/munged.pid ]] || die "munged did not start (see /var/log/munge/munged.log)"
    STARTED_PIDS+=("munged:$(cat /run/munge/munged.pid)")
    munge -n | unmunge >/dev/null || die "munge does not round-trip a credential"
fi

# 3. slurm.conf in the scratch directory ----------------------------------------
# A previous run killed before its trap ran may have left our daemons.
for pidfile in "$SCRATCH/slurmctld.pid" "$SCRATCH/slurmd.pid"; do
    if [[ -s $pidfile ]] && pid=$(cat "$pidfile") && kill -0 "$pid" 2>/dev/null \
        && grep -q "$CONF" "/proc/$pid/cmdline" 2>/dev/null; then
        say "stopping $(basename "$pidfile" .pid) (pid $pid) left by an earlier run"
        kill "$pid"; sleep 1
    fi
done
rm -rf "$SCRATCH/state" "$SCRATCH/spool" "$SCRATCH/log"
mkdir -p "$SCRATCH/state" "$SCRATCH/spool" "$SCRATCH/log"
HOST=$(hostname -s)
NODE=$(slurmd -C | head -1)   # NodeName=HOST CPUs=… Boards=… SocketsPerBoard=… CoresPerSocket=… ThreadsPerCore=… RealMemory=…
[[ $NODE == NodeName=* ]] || die "slurmd -C printed no node line: $NODE"
CPUS=$(sed -n 's/.* CPUs=\([0-9]*\).*/\1/p' <<<"$NODE")
cat > "$CONF" <<CONF
$MARKER
ClusterName=naps-local
SlurmctldHost=$HOST(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$SCRATCH/state
SlurmdSpoolDir=$SCRATCH/spool
SlurmctldPidFile=$SCRATCH/slurmctld.pid
SlurmdPidFile=$SCRATCH/slurmd.pid
SlurmctldLogFile=$SCRATCH/log/slurmctld.log
SlurmdLogFile=$SCRATCH/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups (a container may not delegate them): track processes by their
# parent pid, bind nothing.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
MailProg=/bin/true
SwitchType=switch/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
# A merge whose afterok dependency can no longer be met is cancelled, not
# left pending for ever.
DependencyParameters=kill_invalid_depend
ReturnToService=2
# Keep finished jobs visible to scontrol long enough to read their states.
MinJobAge=600
$NODE NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=local Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$CONF
say "wrote $CONF ($(sed -n 's/^\(NodeName=[^ ]*\) .*\(CPUs=[0-9]*\).*\(RealMemory=[0-9]*\).*/\1 \2 \3/p' "$CONF"))"

# 4. daemons --------------------------------------------------------------------
say "starting slurmctld (port $CTLD_PORT)"
slurmctld -f "$CONF"
for ((i = 0; i < 100; i++)); do [[ -s $SCRATCH/slurmctld.pid ]] && break; sleep 0.1; done
[[ -s $SCRATCH/slurmctld.pid ]] || die "slurmctld did not start: $(tail -5 "$SCRATCH/log/slurmctld.log" 2>/dev/null)"
STARTED_PIDS+=("slurmctld:$(cat "$SCRATCH/slurmctld.pid")")
say "starting slurmd (port $SLURMD_PORT, nice 15)"
nice -n 15 slurmd -f "$CONF"
for ((i = 0; i < 100; i++)); do [[ -s $SCRATCH/slurmd.pid ]] && break; sleep 0.1; done
[[ -s $SCRATCH/slurmd.pid ]] || die "slurmd did not start: $(tail -5 "$SCRATCH/log/slurmd.log" 2>/dev/null)"
STARTED_PIDS+=("slurmd:$(cat "$SCRATCH/slurmd.pid")")
state=?
for ((i = 0; i < 120; i++)); do
    state=$(sinfo -h -n "$HOST" -o %T 2>/dev/null || true)
    [[ $state == idle ]] && break
    sleep 0.5
done
[[ $state == idle ]] || die "node $HOST is '$state', not idle, after 60 s: $(sinfo -R 2>&1; tail -5 "$SCRATCH/log/slurmd.log")"
say "node $HOST idle: $(sinfo -h -o '%P %D %c CPUs %m MB %T')"

# 5. the documented array job, through submit.sh ------------------------------------
rm -rf "$OUT"/shard-* "$OUT/merged" "$OUT/unsharded" "$OUT/logs"
mkdir -p "$OUT/logs"
TASK_NAPS=$NAPS
if [[ -n $FAIL_SHARD ]]; then
    # The tasks run a wrapper that fails shard FAIL_SHARD the first time only.
    TASK_NAPS=$SCRATCH/naps-fail-once
    rm -f "$SCRATCH/failed-once"
    cat > "$TASK_NAPS" <<WRAP
#!/bin/bash
for a in "\$@"; do
    if [[ \$a == $FAIL_SHARD/$SHARDS && ! -e $SCRATCH/failed-once ]]; then
        touch $SCRATCH/failed-once
        echo "local-cluster: injected failure of shard $FAIL_SHARD/$SHARDS" >&2
        exit 3
    fi
done
exec $NAPS "\$@"
WRAP
    chmod +x "$TASK_NAPS"
fi
say "submitting: NAPS=$TASK_NAPS scripts/slurm/submit.sh --quick --cpus-per-task 1 $SHARDS $OUT $FIGURE"
# Submitted from the repository root, as documented (the scripts name
# scripts/slurm/*.sbatch and fixtures/ relative to it); the jobs' slurm-*.out
# land there and are moved to OUT/logs afterwards.
submitted=$(NAPS=$TASK_NAPS scripts/slurm/submit.sh --quick --cpus-per-task 1 "$SHARDS" "$OUT" "$FIGURE")
echo "$submitted" | sed 's/^/    /'
ARRAY_JOB=$(sed -n 's/^array job \([0-9]*\).*/\1/p' <<<"$submitted")
MERGE_JOB=$(sed -n 's/^merge job \([0-9]*\).*/\1/p' <<<"$submitted")
[[ -n $ARRAY_JOB && -n $MERGE_JOB ]] || die "could not read the job ids from submit.sh"

# "ID STATE" for every task of the given jobs: array tasks as ARRAY_K.
job_states() {
    local j
    for j in "$@"; do
        scontrol -o show job "$j" 2>/dev/null | sed -n \
            -e 's/.* ArrayJobId=\([0-9]*\) ArrayTaskId=\([0-9]*\) .*JobState=\([A-Z_]*\) .*/\1_\2 \3/p' \
            -e '/ ArrayJobId=/!s/^JobId=\([0-9]*\) .*JobState=\([A-Z_]*\) .*/\1 \2/p'
    done
}
# Waits until no task of the given jobs is pending or running; prints their states.
wait_jobs() {
    local states last="" line deadline=$(( $(date +%s) + ${JOB_TIMEOUT:-1800} ))
    while :; do
        (( $(date +%s) < deadline )) || die "jobs $* did not finish within ${JOB_TIMEOUT:-1800} s: $(squeue 2>&1)"
        states=$(job_states "$@" | sort)
        line=$(awk '{print $2}' <<<"$states" | sort | uniq -c | awk '{printf "%s%s %s", (NR>1?", ":""), $1, $2}')
        [[ $line != "$last" ]] && say "jobs $*: $line" >&2 && last=$line
        if [[ -n $states ]] && ! squeue -h -j "$(IFS=,; echo "$*")" 2>/dev/null | grep -q .; then
            echo "$states"
            return
        fi
        sleep 2
    done
}
collect_logs() { mv "$ROOT"/slurm-naps-*.out "$OUT/logs/" 2>/dev/null || true; }
# Each "ID STATE" pair given must be in the states.
expect() {
    local states=$1 want; shift
    for want in "$@"; do
        grep -qx "$want" <<<"$states" || { collect_logs; die "expected '$want', got: $(tr '\n' ' ' <<<"$states")(logs: $OUT/logs, $SCRATCH/log)"; }
    done
}
completed() { local k; for ((k = 0; k < SHARDS; k++)); do echo "${ARRAY_JOB}_$k COMPLETED"; done; }

states=$(wait_jobs "$ARRAY_JOB" "$MERGE_JOB")
if [[ -z $FAIL_SHARD ]]; then
    mapfile -t want < <(completed)
    expect "$states" "${want[@]}" "$MERGE_JOB COMPLETED"
else
    # 5b. the documented recovery: the merge was cancelled; check.sh names the
    # failed shard and prints the sbatch line that reruns only it; then merge.
    mapfile -t want < <(completed | grep -v "^${ARRAY_JOB}_$FAIL_SHARD ")
    expect "$states" "${want[@]}" "${ARRAY_JOB}_$FAIL_SHARD FAILED" "$MERGE_JOB CANCELLED"
    say "as injected: shard $FAIL_SHARD FAILED, the merge job CANCELLED (afterok never satisfiable)"
    check=$(QUICK=1 CPUS_PER_TASK=1 FIGURES=$FIGURE scripts/slurm/check.sh "$OUT" "$SHARDS" || true)
    echo "$check" | sed 's/^/    /'
    grep -qx "unfinished shards: $FAIL_SHARD" <<<"$check" || die "check.sh did not name shard $FAIL_SHARD"
    rerun=$(grep -m1 '^  .*sbatch --array=' <<<"$check" | sed 's/^ *//')
    say "rerunning as check.sh says: NAPS=$TASK_NAPS $rerun"
    rerun_job=$(export NAPS=$TASK_NAPS; eval "${rerun/sbatch /sbatch --parsable }")
    states2=$(wait_jobs "$rerun_job")
    expect "$states2" "${rerun_job}_$FAIL_SHARD COMPLETED"
    merge_line=$(sed -n 's/^then merge: //p' <<<"$check")
    say "merging as check.sh says: NAPS=$TASK_NAPS $merge_line"
    MERGE_JOB=$(export NAPS=$TASK_NAPS; eval "${merge_line/sbatch /sbatch --parsable }")
    states3=$(wait_jobs "$MERGE_JOB")
    expect "$states3" "$MERGE_JOB COMPLETED"
    states=$(printf '%s\n' "$states" "$states2" "$states3")
fi
collect_logs
JOB_STATES=$(tr '\n' ' ' <<<"$states" | sed 's/ $//')
say "every array task and the merge job COMPLETED"
QUICK=1 FIGURES=$FIGURE scripts/slurm/check.sh "$OUT" "$SHARDS" | sed 's/^/    /'

# 6. the same sweep unsharded, and the byte identity -----------------------------
say "unsharded: naps sweep $FIGURE --quick --out $OUT/unsharded (nice 15)"
nice -n 15 "$NAPS" sweep "$FIGURE" --quick --out "$OUT/unsharded" > "$OUT/logs/unsharded.log" 2>&1 \
    || die "the unsharded sweep failed: $(tail -5 "$OUT/logs/unsharded.log")"
if scripts/slurm/same-bytes.sh "$OUT/merged" "$OUT/unsharded" | tee "$OUT/logs/same-bytes.txt" | sed 's/^/    /'; then
    IDENTITY=$(tail -1 "$OUT/logs/same-bytes.txt")
    ls "$OUT/merged/$NAME".* >/dev/null || die "no $NAME outputs in $OUT/merged"
    RESULT=PASS
else
    IDENTITY=$(tail -1 "$OUT/logs/same-bytes.txt")
    die "merged outputs differ from the unsharded run"
fi
