#!/usr/bin/env python3
"""Cross-check of deltatwin::analysis::exposure against scipy.signal.

Usage: exposure_crosscheck.py DIR

Reads DIR/cases.json ({"x": [...], "cases": [{"name", "fs", "params", "sos", "freqs", "h_re",
"h_im", "analogue_re", "analogue_im", "y"}]}) written by tests/analysis_exposure.rs and writes
DIR/result.json with, per case:
  sosfreqz_rel  max |H_rust - sosfreqz(sos)| / |H|   (the Rust response evaluation)
  sosfilt_rel   max |y_rust - sosfilt(sos, x)| / max |y|   (the Rust filter recursion)
  analogue_rel  max |H_rust_analogue - H_scipy| / |H|, the ISO 2631-1 Annex A product built
                here independently from the parameters with scipy.signal.freqs
  design_db     max |20 lg(|H_rust| / |H_analogue|)| over the case's frequencies
  bilinear_db   the same for the alternative: each section by scipy.signal.bilinear_zpk,
                pre-warped at its own pole frequency
Exit status 3 with a message on stderr if numpy/scipy cannot be imported.
"""
import json
import math
import sys

try:
    import numpy as np
    import scipy
    from scipy import signal
except ImportError as e:  # the Rust test turns this into a skip or a CI failure
    print(f"exposure_crosscheck: cannot import numpy/scipy: {e}", file=sys.stderr)
    sys.exit(3)


def inf(v):
    return math.inf if v is None else float(v)


def analogue_factors(p):
    """(b, a) polynomials in s of Annex A: high-pass, low-pass, transition, step."""
    f1, f2 = inf(p["f1_hz"]), inf(p["f2_hz"])
    f3, f4, q4 = inf(p["f3_hz"]), inf(p["f4_hz"]), float(p["q4"])
    f5, q5, f6, q6 = inf(p["f5_hz"]), float(p["q5"]), inf(p["f6_hz"]), float(p["q6"])
    w = lambda f: 2 * math.pi * f
    q1 = 1 / math.sqrt(2)
    out = [
        ([1.0, 0.0, 0.0], [1.0, w(f1) / q1, w(f1) ** 2]),
        ([w(f2) ** 2], [1.0, w(f2) / q1, w(f2) ** 2]),
    ]
    if math.isfinite(f4):
        # (1 + s/w3) / (1 + s/(Q4 w4) + s^2/w4^2)
        num = [1.0 / w(f3), 1.0] if math.isfinite(f3) else [1.0]
        out.append((num, [1.0 / w(f4) ** 2, 1.0 / (q4 * w(f4)), 1.0]))
    if math.isfinite(f5):
        g = (w(f5) / w(f6)) ** 2
        out.append(
            (
                [g / w(f5) ** 2, g / (q5 * w(f5)), g],
                [1.0 / w(f6) ** 2, 1.0 / (q6 * w(f6)), 1.0],
            )
        )
    return out


def bilinear_sos(p, fs):
    sos = []
    for b, a in analogue_factors(p):
        z, pz, k = signal.tf2zpk(b, a)
        w0 = math.sqrt(abs(np.prod(pz)))  # natural frequency of the pole pair
        fs_eff = w0 / (2 * math.tan(w0 / (2 * fs)))  # pre-warp: exact at w0
        zd, pd, kd = signal.bilinear_zpk(z, pz, k, fs_eff)
        sos.append(signal.zpk2sos(zd, pd, kd)[0])
    return np.array(sos)


def main(d):
    with open(f"{d}/cases.json") as f:
        data = json.load(f)
    x = np.array(data["x"], dtype=np.float64)
    res = []
    for c in data["cases"]:
        fs = float(c["fs"])
        sos = np.array(c["sos"], dtype=np.float64)
        freqs = np.array(c["freqs"], dtype=np.float64)
        h = np.array(c["h_re"]) + 1j * np.array(c["h_im"])
        ha_rust = np.array(c["analogue_re"]) + 1j * np.array(c["analogue_im"])
        _, hs = signal.sosfreqz(sos, worN=freqs, fs=fs)
        y = signal.sosfilt(sos, x)
        yr = np.array(c["y"])
        ha = np.ones_like(freqs, dtype=complex)
        for b, a in analogue_factors(c["params"]):
            _, hf = signal.freqs(b, a, worN=2 * np.pi * freqs)
            ha *= hf
        _, hb = signal.sosfreqz(bilinear_sos(c["params"], fs), worN=freqs, fs=fs)
        res.append(
            {
                "name": c["name"],
                "sosfreqz_rel": float(np.max(np.abs(h - hs) / np.abs(hs))),
                "sosfilt_rel": float(np.max(np.abs(yr - y)) / np.max(np.abs(y))),
                "analogue_rel": float(np.max(np.abs(ha_rust - ha) / np.abs(ha))),
                "design_db": float(np.max(np.abs(20 * np.log10(np.abs(h) / np.abs(ha))))),
                "bilinear_db": float(np.max(np.abs(20 * np.log10(np.abs(hb) / np.abs(ha))))),
            }
        )
    with open(f"{d}/result.json", "w") as f:
        json.dump({"scipy_version": scipy.__version__, "cases": res}, f)


if __name__ == "__main__":
    main(sys.argv[1])
