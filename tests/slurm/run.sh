#!/usr/bin/env bash
# The README's Slurm recipe on a real one-node Slurm cluster started on this machine.
#
#   sudo tests/slurm/run.sh          (or as root; CI runs it from .ci/run)
#
# Installs what is missing (Debian's munge, slurmctld, slurmd, slurm-client), writes a minimal
# slurm.conf (one node, localhost, this machine's CPUs and memory, every path under one
# temporary directory, no systemd, no cgroups), starts munged, slurmctld and slurmd, and waits
# for the node to be idle. Then, in a scratch directory, it submits examples/slurm/basin-array.sh
# (the study's shards as an array job) and examples/slurm/basin-merge.sh as a job depending on
# it (--dependency=afterok:), waits for them, prints the jobs and their states, and checks that
# the merged study.json is byte-identical to a single-process run of the same study. Last, it
# removes one shard's output, checks that a merge job fails naming that array task, reruns the
# task alone and merges again. It stops everything it started, also on failure, and exits 0
# only if every check passed.
#
# `tests/slurm/run.sh -- COMMAND…` starts the same cluster and runs COMMAND in its scratch
# directory instead of the test (SLURM_CONF set, trifocal-servo on the PATH), e.g. to time a
# study on it; the exit code is COMMAND's.
#
# Settings (environment): TRIFOCAL_SERVO (the binary; default: `cargo build --release`),
# SAMPLES (400), SHARDS (4), TIMEOUT (seconds to wait for the jobs, 600), KEEP=1 (keep the
# temporary directory).
set -euo pipefail
command=()
if [ "${1:-}" = -- ]; then
    shift
    command=("$@")
    [ ${#command[@]} -gt 0 ] || { echo "usage: tests/slurm/run.sh [-- COMMAND…]" >&2; exit 2; }
elif [ $# -gt 0 ]; then
    echo "usage: tests/slurm/run.sh [-- COMMAND…]" >&2
    exit 2
fi

repo=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
samples=${SAMPLES:-400}
shards=${SHARDS:-4}
timeout=${TIMEOUT:-600}

say() { echo "slurm-test: $*"; }
die() {
    echo "slurm-test: error: $*" >&2
    exit 1
}

[ "$(id -u)" -eq 0 ] || die "run as root (sudo tests/slurm/run.sh): it installs packages and starts munged, slurmctld and slurmd"

# --- what is missing ---------------------------------------------------------------------
missing=()
command -v munged >/dev/null || missing+=(munge)
command -v slurmctld >/dev/null || missing+=(slurmctld)
command -v slurmd >/dev/null || missing+=(slurmd)
command -v sbatch >/dev/null || missing+=(slurm-client)
if [ ${#missing[@]} -gt 0 ]; then
    say "installing ${missing[*]}"
    export DEBIAN_FRONTEND=noninteractive
    # The packages' scripts would start system-wide daemons (without a slurm.conf, or with the
    # system's munge key); a policy-rc.d that denies every start keeps them from it.
    policy=
    if [ ! -e /usr/sbin/policy-rc.d ]; then
        printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d
        chmod 755 /usr/sbin/policy-rc.d
        policy=/usr/sbin/policy-rc.d
    fi
    installed=0
    apt-get update -qq &&
        apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null || installed=$?
    [ -z "$policy" ] || rm -f "$policy"
    [ "$installed" -eq 0 ] || die "apt-get install ${missing[*]} failed"
fi
say "$(slurmctld -V), munge $(munged --version 2>&1 | head -1 | awk '{print $1}')"

if [ -n "${TRIFOCAL_SERVO:-}" ]; then
    bin=$TRIFOCAL_SERVO
elif command -v cargo >/dev/null; then
    say "building the binary (cargo build --release)"
    (cd "$repo" && cargo build --release --quiet --bin trifocal-servo)
    bin=$repo/target/release/trifocal-servo
else
    die "no cargo on PATH (as under sudo): build first and give TRIFOCAL_SERVO=target/release/trifocal-servo"
fi
[ -x "$bin" ] || die "$bin: not an executable"
bin=$(realpath "$bin")

# --- the cluster -------------------------------------------------------------------------
tmp=$(mktemp -d /tmp/trifocal-slurm.XXXXXX)
chmod 755 "$tmp" # munged wants every directory above its socket searchable by all
mkdir -p "$tmp"/{etc,munge,state,spool,log,bin,work}
chmod 700 "$tmp/etc"
pids=()
jobs_submitted=()
status=1
checks=0 # checks passed
ok() {
    checks=$((checks + 1))
    say "ok: $*"
}

cleanup() {
    set +e
    if [ ${#jobs_submitted[@]} -gt 0 ]; then
        scancel "${jobs_submitted[@]}" 2>/dev/null
        for _ in $(seq 30); do
            [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break
            sleep 0.5
        done
    fi
    # Stop the daemons in reverse order of their start, by their ids.
    for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
        kill "${pids[i]}" 2>/dev/null
    done
    for pid in "${pids[@]}"; do
        for _ in $(seq 40); do
            kill -0 "$pid" 2>/dev/null || break
            sleep 0.25
        done
        kill -9 "$pid" 2>/dev/null
        wait "$pid" 2>/dev/null
    done
    if [ "$status" -ne 0 ]; then
        for log in "$tmp"/log/*.log; do
            [ -f "$log" ] || continue
            echo "--- last lines of $log"
            tail -n 15 "$log"
        done
    fi
    if [ "${KEEP:-0}" = 1 ]; then
        say "kept $tmp"
    else
        rm -rf "$tmp"
    fi
    if [ -n "${command_ran:-}" ]; then
        say "${command[0]} exited with $status"
    else
        echo "slurm-test: $checks passed, $((status == 0 ? 0 : 1)) failed"
    fi
    exit "$status"
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# Two free TCP ports (a fixed pair could clash with another cluster on this machine).
port_free() { ! ss -Hltn "sport = :$1" 2>/dev/null | grep -q .; }
ctld_port=0
for _ in $(seq 50); do
    p=$((20000 + RANDOM % 30000))
    if port_free "$p" && port_free $((p + 1)); then
        ctld_port=$p
        break
    fi
done
[ "$ctld_port" -ne 0 ] || die "no two free ports found"
slurmd_port=$((ctld_port + 1))

dd if=/dev/urandom of="$tmp/etc/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/etc/munge.key"
munge_socket=$tmp/munge/munge.socket
munged --foreground --key-file="$tmp/etc/munge.key" --socket="$munge_socket" \
    --pid-file="$tmp/munge/munged.pid" --seed-file="$tmp/munge/munged.seed" \
    --log-file="$tmp/log/munged.log" >"$tmp/log/munged.out" 2>&1 &
pids+=($!)
for _ in $(seq 40); do
    [ -S "$munge_socket" ] && break
    sleep 0.25
done
munge -S "$munge_socket" -n | unmunge -S "$munge_socket" >/dev/null || die "munged does not answer"

# The node as slurmd sees this machine (CPUs, sockets, cores, threads, memory), named localhost.
node=$(slurmd -C | head -1 | sed 's/^NodeName=[^ ]*//')
export SLURM_CONF=$tmp/etc/slurm.conf
cat >"$SLURM_CONF" <<EOF
ClusterName=trifocal-test
SlurmctldHost=localhost
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$munge_socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/log/slurmctld.log
SlurmdLogFile=$tmp/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
MailProg=/bin/true
MinJobAge=3600
NodeName=localhost NodeAddr=127.0.0.1$node State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
say "slurm.conf: node localhost$node, ports $ctld_port/$slurmd_port, files under $tmp"

slurmctld -D -f "$SLURM_CONF" >"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
for _ in $(seq 60); do
    scontrol ping 2>/dev/null | grep -q UP && break
    sleep 0.5
done
scontrol ping | grep -q UP || die "slurmctld does not answer"
slurmd -D -N localhost -f "$SLURM_CONF" >"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
state=
for _ in $(seq 120); do
    state=$(sinfo -h -n localhost -o %T 2>/dev/null || true)
    [ "$state" = idle ] && break
    sleep 0.5
done
[ "$state" = idle ] || die "node localhost is '$state', not idle"
ok "cluster up: $(sinfo -h -o '%P %a %D %T %N %c CPUs %m MB')"

# --- the recipe --------------------------------------------------------------------------
ln -s "$bin" "$tmp/bin/trifocal-servo"
export PATH=$tmp/bin:$PATH
export SAMPLES=$samples
work=$tmp/work
cd "$work"
if [ ${#command[@]} -gt 0 ]; then
    say "running ${command[*]} in $work"
    set +e
    command_ran=1
    "${command[@]}"
    status=$?
    exit "$status"
fi

terminal='COMPLETED|FAILED|CANCELLED|TIMEOUT|NODE_FAIL|OUT_OF_MEMORY|PREEMPTED|BOOT_FAIL|DEADLINE'
# The value of field $1 in a line of `scontrol -o show job` (empty if absent).
field() { { grep -o "\b$1=[^ ]*" || true; } | head -1 | cut -d= -f2-; }
# One line per job (and array task): id (array tasks as ARRAYJOB_TASK), name, state, exit code,
# run time.
show_jobs() {
    local job line id task
    for job in "$@"; do
        scontrol -o show job "$job" | while read -r line; do
            id=$(echo "$line" | field JobId)
            task=$(echo "$line" | field ArrayTaskId)
            [ -n "$task" ] && id="$(echo "$line" | field ArrayJobId)_$task"
            printf '  %-8s %-12s %-10s exit %-5s run %s\n' "$id" \
                "$(echo "$line" | field JobName)" "$(echo "$line" | field JobState)" \
                "$(echo "$line" | field ExitCode)" "$(echo "$line" | field RunTime)"
        done | sort -V
    done
}
# Waits until job $1 has ended (any terminal state, or a dependency that can never be met).
wait_job() {
    local job=$1 deadline=$((SECONDS + timeout)) last= now
    while true; do
        now=$(squeue -h -o '%i %T %r' 2>/dev/null | sort | tr '\n' ';')
        if [ "$now" != "$last" ]; then
            say "queue at ${SECONDS}s: ${now:-empty}"
            last=$now
        fi
        line=$(scontrol -o show job "$job")
        echo "$line" | field JobState | grep -Eq "^($terminal)$" && return 0
        echo "$line" | grep -q 'Reason=DependencyNeverSatisfied' && return 0
        [ $SECONDS -lt $deadline ] || die "job $job not done after ${timeout}s"
        sleep 1
    done
}
# Checks that every job (and array task) of "$@" COMPLETED with exit code 0.
all_completed() {
    local bad
    bad=$(for job in "$@"; do scontrol -o show job "$job"; done | grep -v 'JobState=COMPLETED .*ExitCode=0:0' || true)
    [ -z "$bad" ]
}

started=$SECONDS
array=$(sbatch --parsable --array=1-"$shards" --cpus-per-task=1 "$repo/examples/slurm/basin-array.sh")
jobs_submitted+=("$array")
merge=$(sbatch --parsable --dependency=afterok:"$array" "$repo/examples/slurm/basin-merge.sh")
jobs_submitted+=("$merge")
say "submitted: array job $array (basin-array.sh, --array=1-$shards, SAMPLES=$samples) and merge job $merge (basin-merge.sh, --dependency=afterok:$array)"
wait_job "$merge"
cluster_s=$((SECONDS - started))
say "jobs and their states (${cluster_s}s from submission to the merge's end):"
show_jobs "$array" "$merge"
for out in slurm-*.out; do
    echo "  --- $out: $(tail -n 1 "$out")"
done
all_completed "$array" "$merge" || die "a job did not complete (see the states above)"
[ -f basin/study.json ] || die "the merge job wrote no basin/study.json"
ok "the $shards array tasks and the merge job COMPLETED with exit code 0"

single_start=$(date +%s%N)
trifocal-servo study basin --samples "$samples" --seed 7 --threads "$(nproc)" --out "$tmp/single" >/dev/null
single_ms=$((($(date +%s%N) - single_start) / 1000000))
say "single-process run: trifocal-servo study basin --samples $samples --seed 7 --threads $(nproc) (${single_ms} ms)"
if cmp -s basin/study.json "$tmp/single/study.json"; then
    ok "merged basin/study.json is byte-identical to the single run's ($(wc -c <basin/study.json) bytes, sha256 $(sha256sum basin/study.json | cut -c1-16))"
else
    diff <(head -c 2000 basin/study.json) <(head -c 2000 "$tmp/single/study.json") | head -20
    die "merged basin/study.json differs from the single run's"
fi

# --- a failed task, named by the merge, then rerun alone ---------------------------------
failed=$(( (shards + 1) / 2 ))
rm "shards/$failed/episodes.json"
broken=$(sbatch --parsable "$repo/examples/slurm/basin-merge.sh")
jobs_submitted+=("$broken")
wait_job "$broken"
show_jobs "$broken"
message=$(cat "slurm-$broken.out")
echo "  --- slurm-$broken.out: $message"
scontrol -o show job "$broken" | grep -q 'JobState=FAILED .*ExitCode=2:0' ||
    die "the merge of an incomplete set of shards did not fail with exit code 2"
echo "$message" | grep -q "shard $failed/$shards (array task $failed of job $array)" ||
    die "the merge did not name array task $failed of job $array"
ok "with shards/$failed/episodes.json removed, the merge job FAILED (exit 2) naming array task $failed of job $array"
rerun=$(SHARD=$failed/$shards sbatch --parsable --array="$failed" --cpus-per-task=1 "$repo/examples/slurm/basin-array.sh")
jobs_submitted+=("$rerun")
remerge=$(sbatch --parsable --dependency=afterok:"$rerun" "$repo/examples/slurm/basin-merge.sh")
jobs_submitted+=("$remerge")
say "reran task $failed alone (job $rerun, SHARD=$failed/$shards) and merged again (job $remerge)"
wait_job "$remerge"
show_jobs "$rerun" "$remerge"
all_completed "$rerun" "$remerge" || die "the rerun or the merge after it did not complete"
ok "the rerun of task $failed and the merge after it COMPLETED with exit code 0"
cmp -s basin/study.json "$tmp/single/study.json" ||
    die "after the rerun, basin/study.json differs from the single run's"
ok "after the rerun, basin/study.json is again byte-identical to the single run's"
status=0
