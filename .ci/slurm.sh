#!/usr/bin/env bash
# A throw-away one-node SLURM cluster on localhost, for the SLURM test.
#
#   bash .ci/slurm.sh run CMD [ARG...]   start the cluster, run CMD with SLURM_CONF
#                                        exported, stop the cluster, exit with CMD's code
#   bash .ci/slurm.sh serve              start the cluster, print "SLURM_CONF=<path>" and
#                                        "READY" on stdout, keep it up until stdin closes
#                                        (or SIGTERM/SIGINT), then stop it
#                                        (tests/test_slurm.py uses this)
#
# It installs Debian's munge, slurmctld, slurmd and slurm-client with apt-get
# (apt-get update once, before the install, only if a package is missing), writes
# a slurm.conf for one node "localhost" with 2 CPUs and the machine's memory, and
# starts munged, slurmctld and slurmd in the foreground of background shells, so
# that it knows each daemon's PID. Everything (config, munge key and socket, spool
# and state directories, daemon logs) lives in one temporary directory; the one
# thing outside it is /etc/slurm/slurm.conf, a symlink to the temporary config:
# SLURM_CONF alone is not enough, as the Snakemake job-step executor removes every
# SLURM_* variable but the job's identity before it calls srun inside a job, and
# srun then reads the default path. (A machine that already has a slurm.conf of its
# own is left alone: exit 77.) On exit, pass or fail, it stops exactly the daemons
# it started (by PID, TERM then KILL), removes the symlink and the temporary
# directory, and removes the policy-rc.d it created (if it had to create one to
# keep the packages' maintainer scripts from starting system daemons).
#
# Memory limits are enforced by polling (JobAcctGatherParams=OverMemoryKill), not
# cgroups (a container may not delegate them): a job step that holds more than its
# --mem is killed within about a second, so a rule's declared mem_mb must be enough.
#
# No accounting database (AccountingStorageType=accounting_storage/none): sacct
# has nothing to report here, so status queries must go through squeue
# (profiles/slurm sets slurm-status-command: squeue). MinJobAge is 3600 s, so
# squeue still shows a finished job for an hour: the test lists every job of its
# run at the end (SLURM's default, 300 s, drops the first jobs of a slow run).
#
# Exit code 77: SLURM cannot be set up on this machine (not root, no apt-get, the
# packages cannot be installed, or the machine has a slurm.conf of its own); the
# test skips on it. Any other failure to bring the cluster up is an error (exit 1),
# with the daemon logs on stderr.
set -euo pipefail

mode=${1:-}
case "$mode" in
  run) shift; [ $# -gt 0 ] || { echo "usage: $0 run CMD [ARG...]" >&2; exit 2; } ;;
  serve) shift ;;
  *) echo "usage: $0 run CMD [ARG...] | $0 serve" >&2; exit 2 ;;
esac

log() { echo "slurm.sh: $*" >&2; }
cannot() { log "SLURM cannot be set up here: $*"; exit 77; }

# --- state for cleanup -------------------------------------------------------
workdir=""
pids=()            # daemons we started, in start order
made_policy_rc=0
etc_conf=/etc/slurm/slurm.conf
made_etc_conf=0

cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  local i pid
  # jobs still queued or running on this private cluster (a test that was
  # interrupted) are cancelled first, so that no job step outlives slurmd
  if [ ${#pids[@]} -eq 3 ] && kill -0 "${pids[1]}" 2>/dev/null; then
    if [ -n "$(timeout 10 squeue -h -o %i 2>/dev/null)" ]; then
      timeout 10 scancel --quiet --full --user=root 2>/dev/null || true
      for _ in $(seq 1 20); do [ -z "$(timeout 5 squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.5; done
    fi
  fi
  # stop in reverse start order: slurmd, slurmctld, munged
  for ((i = ${#pids[@]} - 1; i >= 0; i--)); do
    pid=${pids[i]}
    if kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null || true
      for _ in $(seq 1 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      if kill -0 "$pid" 2>/dev/null; then
        log "daemon $pid did not stop on TERM; killing it"
        kill -KILL "$pid" 2>/dev/null || true
      fi
      wait "$pid" 2>/dev/null || true
    fi
  done
  if [ "$made_policy_rc" = 1 ]; then rm -f /usr/sbin/policy-rc.d; fi
  if [ "$made_etc_conf" = 1 ] && [ -L "$etc_conf" ]; then rm -f "$etc_conf"; fi
  if [ -n "$workdir" ] && [ -d "$workdir" ]; then
    if [ "$rc" -ne 0 ] && [ "$rc" -ne 77 ]; then
      for f in "$workdir"/log/*.log; do
        [ -s "$f" ] && { echo "---- $f (last 30 lines)" >&2; tail -n 30 "$f" >&2; }
      done
    fi
    rm -rf "$workdir"
  fi
  exit "$rc"
}
trap cleanup EXIT
trap 'exit 143' TERM
trap 'exit 130' INT

# --- install -----------------------------------------------------------------
[ "$(id -u)" = 0 ] || cannot "not root (apt-get install and the daemons need root)"
command -v apt-get >/dev/null || cannot "no apt-get (not a Debian/Ubuntu machine)"

packages=(munge slurmctld slurmd slurm-client)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  log "installing ${missing[*]}"
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    # keep the maintainer scripts from starting munge/slurm system services
    printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d
    chmod 755 /usr/sbin/policy-rc.d
    made_policy_rc=1
  fi
  export DEBIAN_FRONTEND=noninteractive
  timeout 600 apt-get update -qq >&2 || cannot "apt-get update failed"
  timeout 900 apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2 \
    || cannot "apt-get install ${missing[*]} failed"
  if [ "$made_policy_rc" = 1 ]; then rm -f /usr/sbin/policy-rc.d; made_policy_rc=0; fi
fi
for b in munged mungekey slurmctld slurmd sinfo sbatch squeue srun scontrol; do
  command -v "$b" >/dev/null || cannot "'$b' not found after installing ${packages[*]}"
done

# --- configuration -------------------------------------------------------------
if [ -L "$etc_conf" ] && [[ "$(readlink "$etc_conf")" == /tmp/udm-slurm.*/etc/slurm.conf ]]; then
  rm -f "$etc_conf"  # left by a run of this script that was killed
fi
[ ! -e "$etc_conf" ] && [ ! -L "$etc_conf" ] \
  || cannot "SLURM is already configured on this machine ($etc_conf exists); not touching it"
workdir=$(mktemp -d /tmp/udm-slurm.XXXXXX)
chmod 755 "$workdir"
mkdir -p "$workdir"/{etc,log,run,munge,spool/ctld,spool/d}
chmod 700 "$workdir/munge"

mungekey --create --keyfile "$workdir/munge/munge.key" >/dev/null 2>&1 \
  || dd if=/dev/urandom of="$workdir/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$workdir/munge/munge.key"

# two free TCP ports on loopback for slurmctld and slurmd
read -r ctld_port d_port < <(python3 - <<'EOF'
import socket
socks = [socket.socket() for _ in range(2)]
for s in socks:
    s.bind(("127.0.0.1", 0))
print(*(s.getsockname()[1] for s in socks))
EOF
)

# the machine's memory in MB, as slurmd itself measures it
mem_mb=$(slurmd -C 2>/dev/null | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -n 1)
[ -n "$mem_mb" ] || mem_mb=$(( $(awk '/^MemTotal:/ {print $2}' /proc/meminfo) / 1024 ))

conf="$workdir/etc/slurm.conf"
cat > "$conf" <<EOF
# one-node test cluster written by .ci/slurm.sh
ClusterName=udmtest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$d_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$workdir/munge/munge.socket
StateSaveLocation=$workdir/spool/ctld
SlurmdSpoolDir=$workdir/spool/d
SlurmctldPidFile=$workdir/run/slurmctld.pid
SlurmdPidFile=$workdir/run/slurmd.pid
SlurmctldLogFile=$workdir/log/slurmctld.log
SlurmdLogFile=$workdir/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
# memory is enforced as on a real cluster: slurmd samples every job step's
# memory (PSS) each second and kills a step that uses more than the job's --mem
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=task=1
JobAcctGatherParams=UsePss,OverMemoryKill
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
ReturnToService=2
MinJobAge=3600
KillWait=5
InactiveLimit=0
SlurmdTimeout=60
NodeName=localhost NodeAddr=127.0.0.1 CPUs=2 RealMemory=$mem_mb State=UNKNOWN
PartitionName=main Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
mkdir -p "$(dirname "$etc_conf")"
ln -s "$conf" "$etc_conf"
made_etc_conf=1
export SLURM_CONF="$conf"

# --- daemons -------------------------------------------------------------------
log "starting munged, slurmctld, slurmd (config $conf, ports $ctld_port/$d_port, ${mem_mb} MB)"
munged --foreground --force \
  --key-file="$workdir/munge/munge.key" \
  --socket="$workdir/munge/munge.socket" \
  --pid-file="$workdir/run/munged.pid" \
  --seed-file="$workdir/munge/munge.seed" \
  --log-file="$workdir/log/munged.log" \
  </dev/null >>"$workdir/log/munged.out.log" 2>&1 &
pids+=($!)
for _ in $(seq 1 50); do [ -S "$workdir/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$workdir/munge/munge.socket" ] || { log "munged did not start"; exit 1; }

slurmctld -D -f "$conf" </dev/null >>"$workdir/log/slurmctld.out.log" 2>&1 &
pids+=($!)
slurmd -D -f "$conf" -N localhost </dev/null >>"$workdir/log/slurmd.out.log" 2>&1 &
pids+=($!)

# up when the node is idle and a one-task job step runs through munge and slurmd
up=0
for _ in $(seq 1 60); do
  for pid in "${pids[@]}"; do
    kill -0 "$pid" 2>/dev/null || { log "daemon $pid exited during start-up"; exit 1; }
  done
  state=$(sinfo -h -n localhost -o %T 2>/dev/null || true)
  if [ "$state" = idle ]; then up=1; break; fi
  sleep 1
done
[ "$up" = 1 ] || { log "node never became idle (state: ${state:-none})"; exit 1; }
# as jobs will: srun without SLURM_CONF, inside a batch job
timeout 60 sbatch --wait --quiet -t 1 -o "$workdir/log/smoke.out.log" \
  --wrap 'env -u SLURM_CONF srun -n1 --quiet true' \
  || { log "a test job (sbatch + srun) failed"; cat "$workdir/log/smoke.out.log" >&2; exit 1; }
log "cluster up: $(sinfo -h -o '%P %D %c CPUs %m MB %T')"

# --- use it ---------------------------------------------------------------------
if [ "$mode" = run ]; then
  set +e
  "$@"
  rc=$?
  set -e
  exit "$rc"
fi
echo "SLURM_CONF=$conf"
echo "READY"
# serve: stay up until whoever started us closes our stdin (or dies) or signals us
while read -r _; do :; done
exit 0
