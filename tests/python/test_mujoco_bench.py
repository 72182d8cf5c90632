#!/usr/bin/env python3
"""Fast test of the MuJoCo side-by-side script validation/bench/mujoco_compare.py (run by
tests/python/run.sh; the full comparison is a command, not CI).

1. The VES scenario validation/bench/mujoco_scene.toml passes `ves scenario check`.
2. The full MuJoCo scene (60 capsules, the capsule-ring tube) compiles with the sizes the
   correspondence table states (also the bending-only variant), its hinges carry EI / l and
   D / l, its capsule ring straddles the VES lumen, and its calibrated fluid viscosity gives
   the chain sliding axially the VES drag x length.
3. A short run (N = 20 links, 0.2 s at 1 ms, started with the tip 4 cm into the bend so the
   scope is in contact) is stable in MuJoCo (finite, the tip inside the tube), touches the
   wall, and its push force is finite and positive; the same short scenario run through the
   script's `ves run` path is stable with a finite, positive push force and a parsed wall time.
4. Scenarios the MuJoCo scene cannot express are refused naming the field.

Environment: VES_BIN (the `ves` binary). Prints the measured figures; exits non-zero if a
check failed.
"""
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "validation" / "bench"))
import mujoco_compare as mc  # noqa: E402

import mujoco  # noqa: E402

failures = []


def check(cond, what):
    print(("ok    " if cond else "FAIL  ") + what, flush=True)
    if not cond:
        failures.append(what)


ves = Path(os.environ.get("VES_BIN", ROOT / "target" / "release" / "ves"))
text = mc.DEFAULT_SCENE.read_text()

# 1. A valid VES scenario.
try:
    out = mc.check_scenario(ves, mc.DEFAULT_SCENE)
    check(out.endswith(")") and ": ok" in out, f"ves scenario check: {out}")
except mc.SceneError as e:
    check(False, str(e))

# 2. The full scene: 60 links, 3 hinges per joint + push + driver, the tube's capsules.
scene = mc.scene_from_toml(text)
visc = mc.calibrated_viscosity(scene)
model = mujoco.MjModel.from_xml_string(mc.mjcf(scene, 0.001, visc))
arc = scene.bend_radius * scene.angle
slices = math.ceil(arc / mc.ARC_CHORD)
n_tube = mc.GUIDE_RING + mc.LUMEN_RING * (slices + 1 + (scene.tail > 0))
check(model.nbody == 1 + 1 + scene.links and model.nv == 1 + 1 + 3 * (scene.links - 1),
      f"full scene: {model.nbody - 2} links, nv = {model.nv} (push, driver, 3 hinges per joint)")
bending_only = mujoco.MjModel.from_xml_string(mc.mjcf(scene, 0.001, mc.calibrated_viscosity(scene, twist=False), twist=False))
check(bending_only.nv == 1 + 1 + 2 * (scene.links - 1), f"bending-only model: nv = {bending_only.nv} (2 hinges per joint)")
check(model.ngeom == scene.links + n_tube, f"{model.ngeom} geoms: {scene.links} capsules + {n_tube} tube capsules")
check(math.isclose(model.opt.timestep, 0.001) and model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC,
      "time step 1 ms, elliptic friction cones")
data = mujoco.MjData(model)
push = model.jnt_dofadr[model.joint("push").id]
data.qvel[push] = 1.0
mujoco.mj_forward(model, data)
drag = -float(data.qfrc_fluid[push])
check(math.isclose(drag, scene.drag * scene.length, rel_tol=1e-6),
      f"axial drag at 1 m/s {drag:.6f} N = drag x L = {scene.drag * scene.length:.6f} N (viscosity {visc:.5f})")
hinge = int(model.body("link1").jntadr[0])  # its first hinge (lateral axis y)
check(math.isclose(model.jnt_stiffness[hinge], scene.ei / scene.link)
      and math.isclose(model.dof_damping[model.jnt_dofadr[hinge]], scene.bending_damping / scene.link),
      f"hinge stiffness {model.jnt_stiffness[hinge]:.4f} N m/rad = EI / l, damping = D / l")
rho, ridge, groove = mc.ring_scallop(scene.lumen, scene.radius, mc.LUMEN_RING_RADIUS, mc.LUMEN_RING)
free = scene.lumen - scene.radius
check(ridge < free < groove and math.isclose(0.5 * (ridge + groove), free, abs_tol=1e-9) and groove - ridge < 1e-3,
      f"lumen ring: scope axis reaches {ridge * 1e3:.3f} / {groove * 1e3:.3f} mm (ridge / groove) around "
      f"VES's {free * 1e3:.3f} mm")

# 3. A short run in contact.
short = mc.variant(text, links=20, duration=0.2, depth=0.14)
s20 = mc.scene_from_toml(short)
r = mc.run_mujoco(s20, 0.001, mc.calibrated_viscosity(s20))
check(r.stable and r.steps == 200 and np.all(np.isfinite(r.force)),
      f"MuJoCo N = 20, 0.2 s at 1 ms: {r.steps} steps stable in {r.wall:.3f} s ({r.steps_per_second:.0f} steps/s)")
check(r.max_penetration > 0.0, f"MuJoCo: the scope touches the wall (max penetration {r.max_penetration * 1e3:.3f} mm)")
tail = r.force[r.t >= 0.05]
check(np.all(np.isfinite(tail)) and np.all(tail > 0.0),
      f"MuJoCo push force finite and positive after 0.05 s: {tail.min():.4f} .. {tail.max():.4f} N")
with tempfile.TemporaryDirectory() as tmp:
    v = mc.run_ves(ves, s20, short, 0.001, Path(tmp))
    vt = v.force[v.t >= 0.05] if v.stable else np.zeros(0)
    check(v.stable and v.steps == 200 and v.wall > 0.0 and vt.size > 0 and np.all(vt > 0.0),
          f"VES N = 20, 0.2 s at 1 ms via `ves run`: {v.steps} steps, wall {v.wall:.3f} s, push "
          f"{vt.min() if vt.size else math.nan:.4f} .. {vt.max() if vt.size else math.nan:.4f} N")

# 4. Refusals name the field.
for bad, field in [
    (text.replace('mode = "dynamic"', 'mode = "quasi_static"'), "`mode`"),
    (text.replace("mu_kinetic = 0.1", "mu_kinetic = 0.08"), "`contact.mu_kinetic`"),
    (text.replace('kind = "arc"', 'kind = "straight"'), "`colon.centreline.kind`"),
]:
    try:
        mc.scene_from_toml(bad)
        check(False, f"a scenario with another {field} is refused")
    except mc.SceneError as e:
        check(field in str(e), f"refused: {e}")
try:
    mc.override(text, no_such_key=1)
    check(False, "overriding a missing key is refused")
except mc.SceneError as e:
    check("no_such_key" in str(e), f"refused: {e}")

if failures:
    print(f"{len(failures)} check(s) failed", file=sys.stderr)
    sys.exit(1)
print("all MuJoCo side-by-side checks passed")
