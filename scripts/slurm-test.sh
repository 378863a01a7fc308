#!/usr/bin/env bash
# The sweep's Slurm workflow tested on a real, private, one-node Slurm cluster.
#
#   bash scripts/slurm-test.sh
#
# 1. Installs Slurm and munge from Debian's packages (slurm-wlm, munge) when they are missing.
# 2. Starts munged, slurmctld and slurmd of its own in a temporary folder: a generated slurm.conf,
#    its own munge key and socket, state, spool, logs and PID files there, ports that no running
#    program uses. Every client command is pointed at that cluster with SLURM_CONF; no file outside
#    the temporary folder is written, and no Slurm or munge that this script did not start is
#    touched (daemons are stopped by the PIDs this script recorded).
# 3. Submits the script of `trackplan sweep --slurm-script` for a small sweep, requeues one task
#    midway (as a preemption would), waits for the dependent merge, and compares the merged files
#    byte for byte with a single run (--no-timing).
# 4. Submits it again into a new folder, cancels one task midway (a failure), checks that the merge
#    was cancelled with it, submits the same script again, and checks that the finished task
#    computed nothing, the cancelled one resumed its shard, and the merge equals the single run.
# 5. Stops the daemons it started and removes its folder.
#
# Exits 0 when every check passes; 0 with "skipped: <why>" only when Slurm cannot be installed
# (not root, no package manager, no reachable package archive); non-zero on any failure.
# Environment: TRACKPLAN (the binary; default: built with cargo --release), KEEP=1 keeps the folder.
set -euo pipefail

say() { printf 'slurm-test [%3ds]: %s\n' "$SECONDS" "$*"; }
fail() {
    printf 'slurm-test: FAILED: %s\n' "$*" >&2
    exit 1
}
skip() {
    printf 'slurm-test: skipped: %s\n' "$*"
    exit 0
}

ROOT="$(cd "$(dirname "$0")/.." && pwd)"
START_S=$SECONDS

# --- 1. Slurm and munge ------------------------------------------------------------------------
need_install=0
for tool in slurmctld slurmd sbatch squeue scontrol scancel sinfo munged; do
    command -v "$tool" >/dev/null 2>&1 || need_install=1
done
if [ "$need_install" = 1 ]; then
    [ "$(id -u)" = 0 ] || skip "Slurm is not installed and installing it needs root"
    command -v apt-get >/dev/null 2>&1 || skip "Slurm is not installed and there is no apt-get"
    say "installing slurm-wlm and munge from Debian's packages"
    if ! { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge; } \
        >/tmp/slurm-test-apt.$$.log 2>&1; then
        tail -5 /tmp/slurm-test-apt.$$.log >&2
        rm -f /tmp/slurm-test-apt.$$.log
        skip "apt-get could not install slurm-wlm and munge (no package archive?)"
    fi
    rm -f /tmp/slurm-test-apt.$$.log
fi
[ "$(id -u)" = 0 ] || skip "slurmd must run as root to start jobs, and this is not root"
say "$(slurmctld -V)"

# --- the binary -----------------------------------------------------------------------------------
if [ -z "${TRACKPLAN:-}" ]; then
    (cd "$ROOT" && cargo build --release --quiet --bin trackplan) || fail "cargo build failed"
    TRACKPLAN="$ROOT/target/release/trackplan"
fi
[ -x "$TRACKPLAN" ] || fail "no trackplan binary at $TRACKPLAN"

# --- 2. a private cluster ------------------------------------------------------------------------
T="$(mktemp -d /tmp/trackplan-slurm.XXXXXX)"
chmod 0755 "$T"
PIDS=()
cleanup() {
    local rc=$?
    set +e
    if [ -n "${SLURM_CONF:-}" ] && [ -f "$SLURM_CONF" ] && [ -n "${CTLD_PID:-}" ]; then
        # Only jobs of this cluster: the client talks to our slurmctld alone.
        scancel --quiet --full --user=root >/dev/null 2>&1
    fi
    local pid
    for pid in "${PIDS[@]}"; do
        kill -TERM "$pid" 2>/dev/null
    done
    for pid in "${PIDS[@]}"; do
        for _ in $(seq 50); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.1
        done
        kill -KILL "$pid" 2>/dev/null
    done
    if [ "$rc" != 0 ] && [ -d "$T/log" ]; then
        for f in "$T"/log/*.log; do
            [ -f "$f" ] || continue
            echo "--- last lines of $f" >&2
            tail -15 "$f" >&2
        done
    fi
    if [ "${KEEP:-0}" = 1 ]; then
        say "kept $T"
    else
        rm -rf "$T"
    fi
    exit "$rc"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

# A TCP port that nothing listens on (read from /proc/net/tcp*, which needs no extra tool).
used_ports() {
    local _sl local_addr _rest
    cat /proc/net/tcp /proc/net/tcp6 2>/dev/null | while read -r _sl local_addr _rest; do
        case "$local_addr" in *:*) echo $((16#${local_addr##*:})) ;; esac
    done
}
free_port() {
    local p
    for p in $(seq "$1" "$(($1 + 500))"); do
        if ! used_ports | grep -qx "$p" && ! printf '%s\n' "${TAKEN[@]:-}" | grep -qx "$p"; then
            TAKEN+=("$p")
            echo "$p"
            return
        fi
    done
    fail "no free port from $1"
}
TAKEN=()
base=$((20000 + RANDOM % 20000))
CTLD_PORT=$(free_port "$base")
TAKEN+=("$CTLD_PORT")
SLURMD_PORT=$(free_port $((CTLD_PORT + 1)))
TAKEN+=("$SLURMD_PORT")

mkdir -p "$T/munge" "$T/state" "$T/spool" "$T/log" "$T/run" "$T/work"
chmod 0700 "$T/munge"
head -c 1024 /dev/urandom >"$T/munge/munge.key"
chmod 0400 "$T/munge/munge.key"
MUNGE_SOCKET="$T/munge/munge.socket"
munged --key-file="$T/munge/munge.key" --socket="$MUNGE_SOCKET" \
    --pid-file="$T/run/munged.pid" --log-file="$T/log/munged.log" \
    --seed-file="$T/munge/munged.seed" --force ||
    fail "munged did not start"
for _ in $(seq 50); do [ -s "$T/run/munged.pid" ] && break; sleep 0.1; done
[ -s "$T/run/munged.pid" ] || fail "munged wrote no PID file"
PIDS+=("$(cat "$T/run/munged.pid")")
# munge's own check: a credential made and read back through our socket and key.
munge --socket="$MUNGE_SOCKET" -n | unmunge --socket="$MUNGE_SOCKET" >/dev/null ||
    fail "munge cannot encode and decode a credential"

CPUS=$(nproc)
MEM_MB=$(awk '/MemAvailable/ { m = int($2 / 1024 / 2); if (m > 4096) m = 4096; print m }' /proc/meminfo)
NODE=tpnode
export SLURM_CONF="$T/slurm.conf"
cat >"$SLURM_CONF" <<EOF
# A private one-node cluster of scripts/slurm-test.sh.
ClusterName=trackplantest
SlurmctldHost=$(hostname -s)(127.0.0.1)
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$MUNGE_SOCKET
CredType=cred/munge
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/run/slurmctld.pid
SlurmdPidFile=$T/run/slurmd.pid
SlurmctldLogFile=$T/log/slurmctld.log
SlurmdLogFile=$T/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SwitchType=switch/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
ReturnToService=2
MinJobAge=600
KillWait=5
InactiveLimit=0
MailProg=/bin/true
PlugStackConfig=$T/plugstack.conf
NodeName=$NODE NodeHostname=$(hostname -s) NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM_MB State=UNKNOWN
PartitionName=test Nodes=$NODE Default=YES MaxTime=INFINITE State=UP
EOF
: >"$T/plugstack.conf"
say "cluster in $T: slurmctld port $CTLD_PORT, slurmd port $SLURMD_PORT, $CPUS CPUs, $MEM_MB MB"

slurmctld -f "$SLURM_CONF" -i || fail "slurmctld did not start"
for _ in $(seq 100); do [ -s "$T/run/slurmctld.pid" ] && break; sleep 0.1; done
[ -s "$T/run/slurmctld.pid" ] || fail "slurmctld wrote no PID file"
CTLD_PID=$(cat "$T/run/slurmctld.pid")
PIDS+=("$CTLD_PID")
slurmd -f "$SLURM_CONF" -N "$NODE" || fail "slurmd did not start"
for _ in $(seq 100); do [ -s "$T/run/slurmd.pid" ] && break; sleep 0.1; done
[ -s "$T/run/slurmd.pid" ] || fail "slurmd wrote no PID file"
PIDS+=("$(cat "$T/run/slurmd.pid")")
ready=0
for _ in $(seq 120); do
    state=$(sinfo -h -n "$NODE" -o '%T' 2>/dev/null || true)
    case "$state" in idle*) ready=1; break ;; esac
    sleep 0.5
done
[ "$ready" = 1 ] || fail "node $NODE is not idle (state: ${state:-none})"
say "node $NODE idle"

# --- 3. the sweep -------------------------------------------------------------------------------
W="$T/work"
"$TRACKPLAN" scenario --preset demo >"$W/demo.toml" || fail "trackplan scenario --preset demo failed"
# The demo's radio over 1 km x 1 km, its station list removed (the sweep draws the stations).
sed -e '/^\[\[stations.list\]\]/,$d' \
    -e 's/^width_m = 250.0/width_m = 1000.0/' -e 's/^height_m = 250.0/height_m = 1000.0/' \
    -e 's/^destination_m = \[250.0, 250.0\]/destination_m = [1000.0, 1000.0]/' \
    "$W/demo.toml" >"$W/km.toml"
grep -q '^width_m = 1000.0' "$W/km.toml" || fail "could not make the 1 km scenario"
SWEEP=(sweep "$W/km.toml" --bs 5,25 --runs 6 --delta 0.5,0.9 --seed 3 --budget-labels 500000 --no-timing)
FILES=(sweep.json runs.csv summary.csv fig5.png fig5.svg fig6.png fig6.svg)

say "single run (reference)"
"$TRACKPLAN" "${SWEEP[@]}" --jobs "$CPUS" --out "$W/single" 2>"$W/single.log" ||
    fail "the single run failed: $(cat "$W/single.log")"
INSTANCES=$(($(wc -l <"$W/single/runs.csv") - 1))

same_as_single() {
    local f
    for f in "${FILES[@]}"; do
        cmp -s "$W/single/$f" "$1/$f" || fail "$1/$f differs from the single run's"
    done
}

# Waits until the journal of task $2 in $1 holds at least one row and no runs.csv exists.
wait_midway() {
    local dir="$1/shards/$2"
    for _ in $(seq 600); do
        if [ -f "$dir/runs.csv" ]; then
            fail "task $2 finished before it could be interrupted; the test sweep is too small for this machine"
        fi
        if [ -f "$dir/journal.csv" ] && [ "$(wc -l <"$dir/journal.csv")" -ge 3 ]; then
            return
        fi
        sleep 0.1
    done
    fail "task $2 wrote no row in 60 s"
}

# The state of a job as slurmctld knows it.
job_state() { scontrol -o show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -1 | cut -d= -f2; }

# Waits until no job of ours is pending or running (at most $1 seconds).
wait_idle() {
    for _ in $(seq $(($1 * 2))); do
        [ -z "$(squeue -h -o %i 2>/dev/null)" ] && return
        sleep 0.5
    done
    squeue >&2
    fail "jobs still queued after $1 s"
}

# The task whose log is $1 resumed its shard midway: its last "resuming: K of N" has 0 < K < N.
check_resumed() {
    local line k n
    line=$(grep -o 'resuming: [0-9]* of [0-9]*' "$1" | tail -1)
    k=$(echo "$line" | awk '{ print $2 }')
    n=$(echo "$line" | awk '{ print $4 }')
    [ -n "$k" ] && [ "$k" -gt 0 ] && [ "$k" -lt "$n" ] ||
        fail "$2 did not resume its shard midway (${line:-no resume}): $(cat "$1")"
    say "$2: $line"
}

submit() {
    local out
    out=$(cd "$W" && bash "$1") || fail "submitting $1 failed: $out"
    say "$out"
    ARRAY=$(printf '%s\n' "$out" | sed -n 's/.*array job \([0-9]*\).*/\1/p')
    MERGE=$(printf '%s\n' "$out" | sed -n 's/.*merge job \([0-9]*\).*/\1/p')
    [ -n "$ARRAY" ] && [ -n "$MERGE" ] || fail "no job ids in: $out"
}

say "phase 1: array of 2 tasks, task 1 requeued midway"
"$TRACKPLAN" "${SWEEP[@]}" --slurm-tasks 2 --slurm-script "$W/sweep1.sh" --out "$W/c1" 2>"$W/gen.log" ||
    fail "--slurm-script failed: $(cat "$W/gen.log")"
grep -q -- '--dependency=afterok' "$W/sweep1.sh" || fail "the script has no dependent merge"
grep -q '^#SBATCH --array=0-1$' "$W/sweep1.sh" || fail "the script's array is not 0-1"
submit sweep1.sh
wait_midway "$W/c1" 1
done_before=$(($(wc -l <"$W/c1/shards/1/journal.csv") - 2))
scontrol requeue "${ARRAY}_1" || fail "scontrol requeue ${ARRAY}_1 failed"
say "requeued task ${ARRAY}_1 after $done_before journal rows"
# Slurm holds a requeued job for two minutes before it starts it again (Reason=BeginTime).
wait_idle 600
[ "$(job_state "$MERGE")" = COMPLETED ] || fail "merge job $MERGE ended $(job_state "$MERGE"): $(cat "$W/c1/logs/merge.log" 2>/dev/null)"
check_resumed "$W/c1/logs/shard-1.log" "the requeued task"
same_as_single "$W/c1"
say "phase 1: the requeued task resumed; merged files equal the single run's ($INSTANCES instances)"

say "phase 2: array of 2 tasks, task 1 cancelled midway, then the array submitted again"
"$TRACKPLAN" "${SWEEP[@]}" --slurm-tasks 2 --slurm-script "$W/sweep2.sh" --out "$W/c2" 2>"$W/gen.log" ||
    fail "--slurm-script failed: $(cat "$W/gen.log")"
submit sweep2.sh
first_array=$ARRAY
first_merge=$MERGE
wait_midway "$W/c2" 1
scancel "${ARRAY}_1" || fail "scancel ${ARRAY}_1 failed"
say "cancelled task ${ARRAY}_1"
wait_idle 600
state=$(job_state "$first_merge")
[ "$state" != COMPLETED ] || fail "the merge ran although task 1 was cancelled"
[ ! -f "$W/c2/runs.csv" ] || fail "merged files written although task 1 was cancelled"
[ -f "$W/c2/shards/0/runs.csv" ] || fail "task 0 did not finish"
[ ! -f "$W/c2/shards/1/runs.csv" ] || fail "task 1 finished although cancelled"
say "the merge of array $first_array ended $state; resubmitting"
# merge by hand refuses the unfinished shard, naming it.
if "$TRACKPLAN" merge "$W/c2/shards/0" "$W/c2/shards/1" --out "$W/c2-bad" 2>"$W/merge-bad.log"; then
    fail "merge accepted an unfinished shard"
fi
grep -q 'shards/1 (shard 1/2) has not finished' "$W/merge-bad.log" ||
    fail "merge did not name the unfinished shard: $(cat "$W/merge-bad.log")"
submit sweep2.sh
wait_idle 600
[ "$(job_state "$MERGE")" = COMPLETED ] || fail "merge job $MERGE ended $(job_state "$MERGE"): $(cat "$W/c2/logs/merge.log" 2>/dev/null)"
grep -q '(0 computed now' "$W/c2/logs/shard-0.log" ||
    fail "the finished task computed again: $(cat "$W/c2/logs/shard-0.log")"
check_resumed "$W/c2/logs/shard-1.log" "the cancelled task"
same_as_single "$W/c2"
say "phase 2: only the missing instances were computed; merged files equal the single run's"

say "passed in $((SECONDS - START_S)) s"
