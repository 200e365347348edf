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
echo "ci-study: merged report = local report, bit for bit; slurm step took $(( $(date +%s) - t0 ))s"
rm -rf "$W"
