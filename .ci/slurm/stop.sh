#!/usr/bin/env bash
# Stop the CI Slurm cluster started by start.sh. Idempotent; never fails.
D=${CI_SLURM_DIR:-/var/lib/ci-slurm}
stop() {  # $1 = process name, $2 = pid file
  local pid; pid=$(cat "$2" 2>/dev/null || true)
  [ -n "$pid" ] && kill "$pid" 2>/dev/null
  # pid files can be stale or missing; fall back to the exact daemon name
  pkill -x "$1" 2>/dev/null
  for _ in $(seq 20); do pgrep -x "$1" >/dev/null || return 0; sleep 0.5; done
  pkill -9 -x "$1" 2>/dev/null
}
stop slurmd "$D/slurmd.pid"
stop slurmctld "$D/slurmctld.pid"
stop munged /run/munge/munged.pid
# jobs started by slurmd (slurmstepd) would survive it; end them too
pkill -9 -x slurmstepd 2>/dev/null
echo "ci-slurm: stopped"
exit 0
