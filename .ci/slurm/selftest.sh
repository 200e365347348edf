#!/usr/bin/env bash
# Smoke test of the CI Slurm cluster (run after start.sh): a 4-task array plus an
# afterok job must pass wait.sh; an array with one failing task must make wait.sh fail
# and its afterok job must never run.
set -euo pipefail
S=$(cd "$(dirname "$0")" && pwd)
cd "$(mktemp -d)"
t=$(date +%s)
j=$(sbatch --parsable --array=0-3 --cpus-per-task=1 \
  --wrap 'echo task $SLURM_ARRAY_TASK_ID of $SLURM_ARRAY_TASK_COUNT; sleep 2')
d=$(sbatch --parsable --dependency=afterok:"$j" --wrap 'echo merged')
"$S/wait.sh" "$j" "$d"
for i in 0 1 2 3; do grep -qx "task $i of 4" "slurm-${j}_$i.out"; done
grep -qx merged "slurm-$d.out"
echo "selftest: good array + dependent OK in $(( $(date +%s) - t ))s"

t=$(date +%s)
j=$(sbatch --parsable --array=0-3 --wrap '[ "$SLURM_ARRAY_TASK_ID" = 2 ] && exit 3; sleep 2')
d=$(sbatch --parsable --dependency=afterok:"$j" --wrap 'echo merged')
if "$S/wait.sh" "$j" "$d" 2>wait.err; then echo "selftest: wait.sh missed a failure" >&2; exit 1; fi
grep -q "${j}_2 ended FAILED" wait.err && grep -q "$d ended CANCELLED" wait.err
[ ! -e "slurm-$d.out" ]
echo "selftest: failing task detected, dependent never ran, in $(( $(date +%s) - t ))s"
rm -rf "$PWD"
