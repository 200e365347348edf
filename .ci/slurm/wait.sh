#!/usr/bin/env bash
# Usage: wait.sh JOBID [JOBID...]
# Wait (at most $SLURM_WAIT_S s, default 900) until the jobs, array tasks included, have
# left the queue, then fail unless every job/task ended COMPLETED.
#
# Final states come from 'scontrol show job': there is no slurmdbd, so sacct has nothing,
# but start.sh sets MinJobAge=86400, so slurmctld still knows finished jobs, with per-task
# state, exit code and output path. If slurmctld forgot a job anyway (e.g. it was restarted),
# fall back to the jobcomp/filetxt record (JobCompLoc), which has state and exit code.
set -uo pipefail
[ $# -ge 1 ] || { echo "usage: $0 JOBID [JOBID...]" >&2; exit 2; }
ids=$(IFS=,; echo "$*")
limit=${SLURM_WAIT_S:-900}
t0=$(date +%s)

while :; do
  # squeue lists only live jobs (pending/running/completing), finished ones drop out.
  # It errors when all ids are unknown, or slurmctld is briefly busy: retry a few times.
  if ! q=$(squeue -h -j "$ids" -o '%i %T %r' 2>/dev/null); then
    errs=$((${errs:-0}+1)); [ "$errs" -ge 5 ] && break; sleep 1; continue
  fi
  errs=0
  [ -z "$q" ] && break
  # afterok on a failed job can never be met; slurm.conf cancels such jobs
  # (kill_invalid_depend), but don't hang if a cluster leaves them pending.
  while read -r jid state reason; do
    if [ "$state" = PENDING ] && [ "$reason" = DependencyNeverSatisfied ]; then
      echo "ci-slurm: job $jid can never start (DependencyNeverSatisfied): cancelling" >&2
      scancel "$jid"
    fi
  done <<<"$q"
  if [ $(( $(date +%s) - t0 )) -ge "$limit" ]; then
    echo "ci-slurm: timeout after ${limit}s; still queued:" >&2; echo "$q" >&2
    exit 1
  fi
  sleep 1
done

field() { tr ' ' '\n' <<<"$1" | sed -n "s/^$2=//p" | head -n1; }
jobcomp=$(scontrol show config 2>/dev/null | awk '$1=="JobCompLoc" {print $3}')
bad=0; n=0
for id in "$@"; do
  recs=$(scontrol -o show job "$id" 2>/dev/null) \
    || recs=$(grep -E "^JobId=$id |ArrayJobId=$id " "$jobcomp" 2>/dev/null) \
    || { echo "ci-slurm: job $id: no record in slurmctld or $jobcomp" >&2; bad=1; continue; }
  while read -r r; do
    n=$((n+1))
    st=$(field "$r" JobState); aj=$(field "$r" ArrayJobId); at=$(field "$r" ArrayTaskId)
    name=$(field "$r" JobId); [ -n "$aj" ] && name="${aj}_${at}"
    [ "$st" = COMPLETED ] && continue
    bad=1; out=$(field "$r" StdOut)
    echo "ci-slurm: job $name ended $st (exit $(field "$r" ExitCode), reason $(field "$r" Reason)) output: ${out:-?}$([ -f "$out" ] || echo ' (not written)')" >&2
    [ -f "$out" ] && tail -n 20 "$out" | sed 's/^/    | /' >&2
  done <<<"$recs"
done
echo "ci-slurm: $n job records checked after $(( $(date +%s) - t0 ))s: $([ $bad = 0 ] && echo all COMPLETED || echo FAILURES)"
exit $bad
