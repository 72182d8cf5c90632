#!/usr/bin/env python3
"""The FMI 3.0 VesEndoscope (`ves fmu build --fmi 3`) in fmpy (run by tests/python/run.sh).

Environment: VES_FMU (the FMI 2.0 VesEndoscope.fmu), VES_FMU3 (the FMI 3.0 one of the same
binary), VES_EXACT_FMU / VES_EXACT_FMU3 (the scenario-exact motion_insertion FMU, FMI 2.0 and
3.0).

1. fmpy.validation.validate_fmu (the FMI 3.0 XSD and fmpy's semantic checks) and
   fmu-manipulation-toolbox's `fmutool -check` on both FMI 3.0 FMUs; the instantiationToken
   is the FMI 2.0 GUID;
2. co-simulation of the default experiment and model exchange with CVode of the motion
   example: FMI 3.0 equals FMI 2.0 sample by sample, bit for bit (one binary, one table);
   the arrays (tip_position) read as FMI 3.0 array variables;
3. FMU state through the FMI 3.0 API: get, serialize, continue, deserialize, set, continue
   again: the two continuations are equal bit for bit;
4. the scenario-exact FMI 3.0 FMU has exactly its scenario's 23 states.

Exits non-zero if a check failed.
"""
import os
import shutil
import subprocess
import sys

import numpy as np
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi3 import FMU3Model, FMU3Slave
from fmpy.validation import validate_fmu

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checks import check, finish  # noqa: E402

FMU2 = os.environ["VES_FMU"]
FMU3 = os.environ["VES_FMU3"]
EXACT2 = os.environ["VES_EXACT_FMU"]
EXACT3 = os.environ["VES_EXACT_FMU3"]

# ---- 1. validation ----
for f in [FMU3, EXACT3]:
    problems = validate_fmu(f)
    check(problems == [], f"validate_fmu({os.path.basename(f)}): {problems}")
# fmu-manipulation-toolbox's checker (FMI 3.0 XSD and its semantic checks).
fmutool = os.path.join(os.path.dirname(sys.executable), "fmutool")
for f in [FMU3, EXACT3]:
    p = subprocess.run([fmutool, "-input", f, "-check"], capture_output=True, text=True)
    out = p.stdout + p.stderr
    check(p.returncode == 0 and "compliant with FMI-3.0" in out
          and "No semantic error" in out and "WARNING" not in out and "ERROR" not in out,
          f"fmutool -check {os.path.basename(f)}: compliant with FMI-3.0, no errors or warnings")
md2 = read_model_description(FMU2)
md3 = read_model_description(FMU3)
check(md3.fmiVersion == "3.0", f"fmiVersion {md3.fmiVersion}")
check(md3.instantiationToken == md2.guid,
      f"instantiationToken {md3.instantiationToken} == FMI 2.0 guid {md2.guid}")
tip = next(v for v in md3.modelVariables if v.name == "tip_position")
check([d.start for d in tip.dimensions] == [3], f"tip_position is an array of 3: {tip.dimensions}")
import zipfile  # noqa: E402
with zipfile.ZipFile(FMU3) as z:
    doc = z.read("documentation/index.html").decode()
check(f'<code>tip_position</code></td><td class="num">{tip.valueReference}</td>' in doc,
      f"documentation/index.html lists the FMI 3.0 variables (tip_position, vr {tip.valueReference})")

# ---- 2. the same runs through both APIs ----
cs2 = simulate_fmu(FMU2, fmi_type="CoSimulation", stop_time=3.0, output_interval=0.1,
                   output=["handle_force", "insertion_depth_actual", "tip_position[1]",
                           "tip_position[2]", "tip_position[3]", "contact_count"])
cs3 = simulate_fmu(FMU3, fmi_type="CoSimulation", stop_time=3.0, output_interval=0.1,
                   output=["handle_force", "insertion_depth_actual", "tip_position",
                           "contact_count"])
same = (len(cs2) == len(cs3)
        and np.array_equal(cs2["handle_force"], cs3["handle_force"])
        and np.array_equal(cs2["insertion_depth_actual"], cs3["insertion_depth_actual"])
        and all(np.array_equal(cs2[f"tip_position[{k + 1}]"], cs3["tip_position"][:, k])
                for k in range(3))
        and np.array_equal(cs2["contact_count"], cs3["contact_count"]))
check(same, f"CS, default experiment to 3 s: FMI 3.0 == FMI 2.0 bit for bit ({len(cs3)} samples, "
            f"final depth {cs3['insertion_depth_actual'][-1]:.6f} m)")

me_args = dict(fmi_type="ModelExchange", solver="CVode", stop_time=6.0, output_interval=0.1,
               start_values={"scenario": "motion_insertion.toml", "use_scenario_program": True},
               output=["handle_force", "contact_count"])
me2 = simulate_fmu(FMU2, **me_args)
me3 = simulate_fmu(FMU3, **me_args)
check(len(me2) == len(me3) and np.array_equal(me2["handle_force"], me3["handle_force"])
      and np.array_equal(me2["contact_count"], me3["contact_count"]),
      f"ME with CVode, motion_insertion to 6 s: FMI 3.0 == FMI 2.0 bit for bit "
      f"(peak handle force {np.max(me3['handle_force']):.4f} N)")
check(np.max(me3["handle_force"]) > 0.1, "the scope meets the wall in the ME run")

# ---- 3. FMU state through the FMI 3.0 API ----
unzipdir = extract(FMU3)
try:
    vr = {v.name: v.valueReference for v in md3.modelVariables}
    s = FMU3Slave(guid=md3.instantiationToken, unzipDirectory=unzipdir,
                  modelIdentifier=md3.coSimulation.modelIdentifier, instanceName="state")
    s.instantiate()
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()
    t, h = 0.0, 0.1
    for _ in range(10):
        s.doStep(t, h)
        t += h
    blob = s.serializeFMUState(s.getFMUState())

    def run(t0):
        out, tt = [], t0
        for _ in range(10):
            _, terminate, _, last = s.doStep(tt, h)
            tt += h
            out.extend(s.getFloat64([vr["handle_force"], vr["tip_position"]], nValues=4))
        return out

    first = run(t)
    s.setFMUState(s.deserializeFMUState(blob))
    second = run(t)
    check(len(blob) > 100 and first == second,
          f"FMI 3.0 FMU state: serialized ({len(blob)} bytes), restored, the continuation "
          f"repeats bit for bit")
    s.terminate()
    s.freeInstance()
finally:
    shutil.rmtree(unzipdir, ignore_errors=True)

# ---- 4. scenario-exact FMI 3.0 ----
mdx = read_model_description(EXACT3)
unzipdir = extract(EXACT3)
try:
    m = FMU3Model(guid=mdx.instantiationToken, unzipDirectory=unzipdir,
                  modelIdentifier=mdx.modelExchange.modelIdentifier, instanceName="exact")
    m.instantiate()
    m.enterInitializationMode(startTime=0.0)
    m.exitInitializationMode()
    n = m.getNumberOfContinuousStates()
    check(n == 23, f"scenario-exact FMI 3.0 FMU: {n} continuous states (6 nodes x 3 + 5 rolls)")
    m.terminate()
    m.freeInstance()
finally:
    shutil.rmtree(unzipdir, ignore_errors=True)
ex2 = simulate_fmu(EXACT2, fmi_type="ModelExchange", solver="CVode", stop_time=4.0,
                   output_interval=0.1, output=["handle_force"])
ex3 = simulate_fmu(EXACT3, fmi_type="ModelExchange", solver="CVode", stop_time=4.0,
                   output_interval=0.1, output=["handle_force"])
check(np.array_equal(ex2["handle_force"], ex3["handle_force"]),
      "scenario-exact ME with CVode to 4 s: FMI 3.0 == FMI 2.0 bit for bit")

finish("FMI 3.0")
