#!/usr/bin/env python3
"""MuJoCo peer of the compliant twin, side by side: modes, drive FRF and µs per step.

The same mechanism in MuJoCo (`mjcf.py` generates the MJCF from models/delta_shaker.urdf and
models/delta_shaker.toml: links folded into the drive as in the twin, the loops closed by
`equality weld`, the compliant axes as joint and fixed-tendon stiffness and damping, the nuts'
rotor inerter as the armature of a slide relative to the base, the hysteretic feet's Maxwell
branches as auxiliary coordinates, the servo's PI velocity + P position cascade as MuJoCo's
`mujoco.pid` actuator plugin beside a feedforward actuator; the differences from the twin are
listed in mjcf.py), measured in one run against the rapier twin's binary:
  1. modes: `mjd_transitionFD` about home (gravity off: the linear model neglects gravity's
     geometric stiffness), the eigenvalues z of the step's transition matrix as s = ln z / dt, at
     a fine step (1/262144 s: MuJoCo's continuous model) and at the runner's 1/8192 s (Euler and
     implicitfast), beside `deltatwin modal --json` (the pre-sliding elements as their tangent
     springs, the EMA's regime, on both sides), on its feet and anchored;
  2. drive FRF: one slider at a time, a Schroeder multisine of 1-100 Hz every 1 Hz (0.1 m/s^2
     RMS set-point acceleration, 1 s period, 2 s fade-in and settling, 4 periods read), MuJoCo's
     Euler stepped at 1, 2, 3 and 4 steps per runner step (1/8192 s, `COMPLIANT_STEP_RATE_HZ`,
     to 1/32768 s; the longest within 1 % on the worst line is its step at the twin's
     accuracy), implicitfast at 1/8192 s, a tenth of the amplitude and gravity on; the
     platform centre's acceleration by second differences of its position (corrected for the
     difference's own gain) over the set-point, against `deltatwin modal frf` (friction
     sliding, its default) at the same lines: the complex error per line and slider,
     |H_mj[:, j] - H_twin[:, j]| / |H_twin[:, j]| over the three accelerations, median and
     worst over 1-100 Hz. No RK4: it integrates damping explicitly, and the feet's Maxwell
     coordinates are stiff for it;
  3. µs per step: the `deltatwin bench twin` workload (full compliant twin on its feet, servo,
     200 kg payload at 0.5 m, three-axis 2.2 multisine 0.5-30 Hz faded in over 0.5 s, one thread)
     in MuJoCo (`mujoco.rollout`: the step loop in C, one thread; also from a Python loop of
     `mj_step`), at the bench's 1/32000 s, at the runner's 1/8192 s, at 1/16384 s and at the
     equal-accuracy step of section 2, friction off and on (`frictionloss`); integrators and
     solvers surveyed at 1/8192 s; each repeat runs `deltatwin bench twin --json` and then the
     MuJoCo cases back to back (sequentially), medians over repeats; then `deltatwin bench step
     --oversampling 8 --reference 16` for the twin's cost at 1/8192 s.

Run from the repository root (the binary reads models/ relative to it), ≈ 5 min (6 min with
`--repeats 5`; `--quick`, what tests/it/sim/peer.rs runs, ≈ 7 s):
    python3 benches/peers/mujoco_peer.py --bin target/release/deltatwin --out out/mujoco_peer
prints one JSON document (`summary` first in importance: the README's numbers) and writes it
to OUT/mujoco_peer.json with the MJCF used (OUT/*.xml). Needs `pip install mujoco` (4.1; and
numpy). The load average is recorded before and after each timed run; on a shared machine quote
the medians (wall and CPU).
"""
import argparse, json, math, os, subprocess, sys, tempfile, time

import numpy as np

try:
    import mujoco
    from mujoco import rollout
except ImportError:  # pragma: no cover
    sys.exit("this peer needs MuJoCo's Python bindings: pip install mujoco")

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import mjcf  # noqa: E402

STEP_RATE_HZ = 8 * 1024.0  # the runner's step (src/sim/plant/mod.rs COMPLIANT_STEP_RATE_HZ)
BENCH_DT = 1.0 / 32000.0   # src/sim/mod.rs SolverSettings::COMPLIANT_DT_S (bench twin)
STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS


def loadavg():
    with open("/proc/loadavg") as f:
        return " ".join(f.read().split()[:3])


def model_of(mach, **kw):
    xml, info = mjcf.build_mjcf(mach, **kw)
    return mujoco.MjModel.from_xml_string(xml), xml, info


def initial_state(m, d):
    s = np.zeros(mujoco.mj_stateSize(m, STATE))
    mujoco.mj_getState(m, d, s, STATE)
    return s


# --- 1. modes ---------------------------------------------------------------------------------
def mujoco_modes(mach, base, dt, integrator, fmax_hz):
    m, _, _ = model_of(mach, base=base, cardan_friction="presliding", gravity=False, dt=dt,
                       integrator=integrator, tolerance=1e-14, iterations=200)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    nx = 2 * m.nv + m.na
    A = np.zeros((nx, nx))
    mujoco.mjd_transitionFD(m, d, 1e-7, True, A, None, None, None)
    z = np.linalg.eigvals(A)
    s = np.log(z.astype(complex)) / dt
    modes = sorted((abs(x) / (2 * math.pi), -x.real / abs(x), x.imag / (2 * math.pi))
                   for x in s if x.imag > 1e-6 and abs(x) / (2 * math.pi) < fmax_hz)
    n_maxwell = sum(1 for j in range(m.njnt) if m.joint(j).name.startswith("maxwell"))
    return {"dt_s": dt, "integrator": integrator, "max_abs_eig_step": float(np.abs(z).max()),
            "nv": int(m.nv), "n_maxwell": n_maxwell,
            "modes": [{"freq_hz": f, "damping_ratio": zt, "damped_freq_hz": fd} for f, zt, fd in modes]}


def twin_modes(bin_, base):
    out = subprocess.run([bin_, "modal", "--json", "--base", base], check=True,
                         capture_output=True, text=True).stdout
    doc = json.loads(out)
    return {"dof": doc["dof"], "modes": [
        {k: md[k] for k in ("freq_hz", "damping_ratio", "damped_freq_hz", "label", "holder")}
        for md in doc["modes"]]}


def pair_modes(ours, theirs):
    """Pair each twin mode with the nearest MuJoCo pole (|s| and zeta), one to one."""
    used, rows = set(), []
    for o in ours:
        best, bi = None, None
        for i, t in enumerate(theirs):
            if i in used:
                continue
            dist = abs(math.log(t["freq_hz"] / o["freq_hz"])) + abs(t["damping_ratio"] - o["damping_ratio"])
            if best is None or dist < best:
                best, bi = dist, i
        if bi is None:
            continue
        used.add(bi)
        t = theirs[bi]
        rows.append({"label": o["label"], "twin_hz": o["freq_hz"], "twin_zeta": o["damping_ratio"],
                     "mujoco_hz": t["freq_hz"], "mujoco_zeta": t["damping_ratio"],
                     "freq_error": t["freq_hz"] / o["freq_hz"] - 1.0})
    return rows


# --- 2. drive FRF -----------------------------------------------------------------------------
def smooth(t, T):
    """smoothstep5(t/T) and its first two time derivatives."""
    x = np.clip(t / T, 0.0, 1.0)
    inside = (t > 0) & (t < T)
    s = x ** 3 * (10 - 15 * x + 6 * x * x)
    ds = np.where(inside, 30 * x * x * (1 - x) ** 2 / T, 0.0)
    dds = np.where(inside, 60 * x * (1 - x) * (1 - 2 * x) / T ** 2, 0.0)
    return s, ds, dds


def schroeder(t, lines_hz, rms_mps2, fade_s):
    """Displacement, velocity, acceleration of a Schroeder multisine of set-point acceleration."""
    n = len(lines_hz)
    amp = rms_mps2 * math.sqrt(2.0 / n)
    q = np.zeros_like(t); v = np.zeros_like(t); a = np.zeros_like(t)
    for k, f in enumerate(lines_hz, start=1):
        w = 2 * math.pi * f
        ph = -math.pi * k * (k - 1) / n
        arg = w * t + ph
        q += -amp / w ** 2 * np.cos(arg)
        v += amp / w * np.sin(arg)
        a += amp * np.cos(arg)
    s, ds, dds = smooth(t, fade_s)
    return s * q, ds * q + s * v, dds * q + 2 * ds * v + s * a


def mujoco_frf(mach, dt, integrator, solver, lines_hz, rms_mps2, settle_s, periods, gravity,
               base="feet"):
    m, _, info = model_of(mach, base=base, cardan_friction="sliding", gravity=gravity, dt=dt,
                          integrator=integrator, solver=solver)
    _, c, _, mr, _ = mach.servo()
    fs = 1.0 / dt
    per = int(round(fs))  # 1 s period: lines every 1 Hz
    n_settle = int(round(settle_s * fs))
    n = n_settle + periods * per + 1
    t = np.arange(n + 1) * dt
    # The loop's damping acts on the velocity the integrator pairs with the step's positions:
    # MuJoCo's Euler uses v_n (the mean velocity of the step before, t_n - h/2), implicitfast /
    # implicit the step's own v_{n+1} (t_n + h/2): its set-point velocity is taken there.
    # RK4 holds the control over the step (zero-order hold, h/2 of delay): the whole
    # set-point is taken at mid-step.
    shift = {"Euler": -0.5 * dt, "RK4": 0.5 * dt}.get(integrator, 0.5 * dt)
    shift_all = 0.5 * dt if integrator == "RK4" else 0.0
    H = np.zeros((3, 3, len(lines_hz)), complex)
    wall = 0.0
    for j in range(3):
        q, _, _ = schroeder(t, lines_hz, rms_mps2, 0.5 * settle_s)
        qc, _, ac = schroeder(t + shift_all, lines_hz, rms_mps2, 0.5 * settle_s)
        _, vc, _ = schroeder(t + shift, lines_hz, rms_mps2, 0.5 * settle_s)
        ctrl = np.zeros((1, n, 6))
        ctrl[0, :, j] = qc[:n]  # the loop's set-point
        ctrl[0, :, 3 + j] = c * vc[:n] + mr * ac[:n]  # velocity and acceleration feedforward
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        s0 = initial_state(m, d)
        t0 = time.perf_counter()
        _, sd = rollout.rollout(m, d, s0[None], ctrl)
        wall += time.perf_counter() - t0
        x = sd[0, :, :3]  # TCP position at t_n (before step n)
        acc = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt ** 2  # at t_1 .. t_{n-2}
        i0 = n_settle  # samples n_settle .. n_settle + periods*per - 1 (acc index i0 - 1 ...)
        seg_a = acc[i0 - 1:i0 - 1 + periods * per]
        seg_q = q[i0:i0 + periods * per]
        A = np.fft.rfft(seg_a, axis=0)
        Q = np.fft.rfft(seg_q)
        bins = (np.asarray(lines_hz) * periods).round().astype(int)
        w = 2 * math.pi * np.asarray(lines_hz)
        gain = (2 - 2 * np.cos(w * dt)) / (w * dt) ** 2  # the second difference's own gain
        H[:, j, :] = (A[bins, :] / Q[bins, None]).T / gain
    steps = 3 * n
    return H, {"integrator": integrator, "solver": solver, "dt_s": dt, "gravity": gravity,
               "steps": steps, "wall_s": wall, "us_per_step": wall / steps * 1e6}


def twin_frf(bin_, lines_hz):
    with tempfile.TemporaryDirectory() as dd:
        subprocess.run([bin_, "modal", "frf", "--out", dd, "--from-hz", str(lines_hz[0]),
                        "--to-hz", str(lines_hz[-1]), "--lines", str(len(lines_hz))],
                       check=True, capture_output=True, text=True)
        data = np.genfromtxt(os.path.join(dd, "drive_frf.csv"), delimiter=",", names=True)
    f = data["freq_hz"]
    assert np.allclose(f, lines_hz), "the twin's FRF lines are not the peer's"
    H = np.zeros((3, 3, len(f)), complex)
    for o, ax in enumerate("xyz"):
        for j in range(3):
            H[o, j] = data[f"a{ax}_per_q{j+1}_re"] + 1j * data[f"a{ax}_per_q{j+1}_im"]
    return H


def frf_error(Hm, Ht, lines_hz):
    """Per slider j and line: |H_mj[:, j] - H_twin[:, j]| / |H_twin[:, j]| (2-norm over x, y, z)."""
    e = np.linalg.norm(Hm - Ht, axis=0) / np.linalg.norm(Ht, axis=0)  # (3 inputs, lines)
    worst = np.unravel_index(np.argmax(e), e.shape)
    bands = {}
    for lo, hi in ((1, 20), (20, 50), (50, 100)):
        sel = (np.asarray(lines_hz) >= lo) & (np.asarray(lines_hz) <= hi)
        bands[f"{lo}-{hi}_hz"] = {"median": float(np.median(e[:, sel])), "worst": float(e[:, sel].max())}
    # The dominant entry of each column, as magnitude and phase errors.
    dom = []
    for j in range(3):
        o = int(np.argmax(np.abs(Ht[:, j, 0])))
        r = Hm[o, j] / Ht[o, j]
        dom.append({"entry": f"a{'xyz'[o]}/q{j+1}", "mag_ratio_worst": float(np.abs(np.abs(r) - 1).max()),
                    "phase_deg_worst": float(np.degrees(np.abs(np.angle(r))).max())})
    return {"median": float(np.median(e)), "worst": float(e.max()),
            "worst_at": {"slider": int(worst[0]) + 1, "freq_hz": float(lines_hz[worst[1]])},
            "by_band": bands, "dominant_entries": dom,
            "per_line": {"freq_hz": list(map(float, lines_hz)),
                         "max_over_sliders": [float(x) for x in e.max(axis=0)]}}


# --- 3. µs per step on the bench twin's workload -----------------------------------------------
def bench_trajectory(mach, dt, duration_s, seed=22):
    """The `bench twin` workload's set-points (src/sim/bench.rs): the 2.2 multisine (harmonics
    k/T in 0.5-30 Hz, each 10/N m/s^2, z x 1.5, uniform random phases; numpy's generator, not
    the twin's ChaCha8: the same recipe, other phases), faded in over 0.5 s, through the IK,
    velocity and acceleration by central differences as `TwinWorkload::drive`."""
    T = duration_s
    kmin, kmax = max(1, math.ceil(0.5 * T)), math.floor(30.0 * T + 1e-9)
    ks = np.arange(kmin, kmax + 1)
    rng = np.random.default_rng(seed)
    steps = int(round(T / dt))
    t = np.arange(steps + 1) * dt
    disp = np.zeros((steps + 1, 3))
    for ax in range(3):
        amp = (1.5 if ax == 2 else 1.0) * 10.0 / len(ks)
        ph = rng.uniform(0, 2 * math.pi, len(ks))
        for kk, p in zip(ks, ph):
            w = 2 * math.pi * kk / T
            disp[:, ax] += -amp / w ** 2 * np.cos(w * t + p)
    disp *= smooth(t, 0.5)[0][:, None]
    q = np.zeros_like(disp)
    tcp = mach.platform_tcp
    for i in range(3):
        _, la, lb, ub, _ = mach.chain(i)
        s = mach.home[mach.joints[lb]["child"]]
        b_home = mach.home[mach.joints[ub]["child"]]
        L = np.linalg.norm(b_home - s)
        b = b_home + disp
        dxy = b[:, :2] - s[:2]
        q[:, i] = b[:, 2] - s[2] - np.sqrt(L * L - (dxy ** 2).sum(axis=1))
    v = np.zeros_like(q); a = np.zeros_like(q)
    v[1:-1] = (q[2:] - q[:-2]) / (2 * dt)
    a[1:-1] = (q[2:] - 2 * q[1:-1] + q[:-2]) / dt ** 2
    return q[1:-1], v[1:-1], a[1:-1], float(np.abs(disp).max(axis=0).max())


class MujocoBench:
    """The workload built once (model, controls); `time_once` runs it from rest and times it."""

    def __init__(self, mach, dt, duration_s, integrator, solver, friction, iterations=100,
                 tolerance=1e-8):
        self.m, self.xml, _ = model_of(mach, base="feet", cardan_friction="sliding",
                                       payload_kg=200.0, gravity=True, dt=dt,
                                       integrator=integrator, solver=solver, friction=friction,
                                       iterations=iterations, tolerance=tolerance)
        _, c, _, mr, _ = mach.servo()
        q, v, a, self.peak_disp_m = bench_trajectory(mach, dt, duration_s)
        self.ctrl = np.ascontiguousarray(np.hstack([q, c * v + mr * a])[None])
        self.meta = {"dt_s": dt, "integrator": integrator, "solver": solver, "friction": friction,
                     "iterations": iterations, "tolerance": tolerance,
                     "steps": int(self.ctrl.shape[1])}

    def time_once(self):
        m, n = self.m, self.ctrl.shape[1]
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        s0 = initial_state(m, d)
        lb = loadavg()
        c0 = time.process_time()
        t0 = time.perf_counter()
        _, sd = rollout.rollout(m, d, s0[None], self.ctrl)
        wall = time.perf_counter() - t0
        cpu = time.process_time() - c0
        tcp = sd[0, :, :3]
        return {"us_per_step": wall / n * 1e6, "cpu_us_per_step": cpu / n * 1e6,
                "finite": bool(np.isfinite(tcp).all()),
                "tcp_peak_dev_m": float(np.abs(tcp - tcp[0]).max()),
                "loadavg_before": lb, "loadavg_after": loadavg()}

    def time_python_loop(self, steps):
        """The same steps from a Python loop of `mj_step` (ctrl written each step)."""
        m = self.m
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        ctrl = self.ctrl[0]
        n = min(steps, ctrl.shape[0])
        its = 0
        lb = loadavg()
        t0 = time.perf_counter()
        for i in range(n):
            d.ctrl[:] = ctrl[i]
            mujoco.mj_step(m, d)
            its += d.solver_niter[0]
        wall = time.perf_counter() - t0
        return {"us_per_step": wall / n * 1e6, "steps": n, "solver_iterations_mean": its / n,
                "loadavg_before": lb, "loadavg_after": loadavg()}


def summarise(runs):
    return {"us_per_step_median": float(np.median([r["us_per_step"] for r in runs])),
            "cpu_us_per_step_median": float(np.median([r["cpu_us_per_step"] for r in runs])),
            "us_per_step_all": [r["us_per_step"] for r in runs],
            "finite": all(r["finite"] for r in runs), "runs": runs}


def twin_bench_once(bin_, duration_s):
    lb = loadavg()
    doc = json.loads(subprocess.run([bin_, "bench", "twin", "--json", "--duration-s",
                                     str(duration_s)], check=True, capture_output=True,
                                    text=True).stdout)
    r = doc["result"]
    return {"us_per_step": r["us_per_step"], "cpu_us_per_step": r.get("cpu_us_per_step"),
            "steps": r["steps"], "finite": True, "loadavg_before": lb,
            "loadavg_after": loadavg()}, doc["settings"]


def twin_bench_step(bin_):
    """The runner's path at 8 steps per 1024 Hz sample (1/8192 s) from `deltatwin bench step`
    (its scenario: the unloaded machine on its feet, friction on; reference 16 steps a sample):
    the twin's µs per step at the runner's step."""
    lb = loadavg()
    doc = json.loads(subprocess.run([bin_, "bench", "step", "--oversampling", "8", "--reference",
                                     "16", "--json"], check=True, capture_output=True,
                                    text=True).stdout)
    c = doc["result"]["cases"][0]
    return {"dt_s": c["dt_s"], "us_per_step": c["us_per_step"],
            "drive_frf_worst_vs_1_16384": c["drive_frf"]["worst"],
            "scenario": doc["settings"]["scenario"], "loadavg_before": lb,
            "loadavg_after": loadavg()}


def summary(out):
    """The README's numbers, pulled from the sections that ran."""
    sm = {}
    if "modes" in out:
        for base, r in out["modes"].items():
            sm[f"modes_{base}"] = [
                {"label": p["label"], "twin_hz": round(p["twin_hz"], 3),
                 "twin_zeta": round(p["twin_zeta"], 4),
                 "mujoco_hz": round(p["mujoco_hz"], 3), "mujoco_zeta": round(p["mujoco_zeta"], 4),
                 "mujoco_1_8192_euler_hz": round(q["mujoco_hz"], 3)}
                for p, q in zip(r["fine_euler"]["paired"], r["runner_euler"]["paired"])]
    if "drive_frf" in out:
        sm["drive_frf_error"] = [
            {"integrator": r["integrator"], "dt_s": r["dt_s"], "rms_mps2": r["rms_set_point_accel_mps2"],
             "gravity": r["gravity"], "median": r["error"]["median"], "worst": r["error"]["worst"],
             "worst_at_hz": r["error"]["worst_at"]["freq_hz"],
             "worst_vs_own_1_65536": r.get("error_vs_own_reference", {}).get("worst")}
            for r in out["drive_frf"]["runs"]]
        sm["drive_frf_steps_per_runner_step"] = {
            "within_1pc_of_linear_model": out["drive_frf"]["equal_accuracy_steps_per_runner_step"],
            "within_1pc_of_own_1_65536": out["drive_frf"].get("own_rule_steps_per_runner_step")}
    if "bench" in out:
        b = out["bench"]
        sm["us_per_step"] = {
            "rapier_bench_twin_1_32000": b["rapier_bench_twin"]["us_per_step_median"],
            "rapier_bench_twin_1_32000_cpu": b["rapier_bench_twin"]["cpu_us_per_step_median"],
            **{f"mujoco_{k}": v["us_per_step_median"] for k, v in b["mujoco"].items()},
            **{f"mujoco_{k}_cpu": v["cpu_us_per_step_median"] for k, v in b["mujoco"].items()},
            "ratio_1_32000_median_of_pairs": b["ratio_rapier_over_mujoco_1_32000_median"]}
        if "rapier_bench_step_1_8192" in b:
            rs = b["rapier_bench_step_1_8192"]["us_per_step"]
            sm["us_per_step"]["rapier_bench_step_1_8192"] = rs
            sm["us_per_step"]["ratio_1_8192"] = b["ratio_rapier_over_mujoco_1_8192"]
            # Wall seconds per simulated second at equal drive-FRF accuracy (<= 1 % worst line,
            # friction on): the twin at 1/8192 s, MuJoCo's Euler at the longest step within 1 %
            # of the linear model, and of its own 1/65536 s run (the twin's own rule).
            for tag, case in (("equal_accuracy_wall_s_per_sim_s", "equal_accuracy_friction"),
                              ("own_rule_wall_s_per_sim_s", "own_rule_friction")):
                eq = b["mujoco"].get(case)
                if case == "own_rule_friction" and eq is None and out.get("drive_frf", {}).get(
                        "own_rule_steps_per_runner_step") == out.get("drive_frf", {}).get(
                        "equal_accuracy_steps_per_runner_step"):
                    eq = b["mujoco"].get("equal_accuracy_friction")
                if eq is None:
                    continue
                mj = eq["us_per_step_median"] * 1e-6 / eq["dt_s"]
                sm[tag] = {"rapier_1_8192": rs * 1e-6 * STEP_RATE_HZ,
                           f"mujoco_euler_friction_1_{int(round(1 / eq['dt_s']))}": mj,
                           "mujoco_steps_per_runner_step": round(1 / (eq["dt_s"] * STEP_RATE_HZ)),
                           "ratio": rs * 1e-6 * STEP_RATE_HZ / mj}
    return sm


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True, help="deltatwin binary (run from the repository root)")
    ap.add_argument("--model", default="models/delta_shaker.toml")
    ap.add_argument("--out", default="out/mujoco_peer")
    ap.add_argument("--bench-duration-s", type=float, default=5.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--frf-rms-mps2", type=float, default=0.1)
    ap.add_argument("--no-bench-step", action="store_true",
                    help="skip `deltatwin bench step` (the twin's cost at 1/8192 s, ≈ 50 s)")
    ap.add_argument("--skip", default="", help="comma list of sections to skip: modes,frf,bench")
    ap.add_argument("--quick", action="store_true",
                    help="the test's run (tests/it/sim/peer.rs, ≈ 7 s): the modes, the drive FRF "
                         "at the runner's step only, no bench")
    a = ap.parse_args()
    skip = set(filter(None, a.skip.split(",")))
    if a.quick:
        skip.add("bench")
    os.makedirs(a.out, exist_ok=True)
    mach = mjcf.Machine(a.model)
    out = {"mujoco_version": mujoco.__version__, "model": a.model, "bin": a.bin,
           "loadavg_start": loadavg(), "step_rate_hz": STEP_RATE_HZ}
    dt = 1.0 / STEP_RATE_HZ

    if "modes" not in skip:
        modes = {}
        for base in ("feet", "anchored"):
            ours = twin_modes(a.bin, base)
            fine = mujoco_modes(mach, base, 1.0 / 262144, "Euler", 150.0)
            # Two welds lock 12 of MuJoCo's joint coordinates and three tendon equalities hold
            # the rotors to the nuts; the feet's Maxwell coordinates are first-order states
            # (the twin's linear model counts them as states, not degrees of freedom).
            rows = {"twin_dof": ours["dof"], "mujoco_dof": fine["nv"] - 12 - 3 - fine["n_maxwell"],
                    "twin_mode_count": sum(1 for o in ours["modes"] if o["freq_hz"] < 150),
                    "mujoco_mode_count": len(fine["modes"])}
            for tag, integ, h in (("fine_euler", "Euler", 1.0 / 262144),
                                  ("runner_euler", "Euler", dt),
                                  ("runner_implicitfast", "implicitfast", dt)):
                mm = fine if tag == "fine_euler" else mujoco_modes(mach, base, h, integ, 150.0)
                rows[tag] = {"dt_s": h, "integrator": integ, "max_abs_eig_step": mm["max_abs_eig_step"],
                             "paired": pair_modes([o for o in ours["modes"] if o["freq_hz"] < 150], mm["modes"])}
            modes[base] = rows
        out["modes"] = modes

    if "frf" not in skip:
        lines = np.arange(1.0, 101.0)
        Ht = twin_frf(a.bin, lines)
        frf = {"lines_hz": [1, 100, 1], "rms_set_point_accel_mps2": a.frf_rms_mps2,
               "excitation": "one slider at a time, Schroeder multisine 1-100 Hz every 1 Hz, 1 s period, 2 s fade-in and settling, 4 periods",
               "reference": "deltatwin modal frf (linear model of the twin, friction sliding, base on feet)",
               "runs": []}
        # (integrator, step, set-point RMS, gravity): the runner's step with each integrator; a
        # tenth of the amplitude (the delta's kinematic nonlinearity, absent from the linear
        # model, sets the floor at low lines); a finer step (the integrator's own error); gravity
        # on (the sag and its geometric stiffness, absent from the linear model).
        # Euler at 1, 2, 3 and 4 steps per runner step: the longest within 1 % on the worst
        # line is MuJoCo's step at the twin's accuracy (the bench's "equal accuracy" case).
        euler_steps = (1,) if a.quick else (1, 2, 3, 4)
        others = [] if a.quick else [("implicitfast", dt, a.frf_rms_mps2, False),
                                     ("Euler", dt, 0.1 * a.frf_rms_mps2, False),
                                     ("Euler", dt, a.frf_rms_mps2, True)]
        # MuJoCo's own converged reference (Euler at 1/65536 s, as the twin's `bench step`
        # takes rapier's): the step rule the twin obeys, applied to MuJoCo, without the two
        # models' differences that the comparison with the linear model also holds.
        H_own = None
        if not a.quick:
            H_own, ref_meta = mujoco_frf(mach, dt / 8, "Euler", "Newton", lines, a.frf_rms_mps2,
                                         2.0, 4, False)
            ref_meta["error"] = frf_error(H_own, Ht, lines)
            ref_meta["error"].pop("per_line")
            frf["own_reference"] = ref_meta
        for integ, h, rms, grav in ([("Euler", dt / k, a.frf_rms_mps2, False) for k in euler_steps]
                                    + others):
            Hm, meta = mujoco_frf(mach, h, integ, "Newton", lines, rms, 2.0, 4, grav)
            meta["rms_set_point_accel_mps2"] = rms
            meta["error"] = frf_error(Hm, Ht, lines)
            if frf["runs"]:
                meta["error"].pop("per_line")
            if H_own is not None and rms == a.frf_rms_mps2 and not grav:
                own = frf_error(Hm, H_own, lines)
                meta["error_vs_own_reference"] = {k: own[k] for k in ("median", "worst", "worst_at")}
            frf["runs"].append(meta)
        euler = list(zip(euler_steps, frf["runs"]))
        within = [k for k, r in euler if r["error"]["worst"] < 0.01]
        frf["equal_accuracy_steps_per_runner_step"] = within[0] if within else None
        own = [k for k, r in euler if r.get("error_vs_own_reference", {}).get("worst", 1) < 0.01]
        frf["own_rule_steps_per_runner_step"] = own[0] if own else None
        out["drive_frf"] = frf

    if "bench" not in skip:
        D = a.bench_duration_s
        bench = {"duration_s": D, "repeats": a.repeats,
                 "workload": "full compliant twin on its feet, servo, 200 kg payload (CoM 0.5 m), "
                             "three-axis 2.2 multisine 0.5-30 Hz faded in over 0.5 s, gravity, one thread",
                 "pairing": "each repeat runs the twin's `bench twin` and then every MuJoCo case, "
                            "back to back; medians over repeats"}
        # Integrators and solvers at the runner's step: 1 s of the workload, median of 3.
        survey = []
        cases_survey = [(i, sv) for i in ("Euler", "implicitfast") for sv in ("Newton", "CG", "PGS")]
        # No RK4: it integrates damping explicitly, and the feet's Maxwell coordinates (damper
        # over armature 1e6 1/s, mjcf.py) are stiff for any explicit damping at these steps.
        for integ, solver in cases_survey:
            wb = MujocoBench(mach, dt, 1.0, integ, solver, False)
            runs = [wb.time_once() for _ in range(3)]
            py = wb.time_python_loop(2000)
            survey.append({"integrator": integ, "solver": solver,
                           "us_per_step_median": summarise(runs)["us_per_step_median"],
                           "solver_iterations_mean": py["solver_iterations_mean"],
                           "finite": all(r["finite"] for r in runs)})
        bench["survey_1_8192"] = survey
        cases = {"1_32000": (BENCH_DT, False), "1_32000_friction": (BENCH_DT, True),
                 "1_8192": (dt, False), "1_8192_friction": (dt, True),
                 "1_16384": (0.5 * dt, False)}
        # MuJoCo's Euler at the longest step within 1 % on the drive FRF (section 2), as the
        # twin is at 1/8192 s: friction on, as the twin's `bench step` has it.
        k_eq = out.get("drive_frf", {}).get("equal_accuracy_steps_per_runner_step")
        if k_eq:
            cases["equal_accuracy_friction"] = (dt / k_eq, True)
        k_own = out.get("drive_frf", {}).get("own_rule_steps_per_runner_step")
        if k_own and k_own != k_eq:
            cases["own_rule_friction"] = (dt / k_own, True)
        wbs = {tag: MujocoBench(mach, h, D, "Euler", "Newton", fr) for tag, (h, fr) in cases.items()}
        for tag, wb in wbs.items():
            with open(os.path.join(a.out, f"delta_shaker_bench_{tag}.xml"), "w") as f:
                f.write(wb.xml)
        twin_runs, mj_runs, ratios = [], {tag: [] for tag in cases}, []
        for _ in range(a.repeats):
            tr, settings = twin_bench_once(a.bin, D)
            twin_runs.append(tr)
            for tag, wb in wbs.items():
                mj_runs[tag].append(wb.time_once())
            ratios.append(tr["us_per_step"] / mj_runs["1_32000"][-1]["us_per_step"])
        bench["rapier_bench_twin"] = {"settings": settings, **summarise(twin_runs)}
        bench["mujoco"] = {tag: {**wbs[tag].meta, **summarise(mj_runs[tag])} for tag in cases}
        for tag in ("1_32000", "1_8192"):
            bench["mujoco"][tag]["python_loop"] = wbs[tag].time_python_loop(20000)
        bench["ratio_rapier_over_mujoco_1_32000_pairs"] = ratios
        bench["ratio_rapier_over_mujoco_1_32000_median"] = float(np.median(ratios))
        bench["ratio_rapier_over_mujoco_1_32000_friction"] = (
            bench["rapier_bench_twin"]["us_per_step_median"]
            / bench["mujoco"]["1_32000_friction"]["us_per_step_median"])
        if not a.no_bench_step:
            bs = twin_bench_step(a.bin)
            bench["rapier_bench_step_1_8192"] = bs
            bench["ratio_rapier_over_mujoco_1_8192"] = (
                bs["us_per_step"] / bench["mujoco"]["1_8192"]["us_per_step_median"])
        out["bench"] = bench

    out["summary"] = summary(out)
    xml, _ = mjcf.build_mjcf(mach, base="feet", cardan_friction="sliding", dt=dt, integrator="Euler")
    with open(os.path.join(a.out, "delta_shaker.xml"), "w") as f:
        f.write(xml)
    out["loadavg_end"] = loadavg()
    text = json.dumps(out, indent=2)
    with open(os.path.join(a.out, "mujoco_peer.json"), "w") as f:
        f.write(text)
    print(text)


if __name__ == "__main__":
    main()
