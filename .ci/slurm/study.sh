#!/usr/bin/env bash
# Usage: study.sh DELTATWIN_BINARY
# A study on a real single-node Slurm (issue 18): plan a small sampled study, submit it as a
# job array of 4 shards plus the merge job that depends on it (`study slurm --submit`), wait,
# and compare the merged report byte for byte with the local study of the same arguments.
# The daemons are stopped on the way out, whatever happens.
set -euo pipefail
BIN=$(realpath "$1")
S=$(cd "$(dirname "$0")" && pwd)
ROOT=$(cd "$S/../.." && pwd)
t0=$(date +%s)
trap '"$S/stop.sh" >/dev/null 2>&1 || true' EXIT
"$S/start.sh"

W=$(mktemp -d /tmp/ci-study.XXXXXX)
# The shipped x sine shortened to one 1 s sine at 20 Hz, without recording: ≈ 0.1 s a variant
# on the linear plant, so the check measures the mechanism, not the physics.
sed -e 's/freq_hz = \[5.0, 10.0, 15.0, 20.0\]/freq_hz = [20.0]/' \
    -e 's/duration_s = 10.0/duration_s = 1.0/' \
    -e "s#\.\./models/#$ROOT/models/#" "$ROOT/scenarios/sine_edges_x.toml" >"$W/scenario.toml"
printf '\n[output]\nrrd = false\nplots = false\n' >>"$W/scenario.toml"
ARGS=(--sample 8 --seed 4 --plant linear
      --spread machine.overrides.rail_stiffness_factor=0.2
      --spread machine.parameters.compliance.link.twist_stiffness_nm_per_rad=0.2)

"$BIN" study plan "$W/scenario.toml" "${ARGS[@]}" --out "$W/cluster"
t=$(date +%s)
ids=$(cd "$W" && "$BIN" study slurm "$W/cluster" --array-size 4 --cpus-per-task 1 --submit --json \
      | python3 -c 'import json, sys; print(*json.load(sys.stdin)["submitted"])')
echo "ci-study: submitted array and merge jobs: $ids"
"$S/wait.sh" $ids
echo "ci-study: the job array and its merge ran in $(( $(date +%s) - t ))s"

"$BIN" study "$W/scenario.toml" "${ARGS[@]}" --out "$W/local" --json >/dev/null
for f in study.md study.csv variants.csv study.json study.png; do
  cmp "$W/cluster/$f" "$W/local/$f" || { echo "ci-study: $f differs between Slurm and local" >&2; exit 1; }
done
ls "$W/cluster/variants" | grep -c '\.json$' | grep -qx 8
echo "ci-study: merged report = local report, bit for bit"

# Pre-emption: the same study with 5 s sines (≈ 0.5 s a variant) as an array of 2 one-CPU
# tasks, cancelled once the first result exists, then the array submitted again: the tasks
# skip what was finished (its result file untouched) and complete the set.
sed -i 's/duration_s = 1.0/duration_s = 5.0/' "$W/scenario.toml"
"$BIN" study plan "$W/scenario.toml" "${ARGS[@]}" --out "$W/preempt" >/dev/null
"$BIN" study slurm "$W/preempt" --array-size 2 --time 10 --json >/dev/null
jid=$(cd "$W" && sbatch --parsable "$W/preempt/slurm/array.sbatch"); jid=${jid%%;*}
for _ in $(seq 600); do ls "$W"/preempt/variants/*.json >/dev/null 2>&1 && break; sleep 0.1; done
scancel "$jid"
for _ in $(seq 100); do squeue -h -j "$jid" 2>/dev/null | grep -q . || break; sleep 0.2; done
done_before=$(ls "$W"/preempt/variants/*.json | wc -l)
first=$(ls "$W"/preempt/variants/*.json | head -1); stamp=$(stat -c %Y.%N "$first")
[ "$done_before" -lt 8 ] || { echo "ci-study: the array finished before it was cancelled" >&2; exit 1; }
jid=$(cd "$W" && sbatch --parsable "$W/preempt/slurm/array.sbatch"); jid=${jid%%;*}
"$S/wait.sh" "$jid"
[ "$(stat -c %Y.%N "$first")" = "$stamp" ] || { echo "ci-study: $first was rewritten" >&2; exit 1; }
"$BIN" study merge "$W/preempt" --json >/dev/null
echo "ci-study: cancelled after $done_before of 8 variants; the re-submitted array completed the set without redoing them"
echo "ci-study: slurm step took $(( $(date +%s) - t0 ))s"
rm -rf "$W"
