#!/usr/bin/env python3
"""Controller design with VES, end to end (run by tests/python/run.sh).

Environment: VES_BIN (the `ves` binary), VES_FMU_DIR (where `ves fmu build` writes, with
VesRigSystem.ssp), optional VES_CONTROLLER_OUT (metrics CSV and figure; default
<VES_FMU_DIR>/../controller), VES_LINEAR_MODEL (a `ves linearize --out model.json` model of
the force-driven endoscope, thrust_force -> insertion_depth_actual; default: `ves linearize
--case fig12 --at 2`, the system's endoscope), VES_SSP_STOP (default 6 s).

1. design: PyAdmittance's PID gains with the Python Control Systems Library on the linear rig
   model and the loop through the endoscope's linear model (tests/python/controller/design.py),
   checked to meet the margin targets;
2. package: pythonfmu builds PyAdmittance.fmu (the gains as a resource);
3. the controller slot: copies of it lacking `motor_voltage[2]` and with `model_depth` a
   parameter are refused by `ves fmu build --controller`, naming the variable (and expected /
   found causality); the real one gives VesRigSystem_PyAdmittance.ssp;
4. the system with PyAdmittance in fmpy's SSP simulation and in ecospy: Rig.scope_depth agrees
   to 1e-9 (and the thrust, the endoscope depth);
5. VesController (VesRigSystem.ssp in fmpy) on the same hand script; the metric set of both
   (controller/metrics.py) printed and written as CSV, both runs in one figure.

Prints the measured figures; exits non-zero if a check failed.
"""
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
import zipfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "controller"))
import design  # noqa: E402
import metrics  # noqa: E402

from fmpy.ssp.ssd import read_ssd, Parameter, ParameterSet  # noqa: E402
from fmpy.ssp.simulation import simulate_ssp  # noqa: E402
from checks import check, finish, timed  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(HERE))
VES = os.environ["VES_BIN"]
DIR = os.environ["VES_FMU_DIR"]
OUT = os.environ.get("VES_CONTROLLER_OUT", os.path.join(os.path.dirname(DIR), "controller"))
STOP = float(os.environ.get("VES_SSP_STOP", "6"))
H = 1e-3
RIG_TOML = os.path.join(ROOT, "device-bridge", "rig.toml")
LINEARIZE_AT = 2.0  # s: the Fig. 12 scope pushed with 1 N, sliding in the rectum

def edited_fmu(src, dst, edit):
    """A copy of the FMU `src` with its modelDescription.xml passed through `edit`."""
    with zipfile.ZipFile(src) as zi, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zo:
        for item in zi.infolist():
            data = zi.read(item.filename)
            if item.filename == "modelDescription.xml":
                new = edit(data.decode())
                assert new != data.decode(), "the edit changed nothing"
                data = new.encode()
            zo.writestr(item, data)


def ves_fmu_build_controller(fmu, out=None):
    cmd = [VES, "fmu", "build", "--controller", fmu] + (["--out", out] if out else [])
    return subprocess.run(cmd, capture_output=True, text=True, timeout=1800,
                          env=dict(os.environ, CARGO_TARGET_DIR=os.path.dirname(DIR)))


os.makedirs(OUT, exist_ok=True)
work = tempfile.mkdtemp(prefix="ves-controller-")

# ---- 1. design ----
# The endoscope of the system is VesEndoscope at its defaults: the Fig. 12 case, force-driven.
# Its linear model (thrust_force -> insertion_depth_actual) at an operating point of that run,
# unless one is given.
model_path = os.environ.get("VES_LINEAR_MODEL")
if not model_path:
    model_path = os.path.join(work, "model.json")
    q, t_lin = timed(subprocess.run, [VES, "linearize", "--case", "fig12", "--at", str(LINEARIZE_AT), "--inputs",
                                      "thrust_force", "--outputs", "insertion_depth_actual", "--out", model_path],
                     capture_output=True, text=True, timeout=600)
    print("  " + q.stdout.strip().replace("\n", "\n  "))
    check(q.returncode == 0, f"ves linearize --case fig12 --at {LINEARIZE_AT} --inputs thrust_force "
                             f"--outputs insertion_depth_actual ({t_lin:.1f} s)")
    if q.returncode != 0:
        print(q.stderr[-2000:])
        sys.exit(1)
(gains, rc, outer_loop), t_design = timed(design.design, RIG_TOML, H, os.path.join(work, "gains.json"), model_path)
print(f"  endoscope admittance at 0.05 Hz: {abs(outer_loop.dc_admittance):.4g} m/N "
      f"({os.path.basename(model_path)}, {outer_loop.meta['n_states']} states, dt {outer_loop.meta['dt']} s)")
for axis in ["insertion", "roll"]:
    g, mg = gains[axis], gains[axis]["margins"]
    print(f"  design {axis}: kp {g['kp']:.6g}, ki {g['ki']:.6g}, kd {g['kd']:.6g}; gain margin "
          f"{mg['gm_db']:.2f} dB, phase margin {mg['pm_deg']:.1f} deg, crossover {mg['fc_hz']:.1f} Hz"
          + (f"; outer loop: {mg['outer_gm_db']:.2f} dB, {mg['outer_pm_deg']:.1f} deg, {mg['outer_fc_hz']:.2f} Hz"
             if "outer_pm_deg" in mg else ""))
    check(mg["pm_deg"] >= design.PM_TARGET and mg["gm_db"] >= design.GM_TARGET
          and (axis != "insertion" or (mg["outer_pm_deg"] >= design.PM_TARGET and mg["outer_gm_db"] >= design.GM_TARGET)),
          f"design {axis}: PM >= {design.PM_TARGET} deg and GM >= {design.GM_TARGET} dB"
          + (" on the position loop and the outer loop" if axis == "insertion" else "") + f" ({t_design:.1f} s)")
ves_margins = [design.margins(rc, a, rc["ves_gains"][a], H) for a in (0, 1)]
ves_outer = outer_loop.margins(design.loop_response(rc, 0, rc["ves_gains"][0], H))
print(f"  VesController insertion (rig.toml gains): gain margin {ves_margins[0][0]:.2f} dB, phase margin "
      f"{ves_margins[0][1]:.1f} deg, crossover {ves_margins[0][2]:.1f} Hz; outer loop {ves_outer[0]:.2f} dB, "
      f"{ves_outer[1]:.1f} deg, {ves_outer[2]:.2f} Hz")
mg = gains["insertion"]["margins"]
outer = {"PyAdmittance": (mg["outer_gm_db"], mg["outer_pm_deg"], mg["outer_fc_hz"]), "VesController": ves_outer}

# ---- 2. package with pythonfmu ----
pythonfmu = os.path.join(os.path.dirname(sys.executable), "pythonfmu")
p, t_pkg = timed(subprocess.run, [pythonfmu, "build", "-f", os.path.join(HERE, "controller", "admittance_controller.py"),
                                  "gains.json", "-d", work], cwd=work, capture_output=True, text=True, timeout=300)
fmu = os.path.join(work, "PyAdmittance.fmu")
check(p.returncode == 0 and os.path.isfile(fmu), f"pythonfmu build PyAdmittance.fmu ({t_pkg:.1f} s)")
if p.returncode != 0:
    print(p.stdout[-2000:], p.stderr[-2000:])
    sys.exit(1)

# ---- 3. the controller slot ----
missing = os.path.join(work, "PyAdmittanceMissing.fmu")
edited_fmu(fmu, missing, lambda x: x.replace('name="motor_voltage[2]"', 'name="motor_volts[2]"'))
q = ves_fmu_build_controller(missing)
msg = q.stdout + q.stderr
print("  " + msg.strip().replace("\n", "\n  "))
check(q.returncode != 0 and "missing variable `motor_voltage[2]`" in msg,
      "a controller lacking motor_voltage[2] is refused, naming it")

wrong = os.path.join(work, "PyAdmittanceWrongCausality.fmu")
edited_fmu(fmu, wrong, lambda x: re.sub(
    r'(<ScalarVariable name="model_depth"[^>]*?)causality="input" variability="continuous"',
    r'\1causality="parameter" variability="fixed"', x))
q = ves_fmu_build_controller(wrong)
msg = q.stdout + q.stderr
print("  " + msg.strip().replace("\n", "\n  "))
check(q.returncode != 0 and "variable `model_depth`: causality expected input, found parameter" in msg,
      "a controller with model_depth a parameter is refused, naming variable, expected and found causality")

q, t_build = timed(ves_fmu_build_controller, fmu)
print("  " + q.stdout.strip().replace("\n", "\n  "))
ssp = os.path.join(DIR, "VesRigSystem_PyAdmittance.ssp")
check(q.returncode == 0 and os.path.isfile(ssp), f"ves fmu build --controller PyAdmittance.fmu ({t_build:.1f} s)")
if q.returncode != 0:
    print(q.stderr[-4000:])
    sys.exit(1)
with zipfile.ZipFile(ssp) as z:
    names = z.namelist()
check(names == ["SystemStructure.ssd", "resources/PyAdmittance.fmu", "resources/VesEndoscope.fmu",
                "resources/VesRig.fmu"], f"archive entries {names}")
ssd = read_ssd(ssp)  # validates against fmpy's SSP 1.0 schema
comps = {c.name: c for c in ssd.system.elements}
check(comps["Controller"].source == "resources/PyAdmittance.fmu" and not comps["Controller"].parameterBindings,
      "the Controller component is PyAdmittance, without VesController's bindings")

# ---- 4. fmpy and ecospy on the system with PyAdmittance ----
res_py, t_fmpy = timed(simulate_ssp, ssp, stop_time=STOP, step_size=H)
print(f"  fmpy simulate_ssp VesRigSystem_PyAdmittance.ssp 0..{STOP} s at {H} s: {t_fmpy:.1f} s")

from ecospy import EcosSimulation, SimulationListener  # noqa: E402  (needs libtbb12)


class Recorder(SimulationListener):
    def __init__(self, sim, ids):
        self.sim, self.ids, self.rows = sim, ids, []

    def post(self, info):
        self.rows.append([info.time] + [self.sim.get_real(i) for i in self.ids])


ids = ["Rig::scope_depth", "Controller::thrust_force", "Endoscope::insertion_depth_actual"]
t0 = time.perf_counter()
sim = EcosSimulation(step_size=H, ssp_path=ssp)
rec = Recorder(sim, ids)
sim.add_listener("recorder", rec)
sim.init()
sim.step_until(STOP)
sim.terminate()
sim.free()
t_ecos = time.perf_counter() - t0
eco = np.array(rec.rows)
print(f"  ecospy VesRigSystem_PyAdmittance.ssp 0..{STOP} s: {len(eco)} steps in {t_ecos:.1f} s")
# fmpy labels the outputs of the step [t, t + h] with t, ecospy with t + h.
t_f = np.asarray(res_py["time"], dtype=float) + H
n = min(len(eco), len(t_f))
check(n >= len(t_f) - 1 and np.max(np.abs(eco[:n, 0] - t_f[:n])) < 1e-9, f"same communication grid ({n} steps)")
for k, (ecol, fcol) in enumerate([("Rig::scope_depth", "Rig.scope_depth"),
                                  ("Controller::thrust_force", "Controller.thrust_force"),
                                  ("Endoscope::insertion_depth_actual", "Endoscope.insertion_depth_actual")]):
    d = np.abs(eco[:n, k + 1] - np.asarray(res_py[fcol], dtype=float)[:n])
    i = int(np.argmax(d))
    check(d[i] <= 1e-9, f"PyAdmittance system: {ecol} ecospy vs fmpy max |diff| {d[i]:.3g} at t = {t_f[i]:.3f} s "
                        f"(range {float(np.ptp(res_py[fcol])):.4g}, tol 1e-9)")

# ---- 5. against VesController on the same hand script ----
ves_ssp = os.path.join(DIR, "VesRigSystem.ssp")
pset = ParameterSet(name="bindings")
for c in read_ssd(ves_ssp).system.elements:
    for b in c.parameterBindings:
        for ps in b.parameterValues:
            for prm in ps.parameters:
                if prm.type in ("Real", "Integer"):
                    pset.parameters.append(Parameter(name=f"{c.name}.{prm.name}", type=prm.type, value=prm.value))
res_ves, t_ves = timed(simulate_ssp, ves_ssp, stop_time=STOP, step_size=H, parameter_set=pset)
print(f"  fmpy simulate_ssp VesRigSystem.ssp 0..{STOP} s: {t_ves:.1f} s")

# The hand script of VesRig (its embedded default, device-bridge/hand.toml): its insertion
# velocity is the excitation of the transparency estimate.
import tomllib  # noqa: E402

with open(os.path.join(ROOT, "device-bridge", "hand.toml"), "rb") as f:
    hand = tomllib.load(f)
check(hand["mode"] == "position" and hand["insertion"]["kind"] == "table", "hand script: position table")
pts = np.array(hand["insertion"]["points"])


def hand_velocity(t):
    # The scope moves over [t, t + h] in the step fmpy labels t.
    return (np.interp(t + H, pts[:, 0], pts[:, 1]) - np.interp(t, pts[:, 0], pts[:, 1])) / H


mg = gains["insertion"]["margins"]
m_py, c_py = metrics.compute(res_py, H, (mg["gm_db"], mg["pm_deg"], mg["fc_hz"]) + tuple(outer.get("PyAdmittance", ())),
                             hand_velocity)
m_ves, c_ves = metrics.compute(res_ves, H, tuple(ves_margins[0]) + tuple(outer.get("VesController", ())),
                               hand_velocity)
rows = [("PyAdmittance", m_py), ("VesController", m_ves)]
print(metrics.table(rows))
csv_path = os.path.join(OUT, "controller_metrics.csv")
metrics.write_csv(csv_path, rows)
print(f"  metrics written to {csv_path}")
with open(os.path.join(OUT, "gains.json"), "w") as f:
    json.dump(gains, f, indent=1)

for name, m in rows:
    check(m["fault_events"] == 0, f"{name}: no fault ({m['fault_codes']})")
    check(m["position_error_max_m"] < 1e-3,
          f"{name}: the rig renders the model's position within 1 mm (max {m['position_error_max_m'] * 1e3:.3f} mm)")
    check(m["force_error_rms_n"] < 0.5,
          f"{name}: hand force vs the model's force RMS {m['force_error_rms_n']:.4f} N < 0.5 N")
    check(m["passivity_min_energy_j"] > -1e-3,
          f"{name}: passive at the hand port (min port energy {m['passivity_min_energy_j']:.3g} J)")
adv = float(res_py["Rig.scope_depth"][-1])
check(adv > 0.05, f"PyAdmittance: the rig's scope went in {adv * 100:.2f} cm (> 5 cm)")

# ---- figure ----
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

fig, ax = plt.subplots(3, 2, figsize=(12, 10))
for (name, _), c, col in [(rows[0], c_py, "tab:blue"), (rows[1], c_ves, "tab:red")]:
    ax[0, 0].plot(c["t"], c["x_rig"] * 100, color=col, label=f"{name}: rig scope depth")
    ax[0, 0].plot(c["t"], c["x_ref"] * 100, color=col, ls="--", lw=0.8, label=f"{name}: model position")
    ax[0, 1].plot(c["t"], c["e_x"] * 1e3, color=col, label=name)
    ax[1, 0].plot(c["t"], c["f_hand"], color=col, label=f"{name}: hand force (rig)")
    ax[1, 0].plot(c["t"], c["f_model"], color=col, ls="--", lw=0.8, label=f"{name}: model's force (thrust)")
    ax[1, 1].plot(c["t"], c["v1"], color=col, label=name)
    ax[2, 0].plot(c["t"], c["energy"] * 1e3, color=col, label=name)
    sel = c["band"]
    ax[2, 1].semilogx(c["fz"][1:], c["z_err"][1:], color=col, lw=0.5, alpha=0.4)
    ax[2, 1].semilogx(c["fz"][sel], c["z_err"][sel], "o", color=col, ms=3, label=f"{name} (coherence >= {metrics.COHERENCE_MIN})")
ax[0, 0].set(ylabel="depth [cm]", title="position: rig vs model")
ax[0, 1].set(ylabel="position error [mm]", title="rig depth - model position")
ax[1, 0].set(ylabel="force [N]", title="rendered (hand) force vs the model's force")
ax[1, 1].set(ylabel="motor_voltage[1] [V]", title="linear motor voltage")
ax[2, 0].set(xlabel="t [s]", ylabel="port energy [mJ]", title="passivity: energy into the rig at the hand")
ax[2, 1].set(xlabel="f [Hz]", ylabel="|Z_rig - Z_model| / |Z_model|", title="transparency: impedance error",
             yscale="log")
for a in ax.flat:
    a.grid(True, alpha=0.3)
    a.legend(fontsize=7)
fig.suptitle("VesRigSystem, same hand script: PyAdmittance (python-control design, pythonfmu) vs VesController")
fig.tight_layout()
png = os.path.join(OUT, "controller_comparison.png")
fig.savefig(png, dpi=90)
print(f"  figure written to {png}")
shutil.rmtree(work, ignore_errors=True)

print()
print(f"timings: design {t_design:.1f} s, pythonfmu {t_pkg:.1f} s, ves fmu build --controller {t_build:.1f} s, "
      f"fmpy {t_fmpy:.1f} s + {t_ves:.1f} s, ecospy {t_ecos:.1f} s")
finish("controller")
