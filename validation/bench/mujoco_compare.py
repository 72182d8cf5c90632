#!/usr/bin/env python3
"""Side by side with MuJoCo: the same pushed scope in the same bent tube, in both engines.

Run it from the repository root with the test venv (``scripts/setup-venv.sh`` installs
mujoco 4.0.0 and matplotlib 3.11.2 there) and a release ``ves``::

    cargo build --release -p ves --bin ves
    .venv/bin/python validation/bench/mujoco_compare.py

It reads the VES scenario ``validation/bench/mujoco_scene.toml`` (a valid VES scenario:
``ves scenario check`` passes), builds the equivalent MuJoCo scene from the same numbers
(MJCF generated here), and for every step in ``--steps`` (default 0.5, 1, 2, 5, 10 ms) runs
VES through ``ves run FILE --out CSV --quiet --no-plot`` (the wall time is the one the CLI
prints: its stepping loop, including the CSV rows) and MuJoCo through ``mujoco.mj_step`` in a
Python loop (the wall time of that loop, including the same 10 ms sampling; model building
and process start are outside both). MuJoCo runs two models: ``MuJoCo`` with three hinges
per joint (two bending, one torsion: VES's degrees of freedom) and ``MuJoCo-bending`` with
the two bending hinges only (torsion is not excited in this planar scene, so its push force
is the same; ``--no-bending-only`` skips it). The engines alternate step by step, so all see
the same load of a shared machine. It prints and writes (``--out-dir``, default
``target/mujoco_bench``; ``summary.csv``, ``curves.csv``):

* steps/s of each engine at 1 ms and the ratios VES / MuJoCo;
* for each engine, the largest tried step whose push force (mean over the last
  ``--window`` seconds) is within ``--tolerance`` (2 %) of its own converged value (the same
  mean at the smallest step), its wall time per simulated second there, and the ratio;
* both engines' push-force curves at 1 ms and at their matched-accuracy steps on one plot
  (``--plot``, default ``validation/docs/mujoco_comparison.png``).

How the scenes correspond
-------------------------

==========================  =====================================  =========================================  ==========================================================
quantity                    VES (the TOML)                         MuJoCo (the generated MJCF)                mapping
==========================  =====================================  =========================================  ==========================================================
scope                       ``scope.segments`` N = 60 links,       N bodies in a serial chain, one capsule    same N, link length l = L / N, capsule radius = scope radius
                            length L = 0.6 m, radius 6 mm          (radius 6 mm, axis 0 .. l) each
bending stiffness           EI = 0.03 N m^2 at every joint         two hinges per joint (lateral axes y, z),  k = EI / l per hinge
                                                                   ``stiffness`` k
bending damping             D = 0.003 N m^2 s                      hinge ``damping`` c = D / l                c = D / l (implicit in MuJoCo's ``Euler`` integrator)
torsion                     GJ = 0.3, torsional damping 0.01       a third hinge about the link axis          k = GJ / l, c = D_t / l (``MuJoCo-bending``: no such hinge)
axial stiffness             EA = 2e4 N (strain < 1e-4)             none: the chain is inextensible            cannot correspond; the VES strain stays below 1e-4
mass, inertia               dynamic mode, 0.15 kg/m lumped at the  ``inertial`` per link: mass m = 0.15 l at  total mass equal; VES's two half-masses at the nodes give
                            nodes, roll inertia m r^2 / 2          the link centre, diag(m r^2/2, m l^2/4,    the link the same rotational inertia m l^2/4 and roll
                                                                   m l^2/4)                                   inertia m r^2/2
lumen drag                  2 N s/m^2 on every node's velocity     ``option viscosity`` (inertia-box model,   viscosity calibrated so the chain sliding axially at 1 m/s
                                                                   density 0): -3 pi beta d v per link        feels drag x L (printed); MuJoCo adds a small rotational
                                                                                                              drag -pi beta d^3 w that VES has not (roll drag aside)
gravity                     off                                    off                                        the scene is planar (x-y)
centreline                  ``arc``: lead 0.10 m, radius 0.08 m,   the same curve, sampled exactly            one tube for both; s = 0 at the origin, insertion along +x
                            180 deg towards +y, tail 0.15 m
lumen                       radius R = 15 mm, smooth circular      a ring of 16 capsules (radius 8 mm) around identical where the scope lies on a ring capsule; in a groove
                            wall                                   the centreline: straight parts one long    between two it can reach 0.3 mm further out: the ring radius
                                                                   capsule each, the bend in chords of        is set so the two extremes straddle R - r (printed); one
                                                                   <= 5 mm of centreline                      capsule of the ring lies in the bend's plane on either side
guide (outside the body)    frictionless, radial clearance 0.5 mm, a ring of 8 capsules (radius 4 mm) for     the same clearance, straddled as the lumen; frictionless by
                            funnel 1 mm at the anus                x < 0, ``condim`` 1, ``priority`` 1        geom priority; it opens to the lumen in a step at x = 0
wall law                    spring-damper K_d = 5e4 N/m^2,         soft constraint, MuJoCo's defaults:        cannot correspond: see below
                            D_d = 250 N s/m^2 per metre of scope   ``solref`` (0.02, 1), ``solimp``
                                                                   (0.9, 0.95, 0.001, 0.5, 2)
friction                    Coulomb, mu_s = mu_d = 0.3, second-    ``friction`` 0.3, ``condim`` 3,            same coefficient, same (elliptic) cone; MuJoCo has no
                            order friction cones                   ``cone`` elliptic                          static/kinetic distinction, so VES uses one value
self-contact                none                                   none (``contype``/``conaffinity`` bits)    same
push                        motion-driven: depth 0.05 + 0.1 t m    a slide joint on the root link (no         same prescribed depth; push force = VES's handle_force,
                                                                   rotation), held by a joint equality to a   MuJoCo's equality constraint force; the driver's state
                                                                   driver body whose position and velocity    is set before every step, so the soft equality leaves no
                                                                   are set to the prescribed ones             steady lag behind the ramp
step                        ``internal_step``                      ``option timestep``, ``Euler`` integrator, the same value, 0.5 .. 10 ms; MuJoCo's default Newton solver
                                                                   ``cone`` elliptic                          and tolerances
==========================  =====================================  =========================================  ==========================================================

What cannot correspond: MuJoCo's contacts are soft constraints. Its wall "stiffness" is a
reference acceleration set by ``solref`` (time constant 0.02 s, damping ratio 1) and an
impedance ramp ``solimp``, scaled by each contact's effective mass, not a force per
penetration per metre of scope as VES's wall law; the time constant is left at MuJoCo's
default, which stays above MuJoCo's own floor of two time steps for every step up to 10 ms
(a smaller one would be silently raised at the larger steps and change the scene with the
step). A harder wall (``solimp`` 0.99 .. 0.999) made MuJoCo's push force run away (34 N
against ~3 N) at 2 ms, so the defaults stay. MuJoCo integrates with ``Euler`` (joint damping
implicit): ``implicitfast``, which also differentiates the fluid drag, cost ~4x more per
step here (27 against 6.5 ms before the first contact, one measurement on the loaded machine). Its friction is regularised the same way (a small creep under static load), VES's
is exact Coulomb in the conic program. The penetrations therefore differ (both are
printed); the push force is set by the bend's geometry, the stiffness and the friction,
which do correspond. The MuJoCo chain has no axial compliance (VES: EA), VES has no
rotational fluid drag (MuJoCo's inertia-box model adds a little), and the capsule ring
is a scalloped wall (to +0.15 / -0.15 mm around R - r at the groove and the ridge) whose
bend is a polygon of 5 mm chords. MuJoCo's wall time includes the Python loop around
``mj_step`` (a few microseconds a step).
"""

from __future__ import annotations

import argparse
import csv
import math
import os
import re
import subprocess
import sys
import time
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_SCENE = ROOT / "validation" / "bench" / "mujoco_scene.toml"

LUMEN_RING = 16  # capsules around the lumen
LUMEN_RING_RADIUS = 0.008  # [m] radius of each lumen capsule
GUIDE_RING = 8
GUIDE_RING_RADIUS = 0.004
ARC_CHORD = 0.005  # [m] longest centreline length of one bend slice
SAMPLE_EVERY = 0.01  # [s] one sample per 10 ms in both engines
MUJOCO = "MuJoCo"  # three hinges per joint (bending and torsion)
MUJOCO_BENDING = "MuJoCo-bending"  # two bending hinges per joint
ESCAPE = 0.005  # [m] a tip this far beyond the lumen radius has left the tube: a failed run


class SceneError(ValueError):
    """The VES scenario cannot be built as a MuJoCo scene (names the field)."""


@dataclass
class Scene:
    """The numbers both engines share, read from a VES scenario."""

    duration: float
    links: int
    length: float
    radius: float
    ei: float
    gj: float
    bending_damping: float
    torsional_damping: float
    drag: float
    mass_per_length: float
    mu: float
    lead: float
    bend_radius: float
    angle: float
    tail: float
    lumen: float
    clearance: float
    depth0: float
    rate: float

    @property
    def link(self) -> float:
        return self.length / self.links

    def depth(self, t: float) -> float:
        """Prescribed insertion depth at time t [m]."""
        return self.depth0 + self.rate * t


def _get(table: dict, dotted: str):
    cur = table
    for key in dotted.split("."):
        if not isinstance(cur, dict) or key not in cur:
            raise SceneError(f"the scenario has no `{dotted}`")
        cur = cur[key]
    return cur


def _number(table: dict, dotted: str, default=None) -> float:
    try:
        v = _get(table, dotted)
    except SceneError:
        if default is None:
            raise
        return default
    if not isinstance(v, (int, float)) or isinstance(v, bool) or not math.isfinite(v):
        raise SceneError(f"`{dotted}` = {v!r} is not a finite number")
    return float(v)


def scene_from_toml(text: str) -> Scene:
    """The shared numbers of a VES scenario; refuses what the MuJoCo scene cannot express."""
    sc = tomllib.loads(text)
    need = {
        "mode": "dynamic",
        "drive.mode": "motion",
        "colon.centreline.kind": "arc",
        "colon.radius.kind": "constant",
        "drive.insertion.kind": "ramp",
    }
    for key, want in need.items():
        got = _get(sc, key)
        if got != want:
            raise SceneError(f"`{key}` = {got!r}: the MuJoCo scene needs {want!r}")
    if _number(sc, "scope.grading", 1.0) != 1.0:
        raise SceneError("`scope.grading` must be 1 (uniform links: one MuJoCo capsule size)")
    if "bending_section" in sc["scope"]:
        raise SceneError("`scope.bending_section` has no MuJoCo counterpart here: remove it")
    if any(abs(g) > 0.0 for g in _get(sc, "gravity")):
        raise SceneError("`gravity` must be zero (the scene is planar)")
    mu_s, mu_d = _number(sc, "contact.mu_static"), _number(sc, "contact.mu_kinetic")
    if mu_s != mu_d:
        raise SceneError(
            f"`contact.mu_static` {mu_s} != `contact.mu_kinetic` {mu_d}: MuJoCo has one coefficient"
        )
    if "end" in sc["drive"]["insertion"]:
        raise SceneError("`drive.insertion.end` is not supported: the push runs for the whole duration")
    links = _get(sc, "scope.segments")
    if not isinstance(links, int) or links < 2:
        raise SceneError(f"`scope.segments` = {links!r}: need an integer >= 2")
    s = Scene(
        duration=_number(sc, "duration"),
        links=links,
        length=_number(sc, "scope.length"),
        radius=_number(sc, "scope.radius"),
        ei=_number(sc, "scope.bending_stiffness"),
        gj=_number(sc, "scope.torsional_stiffness"),
        bending_damping=_number(sc, "scope.bending_damping"),
        torsional_damping=_number(sc, "scope.torsional_damping", 0.0),
        drag=_number(sc, "scope.drag"),
        mass_per_length=_number(sc, "scope.mass_per_length"),
        mu=mu_s,
        lead=_number(sc, "colon.centreline.lead"),
        bend_radius=_number(sc, "colon.centreline.radius"),
        angle=_number(sc, "colon.centreline.angle"),
        tail=_number(sc, "colon.centreline.tail"),
        lumen=_number(sc, "colon.radius.value"),
        clearance=_number(sc, "colon.guide_clearance"),
        depth0=_number(sc, "drive.initial_depth"),
        rate=_number(sc, "drive.insertion.rate"),
    )
    start = _number(sc, "drive.insertion.start")
    if abs(start - s.depth0) > 1e-12:
        raise SceneError(f"`drive.insertion.start` {start} != `drive.initial_depth` {s.depth0}")
    if s.mass_per_length <= 0.0:
        raise SceneError("`scope.mass_per_length` must be > 0 (MuJoCo bodies need mass)")
    if s.angle <= 0.0:
        raise SceneError(f"`colon.centreline.angle` = {s.angle}: the MuJoCo tube bends towards +y only")
    if s.bend_radius <= s.lumen + LUMEN_RING_RADIUS:
        raise SceneError("`colon.centreline.radius` is too small for the capsule ring")
    return s


def override(text: str, **values) -> str:
    """The scenario text with top-level or `[output]`/`[scope]` keys replaced (each key must
    occur exactly once as `key = value` at the start of a line)."""
    for key, value in values.items():
        pattern = re.compile(rf"^({re.escape(key)}\s*=\s*)[^#\n]*?(\s*(#.*)?)$", re.M)
        text, n = pattern.subn(lambda m, v=value: f"{m.group(1)}{v!r}{m.group(2)}", text)
        if n != 1:
            raise SceneError(f"cannot override `{key}`: it occurs {n} times in the scenario")
    return text


def variant(text: str, links: int | None = None, duration: float | None = None, depth: float | None = None) -> str:
    """The scenario text with fewer links, a shorter run or another start depth (the fast
    test's short run); still a VES scenario."""
    values = {}
    if links is not None:
        values["segments"] = links
    if duration is not None:
        values["duration"] = duration
    if depth is not None:
        values["initial_depth"] = depth
        text, n = re.subn(r"(insertion\s*=\s*\{[^}]*\bstart\s*=\s*)[0-9.eE+-]+", lambda m: f"{m.group(1)}{depth!r}", text)
        if n != 1:
            raise SceneError("cannot override `drive.insertion.start`")
    return override(text, **values)


# ---------------------------------------------------------------- the tube (capsule rings)


def _ring_centre_radius(wall: float, scope_r: float, cap_r: float, n: int) -> float:
    """Distance of the ring capsules' axes from the centreline such that the scope's axis
    reaches `wall - scope_r` on average between resting on a capsule (ridge) and in the
    groove between two."""
    target = wall - scope_r
    c, s = math.cos(math.pi / n), math.sin(math.pi / n)
    reach = scope_r + cap_r

    def mean_offset(rho: float) -> float:
        ridge = rho - reach
        groove = rho * c - math.sqrt(max(reach * reach - (rho * s) ** 2, 0.0))
        return 0.5 * (ridge + groove)

    lo, hi = target + reach - 0.01, target + reach + 0.01
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mean_offset(mid) < target else (lo, mid)
    rho = 0.5 * (lo + hi)
    if reach <= rho * s:
        raise SceneError("capsule ring too sparse: the scope would pass between two capsules")
    return rho


def ring_scallop(wall: float, scope_r: float, cap_r: float, n: int) -> tuple[float, float, float]:
    """(ring radius, ridge reach, groove reach): the scope axis' largest offset on a capsule
    and in a groove [m]."""
    rho = _ring_centre_radius(wall, scope_r, cap_r, n)
    reach = scope_r + cap_r
    c, s = math.cos(math.pi / n), math.sin(math.pi / n)
    return rho, rho - reach, rho * c - math.sqrt(reach * reach - (rho * s) ** 2)


def centreline(scene: Scene, s: float) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit tangent of VES's `arc` centreline at arc length s (s < 0: the guide)."""
    if s <= scene.lead:
        return np.array([s, 0.0, 0.0]), np.array([1.0, 0.0, 0.0])
    arc = scene.bend_radius * scene.angle
    centre = np.array([scene.lead, scene.bend_radius, 0.0])
    if s <= scene.lead + arc:
        a = (s - scene.lead) / scene.bend_radius
        p = centre + scene.bend_radius * np.array([math.sin(a), -math.cos(a), 0.0])
        return p, np.array([math.cos(a), math.sin(a), 0.0])
    a = scene.angle
    end = centre + scene.bend_radius * np.array([math.sin(a), -math.cos(a), 0.0])
    t = np.array([math.cos(a), math.sin(a), 0.0])
    return end + t * (s - scene.lead - arc), t


def off_axis(scene: Scene, p: np.ndarray) -> float:
    """Distance of point p from the centreline (the guide's axis included) [m]."""
    x, y, z = p
    lead = math.hypot(y, z) if x <= scene.lead else math.inf
    c = np.array([scene.lead, scene.bend_radius])
    v = np.array([x, y]) - c
    a = math.atan2(v[0], -v[1])  # the arc's angle parameter of p's projection
    arc = math.hypot(np.hypot(*v) - scene.bend_radius, z) if 0.0 <= a <= scene.angle else math.inf
    end, t = centreline(scene, scene.lead + scene.bend_radius * scene.angle)
    along = float(np.dot(p - end, t))
    tail = float(np.linalg.norm(p - end - along * t)) if along >= 0.0 else math.inf
    return min(lead, arc, tail)


def _ring_point(scene: Scene, s: float, rho: float, k: int, n: int) -> np.ndarray:
    p, t = centreline(scene, s)
    side = np.array([-t[1], t[0], 0.0])  # in-plane normal (towards the bend's centre)
    up = np.array([0.0, 0.0, 1.0])
    th = 2.0 * math.pi * k / n  # k = 0 and n/2 lie in the bend's plane
    return p + rho * (math.cos(th) * side + math.sin(th) * up)


def tube_geoms(scene: Scene) -> list[str]:
    """MJCF geoms of the guide and the lumen."""
    g = []
    rho_g = _ring_centre_radius(scene.radius + scene.clearance, scene.radius, GUIDE_RING_RADIUS, GUIDE_RING)
    rho_l = _ring_centre_radius(scene.lumen, scene.radius, LUMEN_RING_RADIUS, LUMEN_RING)
    guide_from = -(scene.length + 0.05)
    for k in range(GUIDE_RING):
        a, b = _ring_point(scene, guide_from, rho_g, k, GUIDE_RING), _ring_point(scene, 0.0, rho_g, k, GUIDE_RING)
        g.append(_capsule(a, b, GUIDE_RING_RADIUS, 'class="guide"'))
    arc = scene.bend_radius * scene.angle
    slices = max(1, math.ceil(arc / ARC_CHORD))
    stations = [0.0, scene.lead] + [scene.lead + arc * i / slices for i in range(1, slices + 1)]
    if scene.tail > 0.0:
        stations.append(scene.lead + arc + scene.tail)
    for k in range(LUMEN_RING):
        pts = [_ring_point(scene, s, rho_l, k, LUMEN_RING) for s in stations]
        for a, b in zip(pts, pts[1:]):
            g.append(_capsule(a, b, LUMEN_RING_RADIUS, 'class="wall"'))
    return g


def _capsule(a: np.ndarray, b: np.ndarray, r: float, extra: str) -> str:
    ft = " ".join(f"{v:.9g}" for v in (*a, *b))
    return f'<geom type="capsule" fromto="{ft}" size="{r:.9g}" {extra}/>'


# ---------------------------------------------------------------- the scope (capsule chain)


def mjcf(scene: Scene, step: float, viscosity: float, twist: bool = True) -> str:
    """The MuJoCo model of the scene at time step `step` (`twist` False: no torsion hinge)."""
    n, l, r = scene.links, scene.link, scene.radius
    m = scene.mass_per_length * l
    inertia = f"{0.5 * m * r * r:.9g} {0.25 * m * l * l:.9g} {0.25 * m * l * l:.9g}"
    kb, cb = scene.ei / l, scene.bending_damping / l
    kt, ct = scene.gj / l, scene.torsional_damping / l
    body = []
    for i in range(n):
        pos = f"{scene.depth0 - scene.length:.9g} 0 0" if i == 0 else f"{l:.9g} 0 0"
        body.append(f'<body name="link{i}" pos="{pos}">')
        if i == 0:
            body.append('<joint name="push" type="slide" axis="1 0 0"/>')
        else:
            body.append(f'<joint type="hinge" axis="0 1 0" stiffness="{kb:.9g}" damping="{cb:.9g}"/>')
            body.append(f'<joint type="hinge" axis="0 0 1" stiffness="{kb:.9g}" damping="{cb:.9g}"/>')
            if twist:
                body.append(f'<joint type="hinge" axis="1 0 0" stiffness="{kt:.9g}" damping="{ct:.9g}"/>')
        body.append(f'<inertial pos="{0.5 * l:.9g} 0 0" mass="{m:.9g}" diaginertia="{inertia}"/>')
        body.append(f'<geom type="capsule" fromto="0 0 0 {l:.9g} 0 0" size="{r:.9g}" class="scope"/>')
    body.append(f'<site name="tip" pos="{l:.9g} 0 0"/>')
    body.extend(["</body>"] * n)
    tube = "\n    ".join(tube_geoms(scene))
    chain = "\n    ".join(body)
    mu = scene.mu
    return f"""<mujoco model="ves_side_by_side">
  <option timestep="{step:.9g}" integrator="Euler" cone="elliptic" gravity="0 0 0"
          density="0" viscosity="{viscosity:.9g}"/>
  <default>
    <geom solref="0.02 1" solimp="0.9 0.95 0.001 0.5 2"/>
    <default class="scope"><geom contype="1" conaffinity="2" condim="3" friction="{mu} 0 0"/></default>
    <default class="wall"><geom contype="2" conaffinity="1" condim="3" friction="{mu} 0 0" rgba="0.8 0.5 0.5 0.3"/></default>
    <default class="guide"><geom contype="2" conaffinity="1" condim="1" priority="1" friction="0 0 0" rgba="0.5 0.5 0.8 0.3"/></default>
  </default>
  <worldbody>
    {tube}
    <body name="driver"><joint name="driver" type="slide" axis="1 0 0"/><inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body>
    {chain}
  </worldbody>
  <equality>
    <joint name="drive" joint1="push" joint2="driver" polycoef="0 1 0 0 0" solref="0.02 1"/>
  </equality>
</mujoco>
"""


def calibrated_viscosity(scene: Scene, twist: bool = True) -> float:
    """The fluid viscosity that gives the chain sliding axially the drag `drag` x L."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(mjcf(scene, 0.001, 1.0, twist))
    data = mujoco.MjData(model)
    push = model.jnt_dofadr[model.joint("push").id]
    data.qvel[push] = 1.0
    mujoco.mj_forward(model, data)
    per_unit = -float(data.qfrc_fluid[push])
    if not per_unit > 0.0:
        raise RuntimeError(f"MuJoCo's fluid model gave no drag ({per_unit})")
    return scene.drag * scene.length / per_unit


@dataclass
class Run:
    engine: str
    step: float
    steps: int
    wall: float  # [s] of the stepping loop
    t: np.ndarray
    force: np.ndarray  # push force [N]
    depth: np.ndarray
    tip: np.ndarray  # (k, 3)
    max_penetration: float  # [m]
    stable: bool

    @property
    def steps_per_second(self) -> float:
        return self.steps / self.wall

    def final_force(self, window: float) -> float:
        sel = self.t >= self.t[-1] - window - 1e-9
        return float(np.mean(self.force[sel]))


def run_mujoco(scene: Scene, step: float, viscosity: float, twist: bool = True) -> Run:
    """Runs the MuJoCo scene for the scenario's duration at time step `step`."""
    import mujoco

    model = mujoco.MjModel.from_xml_string(mjcf(scene, step, viscosity, twist))
    data = mujoco.MjData(model)
    tip_site = model.site("tip").id
    total = round(scene.duration / step)
    every = max(1, round(SAMPLE_EVERY / step))
    rows = []
    max_pen = 0.0
    push_q = model.jnt_qposadr[model.joint("push").id]
    drv_q = model.jnt_qposadr[model.joint("driver").id]
    drv_v = model.jnt_dofadr[model.joint("driver").id]
    stable = True

    def sample():
        nonlocal max_pen
        if data.nefc < 1 or data.efc_type[0] != mujoco.mjtConstraint.mjCNSTR_EQUALITY:
            raise RuntimeError("MuJoCo's first constraint row is not the drive")
        pen = -float(np.min(data.contact.dist[: data.ncon])) if data.ncon else 0.0
        max_pen = max(max_pen, pen)
        rows.append((data.time, float(data.efc_force[0]), scene.depth0 + float(data.qpos[push_q]), *data.site_xpos[tip_site]))

    mujoco.mj_forward(model, data)
    sample()
    wall0 = time.perf_counter()
    for k in range(1, total + 1):
        # The driver follows the prescribed depth exactly (its state is set, not integrated);
        # the equality holds the root to it in position and velocity: no steady lag.
        data.qpos[drv_q] = scene.depth((k - 1) * step) - scene.depth0
        data.qvel[drv_v] = scene.rate
        mujoco.mj_step(model, data)
        if k % every == 0 or k == total:
            if not np.all(np.isfinite(data.qpos)) or off_axis(scene, data.site_xpos[tip_site]) > scene.lumen + ESCAPE:
                stable = False  # diverged, or the scope went through the capsule ring
                break
            sample()
    wall = time.perf_counter() - wall0
    a = np.array(rows)
    return Run("MuJoCo", step, k, wall, a[:, 0], a[:, 1], a[:, 2], a[:, 3:6], max_pen, stable)


def run_ves(ves: Path, scene: Scene, text: str, step: float, work: Path) -> Run:
    """Runs `ves run` on the scenario at internal step `step`; reads its wall time and CSV."""
    every = max(1, round(SAMPLE_EVERY / step))
    tag = f"{step * 1e3:g}ms"
    toml_path = work / f"ves_{tag}.toml"
    csv_path = work / f"ves_{tag}.csv"
    toml_path.write_text(override(text, internal_step=step, every=every))
    p = subprocess.run(
        [str(ves), "run", str(toml_path), "--out", str(csv_path), "--quiet", "--no-plot"],
        capture_output=True,
        text=True,
        timeout=3600,
    )
    if p.returncode != 0:
        # A step the solver cannot take is a result (the step is too large), not a crash.
        why = (p.stderr.strip().splitlines() or ["no message"])[-1]
        print(f"  ves run {toml_path} failed (exit {p.returncode}): {why}", file=sys.stderr)
        return Run("VES", step, 0, math.nan, np.zeros(0), np.zeros(0), np.zeros(0), np.zeros((0, 3)), math.nan, False)
    wall_m = re.search(r"^wall time\s+([0-9.eE+-]+) s", p.stdout, re.M)
    steps_m = re.search(r"^steps\s+(\d+) x", p.stdout, re.M)
    if not wall_m or not steps_m:
        raise RuntimeError(f"`ves run` printed no `steps` / `wall time` line:\n{p.stdout}")
    wall, steps = float(wall_m.group(1)), int(steps_m.group(1))
    with csv_path.open() as f:
        rows = list(csv.DictReader(f))
    col = lambda name: np.array([float(r[name]) for r in rows])  # noqa: E731
    tip = np.stack([col("tip_x"), col("tip_y"), col("tip_z")], axis=1)
    force = col("handle_force")
    stable = bool(np.all(np.isfinite(force))) and max(off_axis(scene, q) for q in tip) <= scene.lumen + ESCAPE
    return Run("VES", step, steps, wall, col("time"), force, col("insertion_depth"), tip, float(np.max(col("max_penetration"))), stable)


def _renamed(run: Run, engine: str) -> Run:
    run.engine = engine
    return run


def check_scenario(ves: Path, path: Path) -> str:
    """`ves scenario check FILE`; raises with its message if the scenario is refused."""
    p = subprocess.run([str(ves), "scenario", "check", str(path)], capture_output=True, text=True, timeout=60)
    if p.returncode != 0:
        raise SceneError(f"ves scenario check {path} failed: {p.stderr.strip() or p.stdout.strip()}")
    return p.stdout.strip()


def curve_deviation(run: Run, ref: Run, after: float) -> float:
    """RMS difference of `run`'s push force from `ref`'s over t >= `after`, relative to the
    mean of `ref`'s there (both sampled every 10 ms)."""
    sel = ref.t >= after
    if not run.stable or not sel.any():
        return math.nan
    other = np.interp(ref.t[sel], run.t, run.force)
    return float(np.sqrt(np.mean((other - ref.force[sel]) ** 2)) / abs(np.mean(ref.force[sel])))


def matched(runs: list[Run], tolerance: float, window: float) -> tuple[float, Run | None]:
    """(converged force, largest stable step within `tolerance` of it)."""
    ok = [r for r in runs if r.stable]
    if not ok:
        return math.nan, None
    ref = min(ok, key=lambda r: r.step).final_force(window)
    best = None
    for r in sorted(ok, key=lambda r: r.step):
        if abs(r.final_force(window) - ref) <= tolerance * abs(ref):
            best = r
    return ref, best


def plot(path: Path, ves_runs: list[Run], mj_runs: list[Run], picks: dict[str, Run | None]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 5), dpi=120)
    styles = {"VES": "tab:blue", "MuJoCo": "tab:orange"}
    for runs in (ves_runs, mj_runs):
        for r in runs:
            if not r.stable:
                continue
            chosen = picks.get(r.engine) is r
            if not (math.isclose(r.step, 0.001) or chosen):
                continue
            ls = "-" if math.isclose(r.step, 0.001) else "--"
            ax.plot(r.t, r.force, ls, color=styles[r.engine], lw=1.4 if ls == "-" else 1.1,
                    label=f"{r.engine}, step {r.step * 1e3:g} ms" + (" (matched accuracy)" if chosen else ""))
    ax.set_xlabel("time [s]")
    ax.set_ylabel("push force [N]")
    ax.set_title("Scope pushed at 0.1 m/s into a 180° bend: VES and MuJoCo")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", type=Path, default=DEFAULT_SCENE)
    ap.add_argument("--ves", type=Path, default=Path(os.environ.get("VES_BIN", ROOT / "target" / "release" / "ves")))
    ap.add_argument("--steps", default="0.5,1,2,5,10", help="time steps to try [ms], comma-separated")
    ap.add_argument("--tolerance", type=float, default=0.02, help="relative push-force tolerance")
    ap.add_argument("--window", type=float, default=0.5, help="final window of the force mean [s]")
    ap.add_argument("--no-bending-only", action="store_true",
                    help="skip the second MuJoCo model without the torsion hinges")
    ap.add_argument("--out-dir", type=Path, default=ROOT / "target" / "mujoco_bench")
    ap.add_argument("--plot", type=Path, default=ROOT / "validation" / "docs" / "mujoco_comparison.png")
    args = ap.parse_args(argv)

    steps = sorted(float(s) * 1e-3 for s in args.steps.split(","))
    if not steps or any(not (h > 0.0) for h in steps):
        raise SceneError(f"--steps {args.steps!r}: need positive step sizes in ms")
    if not any(math.isclose(h, 0.001) for h in steps):
        raise SceneError("--steps must include 1 ms (the steps/s comparison)")
    if not args.ves.is_file():
        raise SceneError(f"no ves binary at {args.ves} (cargo build --release -p ves --bin ves)")
    text = args.scenario.read_text()
    scene = scene_from_toml(text)
    print(check_scenario(args.ves, args.scenario))
    args.out_dir.mkdir(parents=True, exist_ok=True)
    visc = calibrated_viscosity(scene)
    visc2 = calibrated_viscosity(scene, twist=False)
    rho, ridge, groove = ring_scallop(scene.lumen, scene.radius, LUMEN_RING_RADIUS, LUMEN_RING)
    print(f"MuJoCo scene: {scene.links} capsules, viscosity {visc:.6g} (drag {scene.drag} N s/m^2 x {scene.length} m), "
          f"lumen ring radius {rho * 1e3:.3f} mm: scope axis reaches {ridge * 1e3:.3f} mm on a capsule, "
          f"{groove * 1e3:.3f} mm in a groove (VES: {(scene.lumen - scene.radius) * 1e3:.3f} mm)")
    # The engines: VES; MuJoCo with three hinges per joint (two bending, one torsion: VES's
    # degrees of freedom); MuJoCo with the two bending hinges only (torsion is not excited in
    # this planar scene, so a MuJoCo modeller would drop it).
    engines = {
        "VES": lambda h: run_ves(args.ves, scene, text, h, args.out_dir),
        MUJOCO: lambda h: run_mujoco(scene, h, visc),
    }
    if not args.no_bending_only:
        engines[MUJOCO_BENDING] = lambda h: _renamed(run_mujoco(scene, h, visc2, twist=False), MUJOCO_BENDING)
    load_start = os.getloadavg()
    runs = {name: [] for name in engines}
    for h in steps:
        for name, go in engines.items():
            r = go(h)
            runs[name].append(r)
            state = "stable" if r.stable else "FAILED/unstable"
            print(f"  {name:15s} step {h * 1e3:5g} ms: {r.steps:6d} steps in {r.wall:8.3f} s "
                  f"({r.steps_per_second:8.1f} steps/s), final push {r.final_force(args.window) if r.stable else math.nan:.5f} N, "
                  f"max penetration {r.max_penetration * 1e3:.3f} mm, {state}", flush=True)
    load_end = os.getloadavg()

    picks = {}
    table = []
    for name, rs in runs.items():
        ref, best = matched(rs, args.tolerance, args.window)
        picks[name] = best
        finest = min((r for r in rs if r.stable), key=lambda r: r.step, default=None)
        for r in rs:
            f = r.final_force(args.window) if r.stable else math.nan
            table.append({
                "engine": name, "step_ms": r.step * 1e3, "steps": r.steps, "wall_s": r.wall,
                "steps_per_s": r.steps_per_second,
                "wall_per_sim_s": r.wall / scene.duration if r.stable else math.nan,
                "final_push_N": f, "rel_dev_from_converged": (f - ref) / ref if r.stable else math.nan,
                "curve_rms_dev_after_1s": curve_deviation(r, finest, 1.0) if finest else math.nan,
                "max_penetration_mm": r.max_penetration * 1e3, "stable": r.stable,
                "matched_accuracy": best is r,
            })
    with (args.out_dir / "summary.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(table[0]))
        w.writeheader()
        w.writerows(table)
    with (args.out_dir / "curves.csv").open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["engine", "step_ms", "time", "push_force", "insertion_depth", "tip_x", "tip_y", "tip_z"])
        for rs in runs.values():
            for r in rs:
                for i in range(len(r.t)):
                    w.writerow([r.engine, f"{r.step * 1e3:g}", f"{r.t[i]:.6g}", f"{r.force[i]:.6g}",
                                f"{r.depth[i]:.6g}", *(f"{v:.6g}" for v in r.tip[i])])
    plot(args.plot, runs["VES"], runs[MUJOCO], picks)

    print()
    print(f"{'engine':15s} {'step ms':>7s} {'steps/s':>9s} {'wall/sim s':>10s} {'push N':>9s} {'dev':>8s} {'curve':>7s}  note")
    for row in table:
        note = "matched accuracy" if row["matched_accuracy"] else ("" if row["stable"] else "failed (diverged or left the tube)")
        print(f"{row['engine']:15s} {row['step_ms']:7g} {row['steps_per_s']:9.1f} {row['wall_per_sim_s']:10.4f} "
              f"{row['final_push_N']:9.5f} {row['rel_dev_from_converged'] * 100:7.2f}% "
              f"{row['curve_rms_dev_after_1s'] * 100:6.2f}%  {note}")
    print("(push N: mean push force over the last window; dev: from the engine's own smallest step; curve: RMS "
          "difference of the whole curve from it after t = 1 s, relative to its mean)")
    print(f"load average (1 min) {load_start[0]:.2f} at the start, {load_end[0]:.2f} at the end, "
          f"{os.cpu_count()} CPUs")
    print()
    one = {name: next(r for r in rs if math.isclose(r.step, 0.001)) for name, rs in runs.items()}
    v = picks["VES"]
    for name in runs:
        if name == "VES":
            continue
        if one["VES"].stable and one[name].stable:
            print(f"steps/s at 1 ms: VES {one['VES'].steps_per_second:.1f}, {name} {one[name].steps_per_second:.1f}, "
                  f"VES/{name} = {one['VES'].steps_per_second / one[name].steps_per_second:.3f}")
        m = picks[name]
        if v and m:
            wv, wm = v.wall / scene.duration, m.wall / scene.duration
            print(f"matched accuracy ({args.tolerance * 100:g} % of each engine's own converged push over the last "
                  f"{args.window:g} s): VES at {v.step * 1e3:g} ms {wv:.4f} s wall per simulated s, {name} at "
                  f"{m.step * 1e3:g} ms {wm:.4f} s; simulated s per wall s VES/{name} = {wm / wv:.3f}")
        else:
            print(f"matched accuracy: VES or {name} had no stable step within the tolerance")
    print("push force at the end, 1 ms: " + ", ".join(
        f"{name} {one[name].final_force(args.window):.5f} N" for name in runs if one[name].stable))
    print(f"wrote {args.out_dir / 'summary.csv'}, {args.out_dir / 'curves.csv'}, {args.plot}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except SceneError as e:
        print(f"error: {e}", file=sys.stderr)
        sys.exit(2)
