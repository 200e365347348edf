#!/usr/bin/env python3
"""Vectorised numpy peer of the normalised atlas (thesis 2.1.2), for the speed ratio.

Same computation as `deltatwin design atlas`: positions k*step on the square of side 1, only
y >= 0 (mirror symmetry), pairs that cannot reach the farthest corner set to 0, ICN =
sqrt(lambda_min / lambda_max) of J^T J with J rows [d_x/h, d_y/h, 1], d = p - D u_i,
h = sqrt(L^2 - |d|^2), batched over all positions and all D of one L. Two eigenvalue methods:
  --method deflation (default): the same algorithm as the Rust kernel, vectorised: the root of
      the trigonometric cubic farthest from the other two (np.arccos/np.cos), then the other two
      from the 2x2 compression of J^T J onto the complement of its eigenvector;
  --method eigvalsh: numpy.linalg.eigvalsh (LAPACK) on the stacked 3x3 matrices.

One run measures both on the same sub-grid and compares the numbers:
    python3 benches/peers/atlas_numpy.py --bin target/release/deltatwin \
        --l-range 20:24:0.1 --d-range 1:40:0.1
prints a JSON document: wall times, throughputs (ICN evaluations / s), ratio, max |difference|,
and the load average before and after each run.
"""
import argparse, json, math, os, subprocess, tempfile, time
import numpy as np


def rng(s):
    a, b, c = (float(v) for v in s.split(":"))
    n = int(math.floor((b - a) / c + 1e-9))
    return a + np.arange(n + 1) * c


def loadavg():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def ratio_eigvalsh(A):
    lam = np.linalg.eigvalsh(A)
    return lam[..., 0] / lam[..., 2]


def ratio_deflation(A):
    gxx, gyy, gxy = A[..., 0, 0], A[..., 1, 1], A[..., 0, 1]
    sx, sy = A[..., 0, 2], A[..., 1, 2]
    m = (gxx + gyy + 3.0) / 3.0
    b0, b1, b2 = gxx - m, gyy - m, 3.0 - m
    p = (b0 * b0 + b1 * b1 + b2 * b2 + 2.0 * (gxy * gxy + sx * sx + sy * sy)) / 6.0
    det = b0 * (b1 * b2 - sy * sy) - gxy * (gxy * b2 - sy * sx) + sx * (gxy * sy - b1 * sx)
    sp = np.sqrt(p)
    c = np.clip(0.5 * det / (p * sp), -1.0, 1.0)
    top = c < 0.0
    t = np.cos(np.arccos(np.abs(c)) / 3.0)
    mu = m + np.where(top, -1.0, 1.0) * 2.0 * sp * t
    M = A - mu[..., None, None] * np.eye(3)
    r0, r1, r2 = M[..., 0, :], M[..., 1, :], M[..., 2, :]
    cands = np.stack([np.cross(r0, r1), np.cross(r0, r2), np.cross(r1, r2)], axis=-2)
    n2 = np.einsum("...ki,...ki->...k", cands, cands)
    best = np.argmax(n2, axis=-1)
    v = np.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    v = v / np.sqrt(np.take_along_axis(n2, best[..., None], axis=-1))
    vx, vy, vz = v[..., 0], v[..., 1], v[..., 2]
    sg = np.where(vz >= 0.0, 1.0, -1.0)
    ah = -1.0 / (sg + vz)
    bh = vx * vy * ah
    w1 = np.stack([1.0 + sg * vx * vx * ah, sg * bh, -sg * vx], axis=-1)
    w2 = np.stack([bh, sg + vy * vy * ah, -vy], axis=-1)
    aw1 = np.einsum("...ij,...j->...i", A, w1)
    aw2 = np.einsum("...ij,...j->...i", A, w2)
    k11 = np.einsum("...i,...i->...", w1, aw1)
    k22 = np.einsum("...i,...i->...", w2, aw2)
    k12 = np.einsum("...i,...i->...", w1, aw2)
    mid, hd = 0.5 * (k11 + k22), 0.5 * (k11 - k22)
    hg = np.sqrt(hd * hd + k12 * k12)
    lmax = np.where(top, mid + hg, mu)
    lmin = np.where(top, mu, mid - hg)
    r = lmin / lmax
    # Numerically isotropic A (undefined v): eigvalsh, as the Rust kernel falls back to the SVD.
    bad = ~np.isfinite(r)
    if bad.any():
        r[bad] = ratio_eigvalsh(A[bad])
    return r


def atlas(link, offset, step, method):
    n = int(round(0.5 / step))
    k = np.arange(-n, n + 1)
    xs, ys = np.meshgrid(k * step, np.arange(0, n + 1) * step, indexing="ij")
    px, py = xs.ravel(), ys.ravel()  # y >= 0 half, mirror symmetry
    corners = np.array([[-n, -n], [-n, n], [n, -n], [n, n]], float) * step
    th = np.array([0.0, 2 * math.pi / 3, 4 * math.pi / 3])
    ux, uy = np.cos(th), np.sin(th)
    s_min = np.zeros((link.size, offset.size))
    s_max = np.zeros_like(s_min)
    evals = 0
    for i, L in enumerate(link):
        # Feasibility: the farthest corner from each actuator within reach.
        ax = offset[:, None] * ux[None, :]  # (nD, 3)
        ay = offset[:, None] * uy[None, :]
        cd = (corners[:, 0, None, None] - ax[None]) ** 2 + (corners[:, 1, None, None] - ay[None]) ** 2
        ok = np.all(cd < L * L, axis=(0, 2))
        idx = np.nonzero(ok)[0]
        if idx.size == 0:
            continue
        dx = px[None, :, None] - ax[idx][:, None, :]  # (nd, npts, 3)
        dy = py[None, :, None] - ay[idx][:, None, :]
        h = np.sqrt(L * L - (dx * dx + dy * dy))
        J = np.empty(dx.shape + (3,))
        J[..., 0] = dx / h
        J[..., 1] = dy / h
        J[..., 2] = 1.0
        # J[..., i, :] is row i: reshape to (nd, npts, 3 rows, 3 cols).
        A = np.einsum("...ki,...kj->...ij", J, J)
        ratio = np.clip(method(A), 0.0, None)
        s_min[i, idx] = np.sqrt(ratio.min(axis=1))
        s_max[i, idx] = np.sqrt(ratio.max(axis=1))
        evals += idx.size * px.size
    return s_min, s_max, evals


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--l-range", default="20:24:0.1")
    ap.add_argument("--d-range", default="1:40:0.1")
    ap.add_argument("--grid", type=float, default=0.01)
    ap.add_argument("--bin", help="deltatwin binary to time on the same sub-grid")
    ap.add_argument("--method", choices=["deflation", "eigvalsh"], default="deflation")
    a = ap.parse_args()
    link, offset = rng(a.l_range), rng(a.d_range)
    out = {"l_range": a.l_range, "d_range": a.d_range, "grid": a.grid, "method": a.method}
    method = ratio_deflation if a.method == "deflation" else ratio_eigvalsh
    lb = loadavg()
    t0 = time.perf_counter()
    s_min, s_max, evals = atlas(link, offset, a.grid, method)
    tn = time.perf_counter() - t0
    out["numpy"] = {"wall_s": tn, "evaluations": evals, "per_s": evals / tn,
                    "threads": os.environ.get("OMP_NUM_THREADS", "numpy default"),
                    "loadavg_before": lb, "loadavg_after": loadavg()}
    if a.bin:
        with tempfile.TemporaryDirectory() as d:
            lb = loadavg()
            t0 = time.perf_counter()
            doc = json.loads(subprocess.run(
                [a.bin, "design", "atlas", "--out", d, "--l-range", a.l_range, "--d-range",
                 a.d_range, "--grid", str(a.grid), "--no-plot", "--json"],
                check=True, capture_output=True, text=True).stdout)
            tr = time.perf_counter() - t0
            rs_min = np.load(os.path.join(d, "s_min.npy"))
            rs_max = np.load(os.path.join(d, "s_max.npy"))
        ts = doc["timing"]["surfaces_wall_s"]
        ev = doc["atlas"]["stats"]["evaluations"]
        out["deltatwin"] = {"surfaces_wall_s": ts, "process_wall_s": tr, "evaluations": ev,
                            "per_s": ev / ts, "threads": doc["timing"]["threads"],
                            "loadavg_before": lb, "loadavg_after": loadavg()}
        out["throughput_ratio"] = (ev / ts) / (evals / tn)
        out["wall_ratio"] = tn / ts
        out["max_abs_diff_s_min"] = float(np.max(np.abs(rs_min - s_min)))
        out["max_abs_diff_s_max"] = float(np.max(np.abs(rs_max - s_max)))
        out["feasibility_agrees"] = bool(np.array_equal(rs_max == 0, s_max == 0))
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
