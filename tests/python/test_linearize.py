#!/usr/bin/env python3
"""Linear models of the plant (run by tests/python/run.sh).

Environment: VES_BIN (the `ves` binary), VES_EXACT_FMU (the scenario-exact VesEndoscope of
fmu/endoscope/resources/motion_insertion.toml), VES_SCENARIO (that TOML file).

1. `ves linearize SCENARIO --at 9` writes the same model as .json, .npz and .mat (read back
   with json, numpy and scipy.io.loadmat: equal arrays and names).
2. The Python helper scripts/ves_linear.py, through the FMU's model-exchange directional
   derivatives, gives the sampled model of the model-exchange FMU: at t = 3 s it predicts the
   FMU's response to a 1 % insertion step within 5 % of each output's largest change (its
   difference to `ves linearize`, the co-simulation step's model, is printed).
3. The nonlinear co-simulation FMU's response to a 1 % insertion step at the operating
   point (t = 9 s, in the bend; the inputs then held) is predicted by the linear model
   within 5 % of the largest change of each output over 0.5 s.
4. The rig's model (`ves linearize --rig`, fig12 at 2 s: the scope moving at ~1 cm/s under
   a 1 N push) against the insertion axis the controller design assumes
   (tests/python/controller/design.py's constants, derived by hand from rig.toml): motor
   voltage -> scope speed v/V = k_t J / ((R + L s)(m s + b_m) + k_t k_e J^2) with the hand's
   push held, J the motor speed per scope speed, m the scope plus reflected roller and motor
   inertia, b_m the motor's reflected viscous friction; its zero-order-hold discretization at
   1 ms, advanced one step (the model's y_k is what the FMU reports at t_(k+1)). Frequency
   responses from 0.1 to 200 Hz: magnitude within 1 %, phase within 1 deg.

Prints the measured figures; exits non-zero if a check failed.
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.io
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "scripts"))
import ves_linear  # noqa: E402
from checks import check, finish  # noqa: E402

VES = os.environ["VES_BIN"]
FMU = os.environ["VES_EXACT_FMU"]
SCENARIO = os.environ["VES_SCENARIO"]
AT = 9.0
OUTPUTS = ["handle_force", "handle_torque", "tip_position[1]", "tip_position[2]"]
INPUTS = ["insertion_depth", "roll_angle"]

def ramp(t):
    """motion_insertion.toml's insertion program."""
    return {"insertion_depth": min(0.02 + 0.03 * t, 0.35), "roll_angle": 0.0}


tmp = tempfile.mkdtemp(prefix="ves_linearize_")
models = {}
for ext in ("json", "npz", "mat"):
    out = os.path.join(tmp, f"model.{ext}")
    r = subprocess.run([VES, "linearize", SCENARIO, "--at", str(AT), "--inputs", ",".join(INPUTS),
                        "--outputs", ",".join(OUTPUTS), "--out", out],
                       capture_output=True, text=True)
    check(r.returncode == 0, f"ves linearize --out model.{ext} ({r.stderr.strip()[:200]})")
    if r.returncode != 0:
        sys.exit(1)
    models[ext] = out
print(subprocess.run([VES, "linearize", SCENARIO, "--at", str(AT), "--out",
                      os.path.join(tmp, "x.json")], capture_output=True, text=True).stdout)

j = json.load(open(models["json"]))
z = np.load(models["npz"])
m = scipy.io.loadmat(models["mat"])
lin = {k: np.array(j[k]) for k in "ABCD"}
for k in "ABCD":
    check(np.array_equal(z[k], lin[k]) and np.array_equal(m[k], lin[k]),
          f"{k} equal in .json, .npz and .mat ({lin[k].shape})")
check(list(z["outputs"]) == OUTPUTS and [s.strip() for s in m["outputs"]] == OUTPUTS
      and [o["name"] for o in j["outputs"]] == OUTPUTS, "output names in all three files")
check([i["unit"] for i in j["inputs"]] == ["m", "rad"], "input units from the FMU's table")
check(float(z["dt"]) == j["dt"] == float(m["dt"][0, 0]) == 0.005, "dt = the internal step")

# 2. The helper through the FMU's model-exchange directional derivatives: at t = 3 s (free
# insertion) its model predicts the nonlinear model-exchange FMU's own response (CVode, rtol
# 1e-6) to a 1 % insertion step at the operating point (the inputs then held) within 5 % of
# each output's largest change over 0.5 s, as check 3 does for `ves linearize` and
# co-simulation. (At 9 s, two sticking contacts in the bend, it does not: not checked.) Against `ves linearize`
# the two models are printed, not checked: they are models of two plants (scripts/
# ves_linear.py's docs: the model-exchange servo, the co-simulation step's implicit Euler).
def me_step(fmu, at, du, duration):
    from fmpy import simulate_fmu
    h = 0.005
    ts = np.concatenate([np.arange(0.0, at, h), [at, at], at + np.arange(h, duration + h / 2, h)])
    u = np.array([ramp(t)["insertion_depth"] for t in ts])
    u[len(np.arange(0.0, at, h)) + 1:] = ramp(at)["insertion_depth"] + du
    sig = np.array(list(zip(ts, u, np.zeros_like(u))),
                   dtype=[("time", np.float64), ("insertion_depth", np.float64),
                          ("roll_angle", np.float64)])
    r = simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-6,
                     stop_time=at + duration, output_interval=h, input=sig, output=OUTPUTS)
    sel = r["time"] > at + 1e-9
    out = np.array([np.interp(at + np.arange(1, int(round(duration / h)) + 1) * h,
                              r["time"][sel], r[o][sel]) for o in OUTPUTS]).T
    return out


def check_helper(at):
    out = os.path.join(tmp, f"at{at}.json")
    subprocess.run([VES, "linearize", SCENARIO, "--at", str(at), "--inputs", ",".join(INPUTS),
                    "--outputs", ",".join(OUTPUTS), "--out", out], check=True,
                   capture_output=True)
    ref = json.load(open(out))
    py = ves_linear.linearize(FMU, at, INPUTS, OUTPUTS, drive=ramp)
    y_ref = np.array([o["value"] for o in ref["outputs"]])
    print(f"      t = {at} s: operating outputs {np.round(py['y0'], 6)} (ves linearize "
          f"{np.round(y_ref, 6)})")
    for k in "ABCD":
        r = np.array(ref[k])
        scale, err = np.abs(r).max(), np.abs(py[k] - r).max()
        print(f"      t = {at} s, {k}: largest |entry| {scale:.4e}, largest difference to ves "
              f"linearize {err:.3e}")
    du = 0.01 * ramp(at)["insertion_depth"]
    dy = me_step(FMU, at, du, 0.5) - me_step(FMU, at, 0.0, 0.5)
    # dy[k - 1] is sampled at at + k h: the model's y_k after k steps of the held input.
    check_prediction(py, du, dy, advance_first=True, what=f"t = {at} s, ME ")


def check_prediction(model, du, dy, advance_first, what):
    """Each output's response dy to the held input step du against the linear model's, within
    5 % of its largest change (y_k after k steps if advance_first, else before the k-th)."""
    x = np.zeros(model["A"].shape[0])
    u = np.array([du, 0.0])
    pred = []
    for _ in range(dy.shape[0]):
        if advance_first:
            x = model["A"] @ x + model["B"] @ u
        pred.append(model["C"] @ x + model["D"] @ u)
        if not advance_first:
            x = model["A"] @ x + model["B"] @ u
    pred = np.array(pred)
    for i, name in enumerate(OUTPUTS):
        scale = np.abs(dy[:, i]).max()
        if name == "handle_torque":
            check(scale < 1e-9, f"{what}{name}: no torque from an insertion step ({scale:.1e})")
            continue
        err = np.abs(dy[:, i] - pred[:, i]).max() / scale
        check(err <= 0.05, f"{what}{name}: FMU response to a 1 % step predicted within "
              f"{100 * err:.2f} % of its largest change {scale:.4e}")


check_helper(3.0)

# 3. The nonlinear FMU's response to a 1 % insertion step, the inputs then held.
md = read_model_description(FMU)
vr = {v.name: v.valueReference for v in md.modelVariables}
unzipped = extract(FMU)
h = j["dt"]


def cs_run(offset):
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="step")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    steps = int(round(AT / h))
    for k in range(steps):
        u = ramp((k + 1) * h)
        s.setReal([vr["insertion_depth"]], [u["insertion_depth"]])
        s.doStep(k * h, h)
    u = ramp(steps * h)
    s.setReal([vr["insertion_depth"]], [u["insertion_depth"] + offset])
    ys = []
    for k in range(int(round(0.5 / h))):
        s.doStep((steps + k) * h, h)
        ys.append(s.getReal([vr[o] for o in OUTPUTS]))
    s.terminate()
    s.freeInstance()
    return np.array(ys)


du = 0.01 * j["inputs"][0]["value"]
dy = cs_run(du) - cs_run(0.0)
check_prediction(lin, du, dy, advance_first=False, what="")

# 4. The rig's model against the design's analytic insertion axis.
import math  # noqa: E402

import control  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "controller"))
import design  # noqa: E402

root = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
rig_out = os.path.join(tmp, "rig.npz")
r = subprocess.run([VES, "linearize", "--case", "fig12", "--at", "2", "--rig",
                    "--inputs", "Rig.motor_voltage[1]", "--outputs", "Rig.scope_velocity",
                    "--out", rig_out], capture_output=True, text=True)
check(r.returncode == 0, f"ves linearize --rig ({r.stderr.strip()[:200]})")
if r.returncode == 0:
    z = np.load(rig_out)
    h = float(z["dt"])
    ves_rig = control.ss(z["A"], z["B"], z["C"], z["D"], h)
    rc = design.rig_constants(os.path.join(root, "device-bridge", "rig.toml"))
    mo = rc["motors"][0]
    R, L = mo["resistance_ohm"], mo["inductance_h"]
    kt, ke = mo["torque_constant_nm_per_a"], mo["back_emf_v_s_per_rad"]
    J, m, bm = rc["motor_jacobian"][0], rc["mass"][0], rc["motor_damping"][0]
    axis = control.tf([kt * J], np.polymul([L, R], [m, bm]) + np.array([0.0, 0.0, kt * ke * J * J]))
    axis_d = control.sample_system(axis, h, method="zoh")
    worst_mag, worst_phase = 0.0, 0.0
    for f in [0.1, 0.5, 1, 2, 5, 10, 20, 50, 100, 200]:
        zf = np.exp(1j * 2 * math.pi * f * h)
        a = complex(ves_rig(zf))
        g = complex(axis_d(zf)) * zf
        worst_mag = max(worst_mag, abs(abs(a) / abs(g) - 1.0))
        worst_phase = max(worst_phase, abs(math.degrees(np.angle(a / g))))
    check(worst_mag <= 0.01 and worst_phase <= 1.0,
          f"rig model (ves linearize --rig) vs the design's insertion axis, 0.1-200 Hz: magnitude "
          f"within {100 * worst_mag:.3f} %, phase within {worst_phase:.3f} deg")

finish("linearization")
