#!/usr/bin/env python3
"""Cross-check of deltatwin::analysis against scipy.signal.

Usage: scipy_crosscheck.py DIR

Reads DIR/x.txt, DIR/y.txt (one float per line, shortest round-trip repr) and DIR/cases.json
(a list of {"name", "fs", "window", "nperseg", "noverlap", "detrend"}), and writes
DIR/scipy.json with, per case, the scipy results:
  welch(x), welch(y)          scaling='density', average='mean', one-sided
  csd(x, y)                   (conjugate on x), as [re...], [im...]
  coherence(x, y)
  H1 = csd(x, y) / welch(x)
Exit status 3 with a message on stderr if numpy/scipy cannot be imported.
"""
import json
import sys

try:
    import numpy as np
    from scipy import signal
except ImportError as e:  # the Rust test turns this into a skip or a CI failure
    print(f"scipy_crosscheck: cannot import numpy/scipy: {e}", file=sys.stderr)
    sys.exit(3)


def main(d):
    x = np.loadtxt(f"{d}/x.txt", dtype=np.float64)
    y = np.loadtxt(f"{d}/y.txt", dtype=np.float64)
    with open(f"{d}/cases.json") as f:
        cases = json.load(f)
    out = {"scipy_version": __import__("scipy").__version__, "cases": {}}
    for c in cases:
        kw = dict(
            fs=c["fs"],
            window=c["window"],
            nperseg=c["nperseg"],
            noverlap=c["noverlap"],
            detrend=False if c["detrend"] == "none" else "constant",
            scaling="density",
            return_onesided=True,
        )
        f, pxx = signal.welch(x, average="mean", **kw)
        _, pyy = signal.welch(y, average="mean", **kw)
        _, pxy = signal.csd(x, y, average="mean", **kw)
        coh_kw = {k: v for k, v in kw.items() if k not in ("scaling", "return_onesided")}
        _, coh = signal.coherence(x, y, **coh_kw)
        h1 = pxy / pxx
        out["cases"][c["name"]] = {
            "freq_hz": f.tolist(),
            "pxx": pxx.tolist(),
            "pyy": pyy.tolist(),
            "pxy_re": pxy.real.tolist(),
            "pxy_im": pxy.imag.tolist(),
            "coherence": coh.tolist(),
            "h1_re": h1.real.tolist(),
            "h1_im": h1.imag.tolist(),
        }
    with open(f"{d}/scipy.json", "w") as f:
        json.dump(out, f)


if __name__ == "__main__":
    main(sys.argv[1])
