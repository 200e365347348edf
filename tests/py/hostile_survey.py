#!/usr/bin/env python3
"""The hostile-input survey of issue 16, re-runnable against any build.

Usage: python3 tests/py/hostile_survey.py --bin PATH/deltatwin --repo REPO_DIR [--timeout S]
       [--json OUT.json] [--only ID,ID]

Each case is one root cause the issue lists (crashes, unbounded memory, hangs, input errors
reported as internal, misleading messages, inputs accepted silently), made from the *given
repository's own* scenario and model files (so an older commit is surveyed with its own
files), run under a 6 GB address-space cap and a timeout. Outcome per case:

- `refused`  exit 2 with a message on stderr (and no panic; for the misleading-message cases,
             with the words of WORDS in it, else `misled`);
- `warned`   exit 0 with "warning" in the output (allowed where a what-if may go there; read
             the warning: the survey does not check what it names);
- `exit 0`, `exit 1`, `crash N` (exit ≥ 101 or a signal), `timeout` — all "other";
- `n/a`      the mutation's text is not in that commit's files.

The table's bottom line counts "refused clearly" (refused + warned) against "other". The
survey prints; it asserts nothing (the regression tests in tests/it/cli/hostile.rs do).
"""
import argparse
import json
import os
import re
import resource
import shutil
import subprocess
import sys
import tempfile

CAP_BYTES = 6 * 1024**3

# (id, class, description, kind, spec)
# kind "argv": spec = argv list ({tmp} replaced by the case's temporary folder)
# kind "scenario": spec = (base file, [(from, to), ...], command) with command "check" or "run"
# kind "urdf" / "toml": spec = (from, to): a model mutation, checked with `model check`
# kind "special": spec = name of a setup function below
# A misleading-message case counts as refused only if its stderr holds every word of WORDS.
WORDS = {
    "W1": ["kind` = 3"],
    "W2": ["rate_hz` = 1000.5"],
    "W3": ["delta_shaker.urdf"],
    "W4": ["--relative-sd"],
    "W5": ["area.step"],
}
CASES = [
    ("C1", "crash", "design --link-mm step 1e-300", "argv", ["design", "--link-mm", "150:250:1e-300"]),
    ("C2", "crash", "design atlas --l-range step 1e-300", "argv", ["design", "atlas", "--l-range", "1:100:1e-300", "--no-plot", "--out", "{tmp}/atlas"]),
    ("C3", "crash", "URDF nested 100 000 deep", "special", "nested_urdf"),
    ("M1", "memory", "model path /dev/zero", "argv", ["model", "check", "/dev/zero"]),
    ("M2", "memory", "duration_s = 1e12 (run)", "scenario", ("sine_edges_x.toml", [("duration_s = 10.0", "duration_s = 1e12")], "run")),
    ("M3", "memory", "sensors.rate_hz = 1e9 (run)", "scenario", ("sine_edges_x.toml", [("rate_hz = 1024.0", "rate_hz = 1e9")], "run")),
    ("M4", "memory", "design --link-mm 150:250:1e-6", "argv", ["design", "--link-mm", "150:250:1e-6"]),
    ("M5", "memory", "design --half-side-mm 1e9", "argv", ["design", "--half-side-mm", "1e9"]),
    ("M6", "memory", "design atlas --grid 1e-4", "argv", ["design", "atlas", "--grid", "1e-4", "--no-plot", "--out", "{tmp}/atlas"]),
    ("M7", "memory", "foot sensitivity --sets 1e12", "argv", ["foot", "sensitivity", "--sets", "1000000000000"]),
    ("M8", "memory", "simulate ema --record-s 1e12", "argv", ["simulate", "ema", "--record-s", "1e12"]),
    ("M9", "memory", "feet.count = 1e8 (model check)", "toml", ("count = 7 ", "count = 100000000 ")),
    ("M10", "memory", "50 MB scenario, 10 M-element array", "special", "huge_scenario"),
    ("H1", "hang", "compensation.iterations = 1e9", "scenario", ("crosstalk_x_1.toml", [("iterations = 2", "iterations = 1000000000")], "check")),
    ("H2", "hang", "design_sets sets = 1e15", "scenario", ("design_forces.toml", [("sets = 25", "sets = 1000000000000000")], "check")),
    ("H3", "hang", "design --base-mm 250:500:1e-4", "argv", ["design", "--base-mm", "250:500:1e-4"]),
    ("H4", "hang", "design --grid-mm 1e-4", "argv", ["design", "--grid-mm", "1e-4"]),
    ("H5", "hang", "foot fit --generations 1e9", "special", "fit_generations"),
    ("H6", "hang", "model path is a FIFO (check)", "special", "fifo"),
    ("E1", "exit 1", "run --out is an existing file", "special", "out_file"),
    ("E2", "exit 1", "run --out under /proc", "special", "out_proc"),
    ("E3", "exit 1", "run --out name too long", "special", "out_long"),
    ("E4", "exit 1", "missing foot parameter file", "scenario", ("pseudo_random_3axis_loaded.toml", [('params = "../models/foot_ankle.toml"', 'params = "../models/no_such_feet.toml"')], "check")),
    ("E5", "exit 1", "sensor rate 3 Hz (solver step)", "scenario", ("sine_edges_x.toml", [("rate_hz = 1024.0", "rate_hz = 3.0")], "check")),
    ("E6", "exit 1", "base made a child of the platform", "special", "base_child"),
    ("E7", "exit 1", "one slider for all three chains", "special", "same_slider"),
    ("E8", "exit 1", "design atlas --out an existing file", "special", "atlas_out_file"),
    ("W1", "misleading", "excitation.kind = 3", "scenario", ("sine_edges_x.toml", [('kind = "sine"', "kind = 3")], "check")),
    ("W2", "misleading", "rate_hz = 1000.5", "scenario", ("sine_edges_x.toml", [("rate_hz = 1024.0", "rate_hz = 1000.5")], "check")),
    ("W3", "misleading", "an HTML file as URDF", "special", "html_urdf"),
    ("W4", "misleading", "foot sensitivity --relative-sd 1e300", "argv", ["foot", "sensitivity", "--relative-sd", "1e300"]),
    ("W5", "misleading", "design --grid-mm -1", "argv", ["design", "--grid-mm", "-1"]),
    ("S1", "silent", "stroke breach in a later stage (check)", "scenario", ("sine_edges_x.toml", [("freq_hz = [5.0, 10.0, 15.0, 20.0]", "freq_hz = [20.0, 1.0]"), ("rms_mps2 = 1.0", "rms_mps2 = 3.0")], "check")),
    ("S2", "silent", "rail override on the rigid machine", "scenario", ("sine_edges_x.toml", [("[sensors]", "[machine.overrides]\nrail_stiffness_factor = 2.0\n\n[sensors]")], "check")),
    ("S3", "silent", "band_hz with three elements", "scenario", ("drive_frf.toml", [("band_hz = [0.5, 50.0]", "band_hz = [0.5, 50.0, 70.0]")], "check")),
    ("S4", "silent", "[compensation] on a sine test", "scenario", ("sine_edges_x.toml", [("[sensors]", "[compensation]\nmode = \"per_axis\"\niterations = 2\n\n[sensors]")], "check")),
    ("S5", "silent", "sine duration 1.5 s (rounded up)", "scenario", ("sine_edges_x.toml", [("duration_s = 10.0", "duration_s = 1.5")], "check")),
    ("S6", "silent", "white noise 2 s (lengthened)", "scenario", ("drive_frf.toml", [("duration_s = 120.0", "duration_s = 2.0")], "check")),
    ("S7", "silent", "payload 1e30 kg", "scenario", ("design_forces.toml", [("mass_kg = 200.0", "mass_kg = 1e30")], "check")),
    ("S8", "silent", "payload CoM height 1e6 m", "scenario", ("design_forces.toml", [("com_height_m = 0.0", "com_height_m = 1e6")], "check")),
    ("S9", "silent", "RMS 1e-300", "scenario", ("crosstalk_x_1.toml", [("rms_mps2 = 1.0", "rms_mps2 = 1e-300")], "check")),
    ("S10", "silent", "analysis band outside the excitation band", "scenario", ("drive_frf.toml", [("band_hz = [1.0, 50.0]", "band_hz = [1.0, 200.0]")], "check")),
    ("S11", "silent", "simulate sine --freq-hz 20000", "argv", ["simulate", "sine", "--freq-hz", "20000"]),
    ("S12", "silent", "link mass 1e300 (model check)", "urdf", ('<mass value="4.2"/>', '<mass value="1e300"/>')),
    ("S13", "silent", "zero inertia tensor (model check)", "urdf", ('<inertia ixx="0.01008" ixy="0" ixz="0" iyy="0.007875" iyz="0" izz="0.007875"/>', '<inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>')),
    ("S14", "silent", "origin at 1e308 (model check)", "urdf", ('<origin xyz="0.51 0.0 0.03" rpy="0 0 0"/>', '<origin xyz="1e308 0.0 0.03" rpy="0 0 0"/>')),
    ("S15", "silent", "NaN effort (model check)", "urdf", ('effort="14058.6271"', 'effort="NaN"')),
    ("S16", "silent", "NaN visual geometry (model check)", "urdf", ('<geometry><box size="0.11 0.11 0.75"/></geometry>', '<geometry><box size="NaN 0.11 0.75"/></geometry>')),
    ("S17", "silent", "stroke 1e9 m (model check)", "toml", ("stroke_m = 0.200", "stroke_m = 1e9")),
    ("S18", "silent", "rail stiffness 1e300 (model check)", "toml", ("vertex_stiffness_n_per_m = 5.5e6", "vertex_stiffness_n_per_m = 1e300")),
    ("S19", "silent", "damping ratio 1e12 (model check)", "toml", ("damping_ratio = 0.02", "damping_ratio = 1e12")),
    ("S20", "silent", "design --half-side-mm nan", "argv", ["design", "--half-side-mm", "nan"]),
    ("S21", "silent", "design --cmin nan", "argv", ["design", "--cmin", "nan"]),
    ("S22", "silent", "design --cmax 2", "argv", ["design", "--cmax", "2"]),
    ("S23", "silent", "design atlas --n-far 0 --n-near 0", "argv", ["design", "atlas", "--n-far", "0", "--n-near", "0", "--no-plot", "--out", "{tmp}/atlas"]),
    ("S24", "silent", "foot fit with a modulus of 1e308", "special", "fit_huge_modulus"),
]


def copy_repo_files(repo, tmp):
    for d in ("models", "scenarios"):
        shutil.copytree(os.path.join(repo, d), os.path.join(tmp, d))


def mutate(path, edits):
    text = open(path).read()
    for a, b in edits:
        if a not in text:
            return False
        text = text.replace(a, b, 1)
    open(path, "w").write(text)
    return True


def model_copy(tmp, urdf_edit=None, toml_edit=None):
    m = os.path.join(tmp, "models")
    if urdf_edit and not mutate(os.path.join(m, "delta_shaker.urdf"), [urdf_edit]):
        return None
    if toml_edit and not mutate(os.path.join(m, "delta_shaker.toml"), [toml_edit]):
        return None
    return os.path.join(m, "delta_shaker.toml")


def special(name, tmp):
    """argv for a special case, or None when not applicable."""
    m = os.path.join(tmp, "models")
    sc = os.path.join(tmp, "scenarios", "sine_edges_x.toml")
    if name == "nested_urdf":
        u = os.path.join(m, "delta_shaker.urdf")
        text = open(u).read()
        deep = "<a>" * 100000 + "</a>" * 100000
        text = text.replace("</robot>", deep + "</robot>", 1)
        open(u, "w").write(text)
        return ["model", "check", os.path.join(m, "delta_shaker.toml")]
    if name == "huge_scenario":
        text = open(sc).read()
        arr = ", ".join(["5.0"] * 10_000_000)
        text = text.replace("freq_hz = [5.0, 10.0, 15.0, 20.0]", f"freq_hz = [{arr}]", 1)
        open(sc, "w").write(text)
        return ["check", sc]
    if name == "fit_generations":
        csv = os.path.join(tmp, "curves.csv")
        open(csv, "w").write("function,freq_hz,re,im\nT1,20,1,0\nT1,30,1,0\n")
        return ["foot", "fit", csv, "--generations", "1000000000"]
    if name == "fit_huge_modulus":
        csv = os.path.join(tmp, "curves.csv")
        open(csv, "w").write("function,freq_hz,modulus,phase_rad\nT1,20,1e308,0.0\nT1,30,1.0,0.0\n")
        return ["foot", "fit", csv, "--generations", "2"]
    if name == "fifo":
        fifo = os.path.join(tmp, "model.fifo")
        os.mkfifo(fifo)
        mutate(sc, [('model = "../models/delta_shaker.toml"', f'model = "{fifo}"')])
        return ["check", sc]
    if name == "out_file":
        f = os.path.join(tmp, "taken")
        open(f, "w").write("x")
        return ["run", sc, "--out", f, "--duration-scale", "0.01"]
    if name == "out_proc":
        return ["run", sc, "--out", "/proc/deltatwin_out", "--duration-scale", "0.01"]
    if name == "out_long":
        return ["run", sc, "--out", os.path.join(tmp, "x" * 300), "--duration-scale", "0.01"]
    if name == "atlas_out_file":
        f = os.path.join(tmp, "taken")
        open(f, "w").write("x")
        return ["design", "atlas", "--l-range", "1:2:0.5", "--d-range", "1:2:0.5", "--out", f]
    if name == "html_urdf":
        open(os.path.join(m, "delta_shaker.urdf"), "w").write("<!DOCTYPE html><html><body>Not found</body></html>\n")
        return ["model", "check", os.path.join(m, "delta_shaker.toml")]
    if name == "base_child":
        # A joint that makes the base a child of the platform: a base with a parent.
        u = os.path.join(m, "delta_shaker.urdf")
        text = open(u).read()
        extra = ('  <joint name="base_on_platform" type="fixed">\n    <parent link="platform"/>\n'
                 '    <child link="base"/>\n  </joint>\n</robot>')
        open(u, "w").write(text.replace("</robot>", extra, 1))
        return ["model", "check", os.path.join(m, "delta_shaker.toml")]
    if name == "same_slider":
        t = os.path.join(m, "delta_shaker.toml")
        text = open(t).read()
        mm = re.search(r'sliders\s*=\s*\["([^"]+)",\s*"([^"]+)",\s*"([^"]+)"\]', text)
        if not mm:
            return None
        s1 = mm.group(1)
        open(t, "w").write(text.replace(mm.group(0), f'sliders = ["{s1}", "{s1}", "{s1}"]', 1))
        return ["model", "check", t]
    raise ValueError(name)


def argv_of(case, tmp):
    cid, cls, desc, kind, spec = case
    if kind == "argv":
        return [a.replace("{tmp}", tmp) for a in spec]
    if kind == "scenario":
        base, edits, cmd = spec
        p = os.path.join(tmp, "scenarios", base)
        if not mutate(p, edits):
            return None
        return [cmd, p] + (["--out", os.path.join(tmp, "out")] if cmd == "run" else [])
    if kind in ("urdf", "toml"):
        p = model_copy(tmp, spec if kind == "urdf" else None, spec if kind == "toml" else None)
        return None if p is None else ["model", "check", p]
    return special(spec, tmp)


def cap():
    resource.setrlimit(resource.RLIMIT_AS, (CAP_BYTES, CAP_BYTES))


def run_case(binary, repo, case, timeout):
    with tempfile.TemporaryDirectory() as tmp:
        copy_repo_files(repo, tmp)
        argv = argv_of(case, tmp)
        if argv is None:
            return {"outcome": "n/a", "stderr": ""}
        try:
            p = subprocess.run([binary] + argv, cwd=repo, capture_output=True, timeout=timeout,
                               preexec_fn=cap, stdin=subprocess.DEVNULL)
        except subprocess.TimeoutExpired:
            return {"outcome": "timeout", "stderr": "", "argv": argv}
        err = p.stderr.decode("utf-8", "replace")
        out = p.stdout.decode("utf-8", "replace")
        rc = p.returncode
        if rc == 2 and err.strip() and "panicked" not in err:
            missing = [w for w in WORDS.get(case[0], []) if w not in err]
            o = "misled" if missing else "refused"
        elif rc == 0 and "warning" in (err + out).lower():
            o = "warned"
        elif rc == 0:
            o = "exit 0"
        elif rc == 1:
            o = "exit 1"
        else:
            o = f"crash {rc}"
        first = next((l for l in err.splitlines() if l.strip()), "")
        return {"outcome": o, "stderr": first[:160], "argv": argv}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--repo", required=True)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--json")
    ap.add_argument("--only", help="comma-separated case ids")
    a = ap.parse_args()
    only = set(a.only.split(",")) if a.only else None
    results = {}
    for case in CASES:
        if only and case[0] not in only:
            continue
        r = run_case(os.path.abspath(a.bin), os.path.abspath(a.repo), case, a.timeout)
        results[case[0]] = {"class": case[1], "case": case[2], **r}
        print(f"{case[0]:4} {case[1]:10} {r['outcome']:9} {case[2]} | {r['stderr']}", flush=True)
    clear = sum(r["outcome"] in ("refused", "warned") for r in results.values())
    na = sum(r["outcome"] == "n/a" for r in results.values())
    print(f"refused clearly {clear}, other {len(results) - clear - na}, not applicable {na}")
    if a.json:
        json.dump(results, open(a.json, "w"), indent=1, ensure_ascii=False)


if __name__ == "__main__":
    sys.exit(main())
