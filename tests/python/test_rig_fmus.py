#!/usr/bin/env python3
"""fmpy checks of VesRig.fmu and VesController.fmu (run by tests/python/run.sh).

Environment: VES_BIN (the `ves` binary; this script runs `ves fmu build --model rig|controller
--out ...` into a temporary directory unless VES_RIG_FMU / VES_CONTROLLER_FMU name built FMUs).
Prints the measured figures; exits non-zero if a check failed.
"""
import os
import subprocess
import sys
import tempfile
import zipfile

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

failures = []


def check(cond, what):
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        failures.append(what)


tmp = tempfile.TemporaryDirectory()


def fmu_path(env, model, ident):
    if os.environ.get(env):
        return os.environ[env]
    out = os.path.join(tmp.name, ident + ".fmu")
    subprocess.run([os.environ["VES_BIN"], "fmu", "build", "--model", model, "--out", out],
                   check=True, stdout=subprocess.DEVNULL)
    return out


RIG = fmu_path("VES_RIG_FMU", "rig", "VesRig")
CTL = fmu_path("VES_CONTROLLER_FMU", "controller", "VesController")

for fmu, ident in [(RIG, "VesRig"), (CTL, "VesController")]:
    problems = validate_fmu(fmu)
    for p in problems:
        print("  problem:", p)
    check(problems == [], f"{ident}: fmpy.validation.validate_fmu reports no problems")
    with zipfile.ZipFile(fmu) as z:
        names = z.namelist()
    check(names == sorted(names), f"{ident}: zip entries sorted")
    check(f"binaries/linux64/{ident}.so" in names and "documentation/index.html" in names,
          f"{ident}: binary and documentation present")
    md = read_model_description(fmu)
    check(md.coSimulation is not None and md.modelExchange is None,
          f"{ident}: co-simulation only")

# ---- VesRig standalone: default experiment, scripted hand (hand.toml), motors at 0 V ----
md = read_model_description(RIG)
de = md.defaultExperiment
step = float(de.stepSize)
res = simulate_fmu(RIG, output_interval=step, output=["scope_depth", "scope_roll", "encoder_counts[1]", "force_raw[1]",
                                "hand_applied_force", "slipping_rollers"])
t = res["time"]
check(abs(t[-1] - float(de.stopTime)) < 1e-9 and len(t) == round(float(de.stopTime) / float(de.stepSize)) + 1,
      f"VesRig default experiment: {len(t)} samples to {t[-1]} s")
d_end = res["scope_depth"][-1]
check(abs(d_end - 0.12) < 1e-3, f"VesRig: scripted hand pushes the scope to 12 cm (got {d_end * 1e3:.2f} mm)")
res_m = 2 * np.pi * 0.008 / 10000
check(res["encoder_counts[1]"][-1] == int(np.floor(d_end / res_m)),
      f"VesRig: encoder_counts[1] = floor(depth / {res_m:.4g} m) = {res['encoder_counts[1]'][-1]}")
check(np.all(np.isfinite(res["hand_applied_force"])) and np.max(res["slipping_rollers"]) <= 4,
      f"VesRig: finite hand force (peak {np.max(np.abs(res['hand_applied_force'])):.3f} N)")

# Force-driven hand: a constant push against the shorted motors moves the scope in.
res = simulate_fmu(RIG, stop_time=1.0, start_values={"hand_mode": 2, "hand_force[1]": 2.0},
                   output=["scope_depth", "scope_velocity", "force_raw[1]"])
check(res["scope_depth"][-1] > 0.0 and res["scope_velocity"][-1] > 0.0,
      f"VesRig hand_mode = 2: 2 N push moves the scope ({res['scope_depth'][-1] * 1e3:.2f} mm in 1 s)")

# ---- VesController standalone: default (model mode), inputs at their start values ----
res = simulate_fmu(CTL, output_interval=step, output=["motor_voltage[1]", "motor_voltage[2]", "fault", "enabled",
                                "thrust_force", "insertion_depth"])
check(len(res) == 6001 and abs(res["time"][-1] - 6.0) < 1e-9,
      f"VesController default experiment: {len(res)} samples")
check(bool(res["enabled"][-1]) and not bool(res["enabled"][0]),
      "VesController: motors enable after start-up (zero + tare)")
check(np.all(res["fault"] == 0), "VesController: no fault with a steady measurement")
check(np.all(np.isfinite(res["motor_voltage[1]"])) and np.max(np.abs(res["motor_voltage[1]"])) < 1e-9,
      "VesController: zero volts with the scope at the model pose")

# The other modes run standalone too (steady measurement: no fault, motors enabled).
for m, name in [(1, "free"), (2, "elastic"), (3, "impedance")]:
    res = simulate_fmu(CTL, stop_time=0.5, start_values={"mode": m}, output=["fault", "enabled"])
    check(np.all(res["fault"] == 0) and bool(res["enabled"][-1]),
          f"VesController {name} mode standalone: no fault, enabled")

tmp.cleanup()
if failures:
    print(f"{len(failures)} check(s) failed:", *failures, sep="\n  ")
    sys.exit(1)
print("all rig FMU checks passed")
