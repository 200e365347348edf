#!/usr/bin/env python3
"""Cross-check of a deltatwin state-space export against scipy.signal.

Usage: state_space_crosscheck.py DIR

Reads DIR/continuous.npz and DIR/discrete.npz (written by `deltatwin::exchange`), and
DIR/ours.json: {"freq_hz": [...], "frf_re"/"frf_im": [freq][output][input] (the continuous
model's FRF as deltatwin computes it), "u": [step][input], "y": [step][output] (deltatwin's
simulation of the discrete model from rest)}. Loads the arrays as Sandia Rattlesnake's
state-space virtual hardware does (np.load, then signal.StateSpace(A, B, C, D)), and writes
DIR/scipy.json with the largest relative differences:
  frf_drive      C (jwI - A)^-1 B + D from the loaded arrays (numpy solve) vs ours, set-point
                 inputs to acceleration outputs, relative per frequency and output
  frf_hammer     the same for the force inputs, relative to each output's peak over the band
                 (at 1 Hz an accelerance is the small difference of the feedthrough 1/m and
                 the static part: both evaluations lose three to four digits there)
  frf_other      the rotation and force outputs, relative to each output's peak over the band
  frf_freqresp   scipy.signal.freqresp on the TCP x set-point SISO channels, as frf_drive (it
                 goes through a transfer-function polynomial of the model's order)
  zoh            scipy.signal.cont2discrete(..., 'zoh') of the continuous model vs our A, B
  dlsim          scipy.signal.dlsim of the discrete model vs our simulation
and the names/units arrays with their dtype kind.
Exit status 3 with a message on stderr if numpy/scipy cannot be imported.
"""
import json
import sys

try:
    import numpy as np
    from scipy import signal
except ImportError as e:  # the Rust test turns this into a skip or a CI failure
    print(f"state_space_crosscheck: cannot import numpy/scipy: {e}", file=sys.stderr)
    sys.exit(3)


def rel(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def rel_frf(h, ref, in_units, out_units, unit, accel, per_frequency):
    """Largest |h - ref| over the inputs of `unit` and the acceleration outputs (`accel`) or the
    others, relative to the scale of the response: per frequency and output the largest |ref|
    over those inputs (`per_frequency`), or that output's largest |ref| over the band. Entries
    that symmetry makes zero are round-off of that scale, not values of their own."""
    cols = [i for i, u in enumerate(in_units) if u == unit]
    rows = [o for o, u in enumerate(out_units) if (u == "m/s^2") == accel]
    if not cols or not rows:
        return 0.0
    r = ref[:, rows][:, :, cols]
    scale = np.max(np.abs(r), axis=2, keepdims=True)
    if not per_frequency:
        scale = np.max(scale, axis=0, keepdims=True)
    return float(np.max(np.abs(h[:, rows][:, :, cols] - r) / np.maximum(scale, 1e-300)))


def main(d):
    c = np.load(f"{d}/continuous.npz")
    z = np.load(f"{d}/discrete.npz")
    with open(f"{d}/ours.json") as f:
        ours = json.load(f)
    A, B, C, D = c["A"], c["B"], c["C"], c["D"]
    sys_c = signal.StateSpace(A, B, C, D)  # what Rattlesnake builds
    freq = np.asarray(ours["freq_hz"])
    h_ours = np.asarray(ours["frf_re"]) + 1j * np.asarray(ours["frf_im"])
    eye = np.eye(A.shape[0])
    dense = np.array([C @ np.linalg.solve(2j * np.pi * f * eye - A, B) + D for f in freq])
    in_units = [str(v) for v in c["input_units"]]
    out_units = [str(v) for v in c["output_units"]]
    frf_drive = rel_frf(dense, h_ours, in_units, out_units, "m/s^2", True, True)
    frf_hammer = rel_frf(dense, h_ours, in_units, out_units, "N", True, False)
    other = max(rel_frf(dense, h_ours, in_units, out_units, u, False, False)
                for u in set(in_units))
    fr = np.zeros_like(h_ours[:, :3, :])
    for o in range(min(3, C.shape[0])):
        for i in range(B.shape[1]):
            siso = signal.StateSpace(A, B[:, [i]], C[[o]], D[[o]][:, [i]])
            _, fr[:, o, i] = signal.freqresp(siso, 2 * np.pi * freq)
    worst_fr = rel_frf(fr, h_ours[:, :3, :], in_units, out_units[:3], "m/s^2", True, True)
    dt = float(z["dt"])
    ad, bd, _, _, _ = signal.cont2discrete((A, B, C, D), dt, method="zoh")
    zoh = max(rel(ad, z["A"]), rel(bd, z["B"]))
    u = np.asarray(ours["u"])
    _, y, _ = signal.dlsim(signal.dlti(z["A"], z["B"], z["C"], z["D"], dt=dt), u)
    dl = rel(y, np.asarray(ours["y"]))
    out = {
        "frf_drive": frf_drive,
        "frf_hammer": frf_hammer,
        "frf_other": other,
        "frf_freqresp": worst_fr,
        "zoh": zoh,
        "dlsim": dl,
        "dt": dt,
        "states": int(sys_c.A.shape[0]),
        "names": {k: [str(s) for s in c[k]] for k in
                  ["input_names", "input_units", "output_names", "output_units"]},
        "name_kinds": [c[k].dtype.kind for k in
                       ["input_names", "input_units", "output_names", "output_units", "state_names"]],
    }
    with open(f"{d}/scipy.json", "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main(sys.argv[1])
