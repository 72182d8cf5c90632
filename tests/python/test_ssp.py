#!/usr/bin/env python3
"""fmpy checks of VesRigSystem.ssp (run by tests/python/run.sh).

Environment: VES_SSP (the .ssp), VES_BIN (the `ves` binary), optional VES_SSP_STOP (stop time
of the comparison run, default 6 s).

1. the archive: sorted entries, the three FMUs, SystemStructure.ssd valid against fmpy's SSP 1.0
   schema (fmpy.ssp.ssd.read_ssd validates), every input connector connected;
2. `python -m fmpy.ssp.simulate VesRigSystem.ssp --stop-time 0.1` exits 0;
3. fmpy.ssp.simulation.simulate_ssp at h = 1 ms (with the SSD's own parameter bindings passed
   as parameter_set) against `ves bridge --virtual-lockstep --mode model` (the bridge's host
   controller + virtual rig + the same VesEndoscope.fmu through the Rust importer, Jacobi
   timing): rig scope depth, measured thrust, endoscope depth.

Prints the measured figures; exits non-zero if a check failed.
"""
import os
import subprocess
import sys
import tempfile
import time
import zipfile

import numpy as np
from fmpy.ssp.ssd import read_ssd, Parameter, ParameterSet
from fmpy.ssp.simulation import simulate_ssp

SSP = os.environ["VES_SSP"]
VES = os.environ["VES_BIN"]
STOP = float(os.environ.get("VES_SSP_STOP", "6"))
H = 1e-3

failures = []


def check(cond, what):
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        failures.append(what)


def timed(f, *a, **k):
    t = time.perf_counter()
    r = f(*a, **k)
    return r, time.perf_counter() - t


# ---- the archive ----
with zipfile.ZipFile(SSP) as z:
    names = z.namelist()
check(names == sorted(names), "zip entries sorted")
for fmu in ["VesEndoscope", "VesRig", "VesController"]:
    check(f"resources/{fmu}.fmu" in names, f"resources/{fmu}.fmu present")
try:
    ssd, t_read = timed(read_ssd, SSP)  # validates against SystemStructureDescription.xsd
except Exception as e:  # fmpy raises on a schema violation
    check(False, f"SystemStructure.ssd validates against fmpy's SSP 1.0 schema: {e}")
    sys.exit(1)
check(True, f"SystemStructure.ssd validates against fmpy's SSP 1.0 schema ({t_read:.2f} s)")
system = ssd.system
comps = {c.name: c for c in system.elements}
check(sorted(comps) == ["Controller", "Endoscope", "Rig"], f"components {sorted(comps)}")
ends = {(c.endElement, c.endConnector) for c in system.connections}
unconnected = [f"{c.name}.{k.name}" for c in comps.values() for k in c.connectors
               if k.kind == "input" and (c.name, k.name) not in ends]
check(not unconnected, f"every input connector is connected ({len(system.connections)} connections)"
      + (f": unconnected {unconnected}" if unconnected else ""))
loop = {("Controller", "thrust_force", "Endoscope", "thrust_force"),
        ("Endoscope", "insertion_depth_actual", "Controller", "model_depth"),
        ("Controller", "motor_voltage[1]", "Rig", "motor_voltage[1]"),
        ("Rig", "force_raw[1]", "Controller", "force_raw[1]")}
have = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in system.connections}
check(loop <= have, "model-mode loop connections present")

# The SSD's inline parameter bindings, as an fmpy parameter set (fmpy's simulate_ssp applies a
# parameter_set; its command line applies none, and it cannot set String parameters).
pset = ParameterSet(name="bindings")
for c in comps.values():
    for b in c.parameterBindings:
        for ps in b.parameterValues:
            for p in ps.parameters:
                if p.type in ("Real", "Integer"):
                    pset.parameters.append(Parameter(name=f"{c.name}.{p.name}", type=p.type,
                                                     value=p.value))
print("  parameter bindings:", ", ".join(f"{p.name} = {p.value}" for p in pset.parameters))
check(any(p.name == "Controller.mode" and p.value == "4" for p in pset.parameters),
      "binding Controller.mode = 4 (model mode)")

# ---- the command line ----
p, t_cli = timed(subprocess.run,
                 [sys.executable, "-m", "fmpy.ssp.simulate", SSP, "--stop-time", "0.1"],
                 capture_output=True, text=True)
check(p.returncode == 0, f"python -m fmpy.ssp.simulate {os.path.basename(SSP)} --stop-time 0.1 "
                         f"exits 0 ({t_cli:.2f} s)")
if p.returncode != 0:
    print(p.stdout[-2000:], p.stderr[-4000:])

# ---- fmpy vs the bridge in lockstep ----
res, t_fmpy = timed(simulate_ssp, SSP, stop_time=STOP, step_size=H, parameter_set=pset)
print(f"  fmpy simulate_ssp 0..{STOP} s at h = {H} s: {len(res)} steps in {t_fmpy:.1f} s")

with tempfile.TemporaryDirectory() as d:
    endo = os.path.join(d, "VesEndoscope.fmu")
    with zipfile.ZipFile(SSP) as z, open(endo, "wb") as f:
        f.write(z.read("resources/VesEndoscope.fmu"))
    csv = os.path.join(d, "lockstep.csv")
    q, t_lock = timed(subprocess.run,
                      [VES, "bridge", "--virtual-lockstep", "--mode", "model", "--fmu", endo,
                       "--duration", str(STOP), "--record", csv],
                      capture_output=True, text=True)
    print("  " + q.stdout.strip().replace("\n", "\n  "))
    check(q.returncode == 0, f"ves bridge --virtual-lockstep --mode model --duration {STOP} "
                             f"({t_lock:.1f} s)")
    if q.returncode != 0:
        print(q.stderr[-4000:])
        sys.exit(1)
    lock = np.genfromtxt(csv, delimiter=",", names=True)

# fmpy labels the outputs of the step [t, t + h] with t; the lockstep CSV with t + h.
t_f = res["time"] + H
check(len(lock) == len(res) and np.max(np.abs(lock["t_s"] - t_f)) < 1e-9,
      f"same communication grid ({len(lock)} rows)")

# The run does what the system is for: the hand pushes the scope 12 cm in, the rig follows the
# force-driven endoscope, no fault.
check(bool(np.all(res["Controller.fault"] == 0)), "fmpy: no controller fault")
check(bool(res["Controller.enabled"][-1]), "fmpy: motors enabled at the end")
adv_rig = float(res["Rig.scope_depth"][-1])
adv_endo = float(res["Endoscope.insertion_depth_actual"][-1] - lock["endo_depth_m"][0])
print(f"  fmpy at {STOP} s: rig scope depth {adv_rig * 100:.2f} cm, endoscope advanced "
      f"{adv_endo * 100:.2f} cm, thrust {res['Controller.thrust_force'][-1]:.3f} N")
check(adv_rig > 0.05, "fmpy: the rig's scope went in more than 5 cm")

# The two runs are the same computation: the virtual rig and VesRig share the plant's stepping
# (`ves_device_bridge::plant::Plant`: 0.25 ms internal steps on a fixed grid, the hand script
# evaluated at every one, one sensor sample of the averaged load per 1 ms frame), the rig's
# motor drivers follow the controller's `enabled` (open circuit while disabled) in both, every
# connection is one step late in both, and the FMUs snap fmpy's accumulated communication
# points to their grids. So they agree to rounding over the whole run, sensor noise included.
# Any ordering, start-up or timing difference shows up at once: the hand moves the scope at
# 4 cm/s, so one step of delay is 40 um, and the loop is quantised (5 um encoder counts).
COMPARE = [
    # (fmpy column, lockstep column, unit, scale for printing, tolerance)
    ("Rig.scope_depth", "scope_depth_m", "m", 1.0, 1e-9),
    ("Controller.thrust_force", "thrust_n", "N", 1.0, 1e-9),
    ("Endoscope.insertion_depth_actual", "endo_depth_m", "m", 1.0, 1e-9),
    # The volts reach both rigs as the command frame's f32; the two records differ by that
    # rounding (one ulp of f32 at 2 V is 2.4e-7 V).
    ("Controller.motor_voltage[1]", "volts_linear", "V", 1.0, 5e-7),
]
for col, lcol, unit, scale, TOL in COMPARE:
    a, b = np.asarray(res[col], dtype=float), lock[lcol]
    diff = np.abs(a - b)
    i = int(np.argmax(diff))
    mx = float(diff[i])
    span = float(np.max(b) - np.min(b))
    check(mx <= TOL,
          f"{col} fmpy vs lockstep 0..{STOP} s: max |diff| {mx * scale:.3g} {unit} at t = "
          f"{t_f[i]:.3f} s (range {span * scale:.4g} {unit}; tol {TOL:g})")

print()
print(f"timings: read_ssd {t_read:.2f} s, fmpy CLI {t_cli:.2f} s, simulate_ssp {t_fmpy:.1f} s, "
      f"lockstep {t_lock:.1f} s")
if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all SSP checks passed")
