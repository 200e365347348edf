#!/usr/bin/env bash
# Start a throwaway single-node Slurm cluster on loopback (munged + slurmctld + slurmd)
# for CI tests of job arrays. Idempotent: safe to run again while it is up.
# No systemd on CI, so the daemons are started directly; all state lives in $CI_SLURM_DIR.
set -euo pipefail
T0=$(date +%s)
D=${CI_SLURM_DIR:-/var/lib/ci-slurm}
CONF=/etc/slurm/slurm.conf          # compiled-in default of Debian's slurm-wlm (no SLURM_CONF needed)
HOST=$(hostname -s)
export DEBIAN_FRONTEND=noninteractive

if ! command -v slurmctld >/dev/null; then
  t=$(date +%s)
  # Keep package scripts from starting daemons themselves; we own their lifecycle.
  made_policy=0
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d; chmod +x /usr/sbin/policy-rc.d; made_policy=1
  fi
  apt-get -qq update >/dev/null
  apt-get -qq install -y --no-install-recommends slurm-wlm munge >/dev/null
  [ "$made_policy" = 1 ] && rm -f /usr/sbin/policy-rc.d
  echo "ci-slurm: apt install took $(( $(date +%s) - t ))s"
fi

# slurmd/slurmctld look themselves up by short hostname; make sure it resolves.
getent hosts "$HOST" >/dev/null || echo "127.0.0.1 $HOST" >>/etc/hosts

# Already up and idle/mixed/allocated? Then nothing to do.
if pgrep -x slurmctld >/dev/null && pgrep -x slurmd >/dev/null \
   && timeout 5 sinfo -h -n "$HOST" -o %T 2>/dev/null | grep -Eq '^(idle|mixed|allocated)'; then
  echo "ci-slurm: already running"; exit 0
fi
"$(dirname "$0")/stop.sh" >/dev/null 2>&1 || true   # half-up state: restart cleanly

# munge: the package normally creates the key, but don't rely on it.
if [ ! -s /etc/munge/munge.key ]; then
  mkdir -p /etc/munge
  dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge; chmod 0400 /etc/munge/munge.key
install -d -o munge -g munge -m 0755 /run/munge
runuser -u munge -- /usr/sbin/munged

mkdir -p "$D"/state "$D"/spool "$D"/log
# Fresh cluster each start: job ids restart at 1, and logs show only this run on failure.
rm -rf "$D"/state/* "$D"/spool/*; : >"$D"/jobcomp.txt; : >"$D"/log/slurmctld.log; : >"$D"/log/slurmd.log
CPUS=$(nproc)
# Declare half the RAM: a RealMemory above what slurmd detects would drain the node.
MEM=$(( $(awk '/MemTotal/ {print int($2/1024)}' /proc/meminfo) / 2 ))
mkdir -p /etc/slurm
cat >"$CONF" <<CONF
ClusterName=ci
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/log/slurmctld.log
SlurmdLogFile=$D/log/slurmd.log
# No cgroups: containers/CI runners often lack a usable cgroup hierarchy.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
# No slurmdbd, so sacct is useless; wait.sh reads 'scontrol show job' instead,
# which works because MinJobAge keeps finished jobs in slurmctld for a day.
AccountingStorageType=accounting_storage/none
MinJobAge=86400
# Plain-text record of every finished job, for debugging / as a fallback.
JobCompType=jobcomp/filetxt
JobCompLoc=$D/jobcomp.txt
# Cancel jobs whose dependency can never be met (e.g. afterok on a failed task)
# instead of leaving them pending forever.
DependencyParameters=kill_invalid_depend
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
MpiDefault=none
MailProg=/bin/true
ReturnToService=2
SlurmctldTimeout=10
SlurmdTimeout=10
MessageTimeout=10
InactiveLimit=0
KillWait=5
Waittime=0
SlurmctldDebug=info
SlurmdDebug=info
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=ci Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF

slurmctld -c      # -c: cold start, ignore any saved state; daemonizes itself
slurmd            # daemonizes itself

for _ in $(seq 60); do
  st=$(timeout 5 sinfo -h -n "$HOST" -o %T 2>/dev/null || true)
  if [ "$st" = idle ]; then
    echo "ci-slurm: node $HOST idle after $(( $(date +%s) - T0 ))s (cpus=$CPUS mem=${MEM}M)"; exit 0
  fi
  sleep 1
done
echo "ci-slurm: node not idle after 60s (state: '${st:-?}')" >&2
for f in "$D"/log/slurmctld.log "$D"/log/slurmd.log /var/log/munge/munged.log; do
  echo "=== $f" >&2; tail -n 50 "$f" >&2 2>/dev/null || true
done
exit 1
