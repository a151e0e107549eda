#!/usr/bin/env bash
# A real single-node Slurm from Debian's packages (slurmctld, slurmd, slurm-client, munge), all of
# its state in one directory, for the integration test (tests/slurm/slurm_test.sh) and for trying
# `xcsf-arm slurm` on one machine (docs/SLURM.md).
#
#   scripts/slurm_local.sh start DIR   start munged, slurmctld and slurmd; prints the SLURM_CONF
#                                      line to export; waits until the node takes jobs
#   scripts/slurm_local.sh stop DIR    stop all three by their pid files (whatever state they are in)
#
# Needs root (slurmd starts jobs as their users; munged runs as user munge). Nothing outside DIR is
# touched except that DIR/munge is chown'ed to munge. The daemons listen on two free TCP ports above
# 20000 picked at start, so a system Slurm or another instance is not disturbed.
set -euo pipefail

usage() {
  echo "usage: $0 start|stop DIR" >&2
  exit 2
}
[ $# -eq 2 ] || usage
action=$1
dir=$2
if [ -d "$dir" ]; then dir=$(cd "$dir" && pwd); fi

# Processes of this instance's jobs (they carry its SLURM_CONF, and a job id or the step daemon's
# name); after slurmd is gone they would run on as orphans.
job_processes() {
  local p env
  for p in /proc/[0-9]*; do
    env=$(tr '\0' '\n' 2>/dev/null <"$p/environ") || continue
    grep -qx "SLURM_CONF=$dir/slurm.conf" <<<"$env" || continue
    if [ "$(cat 2>/dev/null "$p/comm")" = slurmstepd ] || grep -q '^SLURM_JOB_ID=' <<<"$env"; then
      echo "${p#/proc/}"
    fi
  done
}

stop_all() {
  local name pid
  # Cancel every job first, so its processes get SIGTERM and end while slurmd still tracks them.
  if [ -f "$dir/slurm.conf" ] && [ -f "$dir/run/slurmctld.pid" ]; then
    local jobs
    jobs=$(SLURM_CONF="$dir/slurm.conf" squeue -h -o %A 2>/dev/null || true)
    # shellcheck disable=SC2086 # one job id per word
    [ -z "$jobs" ] || SLURM_CONF="$dir/slurm.conf" scancel --full --quiet $jobs 2>/dev/null || true
    for _ in $(seq 100); do
      [ -z "$(SLURM_CONF="$dir/slurm.conf" squeue -h 2>/dev/null)" ] && break
      sleep 0.1
    done
  fi
  for name in slurmd slurmctld munged; do
    local file="$dir/run/$name.pid"
    [ -f "$file" ] || continue
    pid=$(cat "$file" 2>/dev/null || true)
    if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
      kill -TERM "$pid" 2>/dev/null || true
      for _ in $(seq 50); do
        kill -0 "$pid" 2>/dev/null || break
        sleep 0.1
      done
      kill -KILL "$pid" 2>/dev/null || true
    fi
    rm -f "$file"
  done
  for pid in $(job_processes); do kill -KILL "$pid" 2>/dev/null || true; done
}

# The TCP ports something listens on (state 0A in /proc/net/tcp and tcp6), one per line.
listening_ports() {
  local file local_address state
  for file in /proc/net/tcp /proc/net/tcp6; do
    [ -r "$file" ] || continue
    while read -r _ local_address _ state _; do
      [ "$state" = 0A ] && echo $((16#${local_address##*:}))
    done < <(tail -n +2 "$file")
  done
}

free_port() {
  # A port nobody listens on, below the range Linux hands out for outgoing connections.
  local port used
  used=$(listening_ports)
  for _ in $(seq 100); do
    port=$((20000 + RANDOM % 10000))
    if ! grep -qx "$port" <<<"$used"; then
      echo "$port"
      return
    fi
  done
  echo "no free port found" >&2
  exit 1
}

case "$action" in
  stop)
    stop_all
    exit 0
    ;;
  start) ;;
  *) usage ;;
esac

for tool in munged slurmctld slurmd sbatch sinfo squeue scancel runuser; do
  command -v "$tool" >/dev/null || {
    echo "$0: $tool not found (apt-get install munge slurmctld slurmd slurm-client)" >&2
    exit 3
  }
done
if [ "$(id -u)" -ne 0 ]; then
  echo "$0: needs root (slurmd and munged)" >&2
  exit 3
fi

mkdir -p "$dir"
dir=$(cd "$dir" && pwd)
# Whatever fails from here on, nothing is left running.
trap 'stop_all' EXIT
# The daemons refuse some group- or world-writable paths; keep ours private.
chmod 0755 "$dir"
mkdir -p "$dir/run" "$dir/state" "$dir/spool" "$dir/log" "$dir/munge"

# munge: its own key and socket, its directories owned by user munge, which munged runs as.
dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
chmod 0755 "$dir/munge"
chmod 0400 "$dir/munge/munge.key"
chown -R munge:munge "$dir/munge"
if ! runuser -u munge -- test -x "$dir/munge"; then
  echo "$0: user munge cannot reach $dir/munge: make its parent directories traversable (chmod o+x)" >&2
  exit 1
fi
touch "$dir/run/munged.pid"
chown munge:munge "$dir/run/munged.pid"
socket="$dir/munge/munge.socket"
runuser -u munge -- munged --key-file="$dir/munge/munge.key" --socket="$socket" \
  --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" \
  --seed-file="$dir/munge/munged.seed"
for _ in $(seq 50); do
  [ -s "$dir/munge/munged.pid" ] && break
  sleep 0.1
done
cp "$dir/munge/munged.pid" "$dir/run/munged.pid"

host=$(uname -n)
host=${host%%.*}
# The first line of `slurmd -C` describes this node (CPUs, sockets, cores, threads, memory).
node_line=$(slurmd -C | head -n 1)
node_line=${node_line/NodeName=* CPUs/NodeName=$host NodeAddr=127.0.0.1 CPUs}
ctld_port=$(free_port)
slurmd_port=$(free_port)
while [ "$slurmd_port" = "$ctld_port" ]; do slurmd_port=$(free_port); done

cat >"$dir/slurm.conf" <<EOF
ClusterName=xcsfarmlocal
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/run/slurmctld.pid
SlurmdPidFile=$dir/run/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
KillWait=10
MinJobAge=3600
MaxArraySize=10001
$node_line State=UNKNOWN
PartitionName=local Nodes=ALL Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$dir/slurm.conf"

slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF" -N "$host"

# Wait until the node is idle (takes jobs).
for _ in $(seq 150); do
  state=$(sinfo -h -N -o '%t' 2>/dev/null | head -n 1 || true)
  if [ "$state" = "idle" ]; then
    trap - EXIT
    echo "export SLURM_CONF=$SLURM_CONF"
    exit 0
  fi
  sleep 0.2
done
echo "$0: the node did not become idle (state '${state:-?}'); logs in $dir/log" >&2
tail -n 20 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 || true
exit 1
