"""Design of the PyAdmittance controller with the Python Control Systems Library (`control`).

The loop designed here is the rig's insertion (and roll) position loop in model mode: the
roller force u commanded by the controller moves the scope, which the trainee's hand holds
through its grip (rig.toml [hand]: a spring-damper to the hand's position); the encoder reads
the scope's position. Linear model of one axis (rig.toml values, no roller slip):

    P(s) = 1 / (tau_e s + 1) * 1 / (m s^2 + (b_hand + b_motor) s + k_hand)

with m the scope's mass plus the reflected inertias of rollers and motor, b_motor the motor's
reflected viscous friction, tau_e = L/R the motor's electrical time constant (the volts are
computed from the force command with back-EMF compensation, so the current follows the
command with that lag). In VesRigSystem.ssp every connection is one communication step late
(fmpy's and ecospy's Jacobi master): a command computed from the sample at t_k acts over
[t_k+1, t_k+2], so the discrete loop is C(z) z^-1 P_zoh(z) at h = 1 ms.

The controller is a PID on the position error with the derivative on a 40 Hz filtered
difference: C(z) = kp + ki h / (1 - z^-1) + kd F(z) (1 - z^-1) / h. The gains are those of
a grid over (kp, kd), with ki = kp * omega_i, with the highest kp (servo stiffness) among
those with a phase margin of at least `PM_TARGET` and a gain margin of at least `GM_TARGET`
(control's stability_margins on the loop's frequency response).

The endoscope enters through its linear model from `ves linearize` (thrust_force ->
insertion_depth_actual of the force-driven endoscope, `--out model.json`): `OuterLoop` is the
loop the hand closes through its grip, the controller, the endoscope's admittance and the
position loop, and the insertion gains must meet the same margins on it.
"""
import json
import math
import tomllib

import control
import numpy as np

PM_TARGET = 60.0  # deg
GM_TARGET = 10.0  # dB


def rig_constants(rig_toml=None):
    """The rig quantities the controller and the design need, from a rig.toml (defaults of
    RigConfig where a field is absent: the file in device-bridge/ lists every default)."""
    with open(rig_toml, "rb") as f:
        cfg = tomllib.load(f)
    sc, ro, mo, en, fs, ha, sv, sa = (cfg[k] for k in
                                     ["scope", "rollers", "motors", "encoders", "force_sensor", "hand",
                                      "servo", "safety"])
    a = math.radians(ro["axis_angle_deg"])
    rs = sc["diameter_m"] / 2
    rho = ro["radius_m"]
    lin, rot = mo["linear"], mo["rotary"]
    # d(motor speed)/d(scope rate) (device-bridge roller.rs Kinematics::motor_jacobian)
    j = [lin["gear_ratio"] * math.cos(a) / rho, rot["gear_ratio"] * math.sin(a) * rs / rho]
    traction = 2 * ro["static_friction_coeff"] * ro["preload_n"]
    return {
        "cfg": cfg,
        "motor_jacobian": j,
        "motors": [lin, rot],
        "encoder_m_per_count": 2 * math.pi * en["insertion_wheel_radius_m"] / en["insertion_counts_per_rev"],
        # roll: the wheel rolls on the scope's surface
        "encoder_rad_per_count": 2 * math.pi * en["roll_wheel_radius_m"] / en["roll_counts_per_rev"] / rs,
        "force_n_per_count": fs["calibration"][0][0],
        "torque_nm_per_count": fs["calibration"][3][3],
        # axis masses: scope + 4 rollers + motor, reflected to the scope coordinate
        "mass": [sc["mass_kg"] + 4 * ro["inertia_kg_m2"] * (math.cos(a) / rho) ** 2 + lin["rotor_inertia_kg_m2"] * j[0] ** 2,
                 sc["roll_inertia_kg_m2"] + 4 * ro["inertia_kg_m2"] * (math.sin(a) * rs / rho) ** 2
                 + rot["rotor_inertia_kg_m2"] * j[1] ** 2],
        "motor_damping": [lin["viscous_friction_nm_s_per_rad"] * j[0] ** 2,
                          rot["viscous_friction_nm_s_per_rad"] * j[1] ** 2],
        "tau_e": [lin["inductance_h"] / lin["resistance_ohm"], rot["inductance_h"] / rot["resistance_ohm"]],
        "hand": [(ha["stiffness_n_per_m"], ha["damping_n_s_per_m"]),
                 (ha["roll_stiffness_nm_per_rad"], ha["roll_damping_nm_s_per_rad"])],
        "output_limit": [sv["traction_fraction"] * traction * math.cos(a),
                         sv["traction_fraction"] * traction * math.sin(a) * rs],
        "error_limit": [sv["max_position_error_m"], sv["max_roll_error_rad"]],
        "velocity_filter_hz": sv["velocity_filter_hz"],
        "force_filter_hz": sv["force_filter_hz"],
        "tare_samples": sa["tare_samples"],
        "max_speed_m_s": sa["max_speed_m_s"],
        "max_roll_rate_rad_s": sa["max_roll_rate_rad_s"],
        # VesController's gains (rig.toml [servo]), for the same margins
        "ves_gains": [dict(kp=sv["kp_n_per_m"], ki=sv["ki_n_per_m_s"], kd=sv["kd_n_s_per_m"]),
                      dict(kp=sv["kp_nm_per_rad"], ki=sv["ki_nm_per_rad_s"], kd=sv["kd_nm_s_per_rad"])],
    }


def plant(rc, axis, h):
    """Discrete loop plant of one axis at step h: ZOH of P(s) with the one-step delay of the
    Jacobi master (force command -> measured position)."""
    k, b = rc["hand"][axis]
    m, bm, te = rc["mass"][axis], rc["motor_damping"][axis], rc["tau_e"][axis]
    p = control.tf([1.0], [te, 1.0]) * control.tf([1.0], [m, b + bm, k])
    pd = control.sample_system(p, h, method="zoh")
    return pd * control.tf([1.0], [1.0, 0.0], h)


def pid(g, h, f_hz):
    """The controller's PID (derivative on the filtered difference) as a discrete TF."""
    al = 1.0 - math.exp(-2 * math.pi * f_hz * h)
    z = control.tf([1.0, 0.0], [1.0], h)
    filt = al * z / (z - (1 - al))
    return g["kp"] + g["ki"] * h * z / (z - 1) + g["kd"] * filt * (z - 1) / (h * z)


def _margins(L_frd):
    """(gain margin dB, phase margin deg, gain-crossover frequency Hz) of a loop's frequency
    response (control.stability_margins returns gm, pm, sm, w_pc, w_gc, w_ms)."""
    gm, pm, _, _, wc = control.stability_margins(L_frd)[:5]
    gm_db = 20 * math.log10(gm) if np.isfinite(gm) and gm > 0 else float("inf")
    return gm_db, float(pm), float(wc) / (2 * math.pi)


def freqs(h):
    """Frequency grid [Hz] of the margins: 0.05 Hz to just below the Nyquist rate of step h."""
    return np.geomspace(0.05, 0.499 / h, 400)


def loop(rc, axis, g, h):
    """The discrete position loop C(z) z^-1 P_zoh(z) with gains g."""
    return pid(g, h, rc["velocity_filter_hz"]) * plant(rc, axis, h)


def loop_response(rc, axis, g, h, plant_resp=None):
    """Frequency response of the position loop with gains g on freqs(h)."""
    z = np.exp(2j * math.pi * freqs(h) * h)
    if plant_resp is None:
        plant_resp = plant(rc, axis, h)(z)
    return pid(g, h, rc["velocity_filter_hz"])(z) * plant_resp


def margins(rc, axis, g, h, plant_resp=None):
    """(gain margin dB, phase margin deg, crossover Hz) of the position loop with gains g,
    from its frequency response (control.frd) on freqs(h) (400 points: the margins agree with
    a 3000-point grid to 1e-6)."""
    return _margins(control.frd(loop_response(rc, axis, g, h, plant_resp), 2 * math.pi * freqs(h)))


def design_axis(rc, axis, h, outer=None, omega_i=2 * math.pi * 2.0):
    """The stiffest position loop that meets the margins: a grid over (kp, kd) with
    ki = kp * omega_i; of the gains with PM >= PM_TARGET and GM >= GM_TARGET — and, with
    `outer` (an OuterLoop), the same margins on the outer loop through the endoscope's linear
    model — the one with the highest kp (the servo stiffness that holds the scope at the
    model's position against the hand's grip)."""
    k_hand, _ = rc["hand"][axis]
    m = rc["mass"][axis]
    pr = plant(rc, axis, h)(np.exp(2j * math.pi * freqs(h) * h))
    best = None
    for kp in np.geomspace(0.3 * k_hand, 30 * k_hand, 20):
        w0 = math.sqrt(kp / m)
        for kd in np.geomspace(0.2 * m * w0, 4 * m * w0, 12):
            g = dict(kp=float(kp), ki=float(kp * omega_i), kd=float(kd))
            lr = loop_response(rc, axis, g, h, pr)
            gm, pm, fc = _margins(control.frd(lr, 2 * math.pi * freqs(h)))
            ok = pm >= PM_TARGET and gm >= GM_TARGET and np.isfinite(fc)
            if ok and (best is None or kp > best[0]["kp"]):
                mg = dict(gm_db=gm, pm_deg=pm, fc_hz=fc)
                if outer is not None:
                    ogm, opm, ofc = outer.margins(lr)
                    if not (opm >= PM_TARGET and ogm >= GM_TARGET):
                        continue
                    mg.update(outer_gm_db=ogm, outer_pm_deg=opm, outer_fc_hz=ofc)
                best = (g, mg)
    if best is None:
        raise RuntimeError(f"no gains meet PM >= {PM_TARGET} deg and GM >= {GM_TARGET} dB on axis {axis}"
                           + (" (inner and outer loop)" if outer is not None else ""))
    return best


def load_linear_model(path):
    """A `ves linearize --out model.json` model as a discrete control.StateSpace (deviations
    from the operating point), with its input and output names."""
    with open(path) as f:
        m = json.load(f)
    if m.get("kind") != "discrete":
        raise ValueError(f"{path}: kind {m.get('kind')!r}, expected 'discrete'")
    ss = control.ss(np.array(m["A"]), np.array(m["B"]), np.array(m["C"]), np.array(m["D"]), m["dt"])
    return ss, [i["name"] for i in m["inputs"]], [o["name"] for o in m["outputs"]], m


class OuterLoop:
    """Outer loop of model mode, on the insertion axis: a deviation of the scope from the hand
    makes a grip force (k + b s, rig.toml [hand]), the controller passes it to the endoscope,
    whose depth responds through its linear model Y_e (thrust_force -> insertion_depth_actual
    of the force-driven endoscope, from `ves linearize`), the position loop renders that depth
    (T = L / (1 + L)) and the scope moves against the grip: L_o = (k + b s) Y_e T, negative
    feedback. Evaluated on freqs(h) below the model's Nyquist rate."""

    def __init__(self, rc, h, model_path):
        ss, ins, outs, self.meta = load_linear_model(model_path)
        if "thrust_force" not in ins or "insertion_depth_actual" not in outs:
            raise ValueError(f"{model_path}: needs input thrust_force and output insertion_depth_actual "
                             f"(has inputs {ins}, outputs {outs})")
        ye = ss[outs.index("insertion_depth_actual"), ins.index("thrust_force")]
        f = freqs(h)
        self.sel = f < 0.499 / ss.dt
        w = 2 * math.pi * f[self.sel]
        k, b = rc["hand"][0]
        self.w = w
        self.grip_ye = (k + 1j * w * b) * ye(np.exp(1j * w * ss.dt))
        self.dc_admittance = complex(ye(np.exp(1j * 2 * math.pi * 0.05 * ss.dt)))

    def margins(self, loop_resp):
        """(gain margin dB, phase margin deg, crossover Hz) of L_o for the position loop's
        frequency response `loop_resp` (on freqs(h))."""
        lr = loop_resp[self.sel]
        return _margins(control.frd(self.grip_ye * lr / (1 + lr), self.w))


def design(rig_toml, h, out_json, model_path=None):
    """Design both axes (the insertion axis also on the outer loop with the endoscope's linear
    model, when given), write gains.json (the FMU's resource) and return it with the rig
    constants and the OuterLoop (or None)."""
    rc = rig_constants(rig_toml)
    outer = OuterLoop(rc, h, model_path) if model_path else None
    res = {"step": h}
    for axis, name in enumerate(["insertion", "roll"]):
        g, mg = design_axis(rc, axis, h, outer if axis == 0 else None)
        res[name] = dict(g, integral_limit=rc["cfg"]["servo"]["integral_limit_n" if axis == 0 else "integral_limit_nm"],
                         output_limit=rc["output_limit"][axis], error_limit=rc["error_limit"][axis],
                         velocity_filter_hz=rc["velocity_filter_hz"], margins=mg)
    for k in ["motor_jacobian", "encoder_m_per_count", "encoder_rad_per_count", "force_n_per_count",
              "torque_nm_per_count", "force_filter_hz", "tare_samples", "max_speed_m_s", "max_roll_rate_rad_s"]:
        res[k] = rc[k]
    res["motors"] = [{k: m[k] for k in ["resistance_ohm", "torque_constant_nm_per_a", "back_emf_v_s_per_rad",
                                        "max_voltage_v"]} for m in rc["motors"]]
    with open(out_json, "w") as f:
        json.dump(res, f, indent=1)
    return res, rc, outer
