#!/usr/bin/env python3
"""Read a UFF file with pyuff and dump what it read as JSON.

Usage: uff_readback.py FILE.uff OUT.json [FILE.npz]

Writes OUT.json: {"sets": [...]} with, per dataset 58: type, id1, id2, id3, rsp_node, rsp_dir,
ref_node, ref_dir, x, re, im; per dataset 55: type, id1, freq, modal_damp_vis, node_nums,
r1..r6. With FILE.npz (the continuous state space of the same export) also "frf_drive" and
"frf_hammer": the largest relative difference of each 58's data from C (jwI - A)^-1 B + D at
pyuff's abscissa, for the FRFs whose id1/id2 name an output/input of the npz (set-point
inputs relative per frequency, force inputs relative to the band's peak).
Exit status 3 with a message on stderr if numpy or pyuff cannot be imported.
"""
import json
import sys

try:
    import numpy as np
    import pyuff
except ImportError as e:  # the Rust test turns this into a skip or a CI failure
    print(f"uff_readback: cannot import numpy/pyuff: {e}", file=sys.stderr)
    sys.exit(3)


def main(path, out, npz=None):
    sets = pyuff.UFF(path).read_sets()
    if isinstance(sets, dict):
        sets = [sets]
    dump = []
    for s in sets:
        if s["type"] == 58:
            d = np.asarray(s["data"])
            dump.append({
                "type": 58, "id1": s["id1"], "id2": s["id2"], "id3": s["id3"],
                "rsp_node": int(s["rsp_node"]), "rsp_dir": int(s["rsp_dir"]),
                "ref_node": int(s["ref_node"]), "ref_dir": int(s["ref_dir"]),
                "x": [float(v) for v in s["x"]],
                "re": [float(v) for v in d.real], "im": [float(v) for v in d.imag],
            })
        elif s["type"] == 55:
            dump.append({
                "type": 55, "id1": s["id1"], "freq": float(s["freq"]),
                "modal_damp_vis": float(s["modal_damp_vis"]),
                "node_nums": [int(v) for v in s["node_nums"]],
                **{f"r{k}": [float(v) for v in s[f"r{k}"]] for k in range(1, 7)},
            })
    result = {"sets": dump}
    if npz:
        m = np.load(npz)
        A, B, C, D = m["A"], m["B"], m["C"], m["D"]
        outs = [str(v) for v in m["output_names"]]
        ins = [str(v) for v in m["input_names"]]
        eye = np.eye(A.shape[0])
        full = {}  # one solve per frequency for every output and input
        pairs = []
        for s in dump:
            if s["type"] != 58 or s["id1"] not in outs or s["id2"] not in ins:
                continue
            o, i = outs.index(s["id1"]), ins.index(s["id2"])
            x = np.asarray(s["x"])
            for f in x:
                if f not in full:
                    full[f] = C @ np.linalg.solve(2j * np.pi * f * eye - A, B) + D
            h = np.array([full[f][o, i] for f in x])
            pairs.append((s["id2"], h, np.asarray(s["re"]) + 1j * np.asarray(s["im"])))
        # Relative to the scale of the response: for the set-points per frequency the largest
        # |H| of the FRFs of the same input, for the forces that largest |H| over the band
        # (entries that symmetry makes zero are round-off of that scale; a low-frequency
        # accelerance is a difference of two larger terms).
        units = {str(n): str(u) for n, u in zip(m["input_names"], m["input_units"])}
        worst = {"m/s^2": 0.0, "N": 0.0}
        for ref in sorted(set(p[0] for p in pairs)):
            group = [p for p in pairs if p[0] == ref]
            scale = np.max(np.abs(np.array([p[1] for p in group])), axis=0)
            if units[ref] != "m/s^2":
                scale = np.full_like(scale, np.max(scale))
            for _, h, data in group:
                e = float(np.max(np.abs(data - h) / np.maximum(scale, 1e-300)))
                worst[units[ref]] = max(worst.get(units[ref], 0.0), e)
        result["frf_drive"] = worst["m/s^2"]
        result["frf_hammer"] = worst["N"]
    with open(out, "w") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main(*sys.argv[1:4])
