#!/usr/bin/env python3
"""fmpy checks of VesEndoscope.fmu (run by tests/python/run.sh).

Environment: VES_FMU (the .fmu), VES_BIN (the `ves` binary), optional VES_README.
Prints the measured figures; exits non-zero on the first failed check.
"""
import os
import re
import subprocess
import sys
import tempfile
import time
import zipfile

import numpy as np
import fmpy
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

FMU = os.environ["VES_FMU"]
VES = os.environ["VES_BIN"]
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
README = os.environ.get("VES_README", os.path.join(ROOT, "README.md"))

failures = []


def check(cond, what):
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        failures.append(what)


def timed(f, *a, **k):
    t = time.perf_counter()
    r = f(*a, **k)
    return r, time.perf_counter() - t


# ---- validation ----
problems, dt = timed(validate_fmu, FMU)
for p in problems:
    print("  problem:", p)
check(problems == [], f"fmpy.validation.validate_fmu: no problems ({dt:.1f} s)")

with zipfile.ZipFile(FMU) as z:
    xml = z.read("modelDescription.xml")
    names = z.namelist()
check(names == sorted(names), "zip entries sorted")
check("binaries/linux64/VesEndoscope.so" in names, "binaries/linux64/VesEndoscope.so present")
try:
    from lxml import etree

    xsd_path = os.path.join(os.path.dirname(fmpy.__file__), "schema", "fmi2", "fmi2ModelDescription.xsd")
    schema = etree.XMLSchema(etree.parse(xsd_path))
    ok = schema.validate(etree.fromstring(xml))
    for e in schema.error_log:
        print("  xsd:", e)
    check(ok, "modelDescription.xml validates against fmpy's FMI 2.0 XSD (lxml)")
except ImportError:
    print("skip  lxml not installed: explicit XSD check skipped (validate_fmu did schema validation)")

md = read_model_description(FMU)
de = md.defaultExperiment
start, stop, step = float(de.startTime), float(de.stopTime), float(de.stepSize)
print(f"default experiment {start}..{stop} s, step {step} s, tolerance {de.tolerance}")

OUT = ["handle_force", "insertion_depth_actual", "tip_position[1]", "tip_position[2]",
       "tip_position[3]", "contact_count"]

# ---- default experiment: CS and ME ----
cs, t_cs = timed(simulate_fmu, FMU, fmi_type="CoSimulation", output=OUT, output_interval=step)
check(len(cs) == round((stop - start) / step) + 1 and abs(cs["time"][-1] - stop) < 1e-9,
      f"CoSimulation default experiment: {len(cs)} samples in {t_cs:.2f} s")
me, t_me = timed(simulate_fmu, FMU, fmi_type="ModelExchange", solver="CVode", output=OUT,
                 output_interval=step)
check(abs(me["time"][-1] - stop) < 1e-9, f"ModelExchange (CVode) default experiment in {t_me:.2f} s")


def rms_rel(a, b, name):
    x, y = np.interp(b["time"], a["time"], a[name]), b[name]
    peak = max(np.max(np.abs(x)), 1e-12)
    return float(np.sqrt(np.mean((x - y) ** 2)) / peak)


for name in ["handle_force", "insertion_depth_actual", "tip_position[1]", "tip_position[2]"]:
    r = rms_rel(cs, me, name)
    check(r < 0.05, f"default experiment ME vs CS {name}: RMS difference {100 * r:.3f}% of peak")

# ---- CS equals `ves run` of the same scenario ----
from ves_scenario import default_with_duration  # noqa: E402  (tests/python helper)

with tempfile.TemporaryDirectory() as d:
    scen = os.path.join(d, "scenario.toml")
    with open(scen, "w") as f:
        f.write(default_with_duration(subprocess.check_output([VES, "scenario", "show", "fig12"], text=True), stop))
    csv = os.path.join(d, "run.csv")
    _, t_run = timed(subprocess.run, [VES, "run", scen, "--out", csv, "--quiet"], check=True,
                     stdout=subprocess.DEVNULL)
    run = np.genfromtxt(csv, delimiter=",", names=True)
cols = {"handle_force": "handle_force", "insertion_depth": "insertion_depth_actual",
        "tip_x": "tip_position1", "tip_y": "tip_position2", "tip_z": "tip_position3"}
idx = [int(np.argmin(np.abs(cs["time"] - t))) for t in run["time"]]
matched = [i for i, t in zip(idx, run["time"]) if abs(cs["time"][i] - t) < 1e-9]
check(len(matched) == len(run["time"]) >= 10, f"`ves run` rows ({len(run)}) found among CS samples ({t_run:.2f} s)")
worst = 0.0
for c, v in cols.items():
    fmu_name = {"tip_position1": "tip_position[1]", "tip_position2": "tip_position[2]",
                "tip_position3": "tip_position[3]"}.get(v, v)
    a = np.array([cs[fmu_name][i] for i in matched])
    b = run[c]
    if c == "handle_force":
        # At the start time the FMU reports the force of the velocity problem at the
        # initial state; `ves run` writes 0 in its first row (no step taken yet).
        a, b = a[1:], b[1:]
    err = np.max(np.abs(a - b) / (np.abs(b) * 1e-8 + 1e-12 + 1e-9 * np.max(np.abs(b))))
    worst = max(worst, float(np.max(np.abs(a - b))))
    check(err <= 1.0, f"CS {fmu_name} equals `ves run` {c} (to the CSV's 10 digits)")
print(f"  largest |CS - ves run| {worst:.3g}")

# ---- motion-driven scenario (handle force meaningful): ME vs CS ----
sv = {"scenario": "motion_insertion.toml", "use_scenario_program": True}
mcs, t_mcs = timed(simulate_fmu, FMU, fmi_type="CoSimulation", start_values=dict(sv),
                   output=["handle_force", "contact_count"], output_interval=step)
mme, t_mme = timed(simulate_fmu, FMU, fmi_type="ModelExchange", solver="CVode",
                   start_values=dict(sv), output=["handle_force", "contact_count"],
                   output_interval=step)
peak = float(np.max(np.abs(mcs["handle_force"])))
r = rms_rel(mcs, mme, "handle_force")
check(np.max(mcs["contact_count"]) >= 1, "motion scenario reaches wall contact")
check(r < 0.05, f"motion scenario ME vs CS handle_force: RMS difference {100 * r:.3f}% of peak "
                f"{peak:.3f} N (CS {t_mcs:.2f} s, ME {t_mme:.2f} s)")

# ---- README snippet ----
example = os.path.join(os.path.dirname(os.path.abspath(__file__)), "readme_example.py")
with open(example) as f:
    snippet = f.read()
if os.path.exists(README):
    text = open(README).read()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    mine = [b for b in blocks if "ves-fmu-readme-example" in b]
    if mine:
        check(mine[0].strip() == snippet.strip(), "README.md fmpy snippet equals tests/python/readme_example.py")
    else:
        print("note  README.md has no fmpy snippet yet (marker ves-fmu-readme-example)")
p, t_ex = timed(subprocess.run, [sys.executable, example], env=dict(os.environ, VES_FMU=FMU),
                capture_output=True, text=True, cwd=ROOT)
print("  " + p.stdout.strip().replace("\n", "\n  "))
check(p.returncode == 0, f"README fmpy example runs ({t_ex:.2f} s)")
if p.returncode != 0:
    print(p.stderr)

print()
print(f"timings: validate {dt:.2f} s, CS {t_cs:.2f} s, ME {t_me:.2f} s, ves run {t_run:.2f} s, "
      f"motion CS {t_mcs:.2f} s, motion ME {t_mme:.2f} s")
if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all fmpy checks passed")
