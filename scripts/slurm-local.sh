#!/bin/bash
# A single-node Slurm on this host, for the tests of `caldera submit` (and for trying it out):
# munged, slurmctld and slurmd with a minimal configuration kept in one state directory.
#
#   bash scripts/slurm-local.sh start     # prints the SLURM_CONF to export (a Slurm it started
#                                         # before and that still answers is left as it is)
#   bash scripts/slurm-local.sh status    # exit status 0 when it answers
#   bash scripts/slurm-local.sh stop
#
# Needs root and Debian's slurm-wlm and munge (scripts/install-deps.sh installs them).
# CALDERA_SLURM_DIR (default /var/tmp/caldera-slurm) holds slurm.conf, the daemons' state,
# logs and pid files. The node is this host with all its cores; accounting is off, so `sacct`
# has nothing and `caldera status` asks `scontrol` instead. Jobs' time limits are whole
# minutes (Slurm's resolution); the controller checks them every 5 s here.
set -euo pipefail
dir=${CALDERA_SLURM_DIR:-/var/tmp/caldera-slurm}
conf=$dir/slurm.conf
cmd=${1:-start}

stop() {
  for d in slurmd slurmctld; do
    if [[ -f $dir/$d.pid ]]; then kill "$(cat "$dir/$d.pid")" 2>/dev/null || true; fi
  done
  for _ in $(seq 50); do
    pgrep -f "slurm(ctld|d) -f $conf" > /dev/null || break
    sleep 0.1
  done
  pkill -9 -f "slurm(ctld|d) -f $conf" 2>/dev/null || true
}

case $cmd in
  stop) stop; exit 0 ;;
  status) [[ -f $conf ]] && SLURM_CONF=$conf sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; exit ;;
  start) ;;
  *) echo "usage: $0 start|stop|status" >&2; exit 2 ;;
esac

for tool in munged slurmctld slurmd sbatch scontrol; do
  command -v "$tool" > /dev/null || { echo "slurm-local: $tool is not installed (apt-get install slurm-wlm munge)" >&2; exit 1; }
done
[[ $(id -u) == 0 ]] || { echo "slurm-local: the daemons must start as root" >&2; exit 1; }

node=$(hostname -s)
cpus=$(nproc)
mem=$(awk '/MemTotal/ { printf "%d", $2 / 1024 * 0.9 }' /proc/meminfo)
# cred_expire is also how long Slurm holds a requeued job before it may start again (120 s by
# default); slurmd refuses a relaunch in the same second as the kill of the job's last start
# ("Job credential revoked"), which that hold is there to prevent. Ten seconds keeps the hold
# and the requeue test short.
wanted=$(cat <<CONF
ClusterName=caldera-local
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=cred_expire=10
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=46817
SlurmdPort=46818
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
MpiDefault=none
ReturnToService=2
KillWait=10
MinJobAge=3600
InactiveLimit=0
Waittime=0
SchedulerParameters=defer_batch=0,sched_interval=1
TCPTimeout=5
NodeName=$node CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP OverSubscribe=NO
CONF
)

# Already up with this configuration (an earlier start): leave it running as it is.
if [[ -f $conf && $(cat "$conf") == "$wanted" ]] &&
   SLURM_CONF=$conf sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
  echo "SLURM_CONF=$conf"
  exit 0
fi
stop
mkdir -p "$dir"/{state,spool,log}
printf '%s\n' "$wanted" > "$conf"

if ! pgrep -x munged > /dev/null; then
  mkdir -p /run/munge && chown munge:munge /run/munge
  if [[ ! -s /etc/munge/munge.key ]]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=128 count=1 status=none
    chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
  fi
  runuser -u munge -- /usr/sbin/munged
fi
export SLURM_CONF=$conf
slurmctld -f "$conf"
# Slurm 22.05 initialises a cgroup plugin even with proctrack/linuxproc and task/none; which one
# starts depends on how the host mounts cgroups (hybrid hosts refuse v2), so try each.
started=
for plugin in autodetect cgroup/v1 cgroup/v2; do
  echo "CgroupPlugin=$plugin" > "$dir/cgroup.conf"
  if slurmd -f "$conf" 2>> "$dir/log/slurmd-start.log"; then
    sleep 0.5
    if [[ -f $dir/slurmd.pid ]] && kill -0 "$(cat "$dir/slurmd.pid")" 2>/dev/null; then started=1; break; fi
  fi
done
[[ -n $started ]] || { echo "slurm-local: slurmd does not start; see $dir/log/" >&2; exit 1; }
for _ in $(seq 100); do
  if sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
    echo "SLURM_CONF=$conf"
    exit 0
  fi
  sleep 0.2
done
echo "slurm-local: the node did not come up; see $dir/log/" >&2
sinfo >&2 || true
tail -5 "$dir"/log/*.log >&2 || true
exit 1
