#!/usr/bin/env python3
"""Collect the held-out validation rows (issue 14 item 4) from run directories.

Each argument is a run directory (`deltatwin run … --out DIR`, or a study's variant run) whose
`report.json` carries `comparisons` (quantity, unit, thesis, twin). Prints one markdown row per
comparison: quantity, thesis, twin, twin / thesis, and the scenario. Nothing here is fitted:
the rows are what the runs read, good or bad.

Usage: python3 docs/heldout_table.py OUT_DIR [OUT_DIR …]
"""

import json
import math
import sys
from pathlib import Path


def fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "—"
    if v == 0 or 1e-3 <= abs(v) < 1e4:
        return f"{v:.3g}"
    return f"{v:.2e}"


def main(dirs):
    print("| quantity | thesis | twin | twin / thesis | scenario |")
    print("|---|---|---|---|---|")
    for d in dirs:
        report = json.loads((Path(d) / "report.json").read_text())
        name = report["scenario"]
        for c in report["comparisons"]:
            thesis, twin = c["thesis"], c["twin"]
            ratio = twin / thesis if thesis not in (0, None) and twin is not None else None
            unit = f" {c['unit']}" if c["unit"] else ""
            quantity = c["quantity"].replace("|", "\\|")  # markdown cells
            print(f"| {quantity} | {fmt(thesis)}{unit} | {fmt(twin)}{unit} | {fmt(ratio)} | {name} |")
        # Thesis 3.2.2a: the vertical edges' phase under a sine (> 150° under horizontal drive,
        # ≤ 15° under vertical), not a comparison row of the report: read from its results.
        results = report.get("results", {})
        if results.get("kind") == "sine":
            for step in results["steps"]:
                for pair, p in step.get("vertical_edge_phase", []):
                    # The thesis's criterion: under a horizontal drive the edge pair along it
                    # (Z_x± for X) rocks; under a vertical drive every pair moves together.
                    along = step["axis"] == "z" or pair.startswith(f"Z_{step['axis']}")
                    bound = ("> 150°" if step["axis"] in ("x", "y") else "≤ 15°") if along else "—"
                    print(
                        f"| 3.2.2a phase {pair}, {step['axis'].upper()} drive at {fmt(p['freq_hz'])} Hz"
                        f" (amplitudes {fmt(p['amplitude_a'])} / {fmt(p['amplitude_b'])} m/s²) | {bound} |"
                        f" {p['difference_deg']:.1f}° | | {name} |"
                    )


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
